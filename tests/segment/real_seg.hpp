#pragma once

// The labelled real street frames of tests/data/real-seg/street (README there): each frame, the frame before
// it (MotionSegmenter needs a pair) and its labels, 255 = person, 128 = parked vehicle, 0 = static scene.

#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "maskslam/error.hpp"

namespace maskslam::test {

struct StreetSample {
  std::string name;
  cv::Mat previous;  // CV_8UC3, the frame before
  cv::Mat image;     // CV_8UC3
  cv::Mat moving;    // CV_8UC1, 255 = person (everyone in the clip walks or shifts)
  cv::Mat movable;   // CV_8UC1, 255 = person or parked vehicle (the classes a semantic segmenter rejects)
};

inline std::vector<StreetSample> street_samples() {
  const std::filesystem::path root = std::filesystem::path(MASKSLAM_SOURCE_DIR) / "tests/data/real-seg/street";
  std::vector<std::filesystem::path> images;
  for (const auto& entry : std::filesystem::directory_iterator(root / "images")) images.push_back(entry.path());
  std::sort(images.begin(), images.end());
  std::vector<StreetSample> samples;
  for (const auto& path : images) {
    const std::string name = path.stem().string();
    const std::string before = cv::format("%06d", std::stoi(name) - 1);
    StreetSample sample{name, cv::imread((root / "previous" / (before + ".jpg")).string(), cv::IMREAD_COLOR),
                        cv::imread(path.string(), cv::IMREAD_COLOR), {}, {}};
    const std::string mask_path = (root / "masks" / (name + ".png")).string();
    const cv::Mat labels = cv::imread(mask_path, cv::IMREAD_GRAYSCALE);
    if (sample.image.empty() || sample.previous.empty() || labels.empty() || labels.size() != sample.image.size() ||
        sample.previous.size() != sample.image.size()) {
      throw InputError("unreadable street sample, previous frame or mask of another size", mask_path);
    }
    sample.moving = labels == 255;
    sample.movable = labels > 0;
    samples.push_back(std::move(sample));
  }
  return samples;
}

}  // namespace maskslam::test
