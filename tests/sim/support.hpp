#pragma once

// Helpers shared by the synthetic-world tests.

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

inline cv::Mat grey(const cv::Mat& bgr) {
  cv::Mat g;
  cv::cvtColor(bgr, g, cv::COLOR_BGR2GRAY);
  return g;
}

}  // namespace maskslam::testing
