#pragma once

// Deprecated for one release: the header is now system_options.hpp (SystemConfig is SystemOptions).
#include "maskslam/slam/system_options.hpp"
