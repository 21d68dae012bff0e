#pragma once

// Real photographs laid over a world's procedural textures (WorldOptions::photo_textures): the worlds keep
// their geometry, lighting and ground truth, and their surfaces gain the statistics of real images.

#include <cstdint>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "maskslam/sim/world.hpp"

namespace maskslam::detail {

// Each texture slot of a world takes a crop of one photograph, both chosen from the world's seed and the
// slot, so a texture does not change when another slot's does.
class PhotoTextures {
 public:
  explicit PhotoTextures(const WorldOptions& options);

  // `procedural` CV_8UC3 with power-of-two sides; returned unchanged without photographs. Throws InputError
  // for a photograph that does not decode.
  cv::Mat apply(const cv::Mat& procedural, int slot);

 private:
  const cv::Mat& photo(std::size_t index);

  std::vector<std::filesystem::path> files_;
  std::map<std::size_t, cv::Mat> loaded_;
  std::uint64_t seed_;
  double strength_;
  bool replace_;
};

}  // namespace maskslam::detail
