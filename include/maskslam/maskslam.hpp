#pragma once

/// Umbrella header: everything a program needs from maskslam.

#include "maskslam/concepts/sequence.hpp"
#include "maskslam/error.hpp"
#include "maskslam/geometry/se3.hpp"
#include "maskslam/geometry/so3.hpp"
#include "maskslam/trajectory.hpp"
