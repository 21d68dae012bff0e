#pragma once

// The 8 SUIM test photographs of ../shared/data/suim-test with the reject mask the SLAM cares about:
// water, divers, robots and fish (README there).

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "maskslam/error.hpp"

namespace maskslam::test {

struct SuimSample {
  std::string name;
  cv::Mat image;   // CV_8UC3
  cv::Mat reject;  // CV_8UC1, 255 = water, diver, robot or fish
};

inline std::vector<SuimSample> suim_samples() {
  const std::filesystem::path root = std::filesystem::path(MASKSLAM_SHARED_DATA_DIR) / "suim-test";
  std::vector<std::filesystem::path> images;
  for (const auto& entry : std::filesystem::directory_iterator(root / "images")) images.push_back(entry.path());
  std::sort(images.begin(), images.end());
  // BGR colours of the classes to reject: black water, blue divers, red robots, yellow fish.
  const std::vector<cv::Vec3b> rejected = {{0, 0, 0}, {255, 0, 0}, {0, 0, 255}, {0, 255, 255}};
  std::vector<SuimSample> samples;
  for (const auto& path : images) {
    SuimSample sample{path.stem().string(), cv::imread(path.string(), cv::IMREAD_COLOR), {}};
    const std::string mask_path = (root / "masks" / (path.stem().string() + ".png")).string();
    const cv::Mat colours = cv::imread(mask_path, cv::IMREAD_COLOR);
    if (sample.image.empty() || colours.empty() || colours.size() != sample.image.size()) {
      throw InputError("unreadable SUIM sample or mask of another size", mask_path);
    }
    sample.reject = cv::Mat::zeros(colours.size(), CV_8UC1);
    for (const cv::Vec3b& colour : rejected) {
      cv::Mat match;
      cv::inRange(colours, colour, colour, match);
      sample.reject |= match;
    }
    samples.push_back(std::move(sample));
  }
  return samples;
}

}  // namespace maskslam::test
