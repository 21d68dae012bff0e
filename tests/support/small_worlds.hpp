#pragma once

// The rendered worlds the system tests run on (320x240 unless a test widens them) and the deterministic
// configuration they track them with.

#include <cstdint>

#include "maskslam/sim/world.hpp"
#include "maskslam/slam/system_options.hpp"

namespace maskslam::test_support {

inline WorldOptions small_world(int frames, bool moving, std::uint64_t seed = 1) {
  WorldOptions options;
  options.width = 320;
  options.height = 240;
  options.frames = frames;
  options.moving_objects = moving;
  options.seed = seed;
  return options;
}

inline SystemOptions deterministic_config(const World& world, int n_features = 600, SystemOptions config = {}) {
  config.deterministic = true;
  config.fps = world.options().fps;
  config.extractor.n_features = n_features;
  return config;
}

}  // namespace maskslam::test_support
