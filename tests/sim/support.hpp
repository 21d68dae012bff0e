#pragma once

// Helpers shared by the synthetic-world tests.

#include <catch2/catch.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "maskslam/sim/world.hpp"

namespace maskslam::testing {

inline const std::vector<std::string>& world_names() {
  static const std::vector<std::string> names{"endoscope", "driving", "underwater"};
  return names;
}

inline WorldOptions small_options(int width, int height, int frames) {
  WorldOptions options;
  options.width = width;
  options.height = height;
  options.frames = frames;
  return options;
}

inline bool identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

// Pose, depth, instances and mask equal to the bit.
inline bool same_ground_truth(const RenderedFrame& a, const RenderedFrame& b) {
  return identical(a.depth, b.depth) && identical(a.instances, b.instances) && identical(a.mask, b.mask) &&
         a.T_world_camera.matrix() == b.T_world_camera.matrix();
}

// Checks that default options altered by `set` fail validate() with an InputError naming `name`.
template <class Set>
void rejects(const char* name, Set set) {
  WorldOptions options;
  set(options);
  INFO(name);
  CHECK_THROWS_WITH(options.validate(), Catch::Contains(name));
}

inline cv::Mat grey(const cv::Mat& bgr) {
  cv::Mat g;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  return g;
}

}  // namespace maskslam::testing
