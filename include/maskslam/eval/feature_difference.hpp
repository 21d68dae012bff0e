#pragma once

// How far a moving thing reaches past its mask into the features: extract the same frame of a dynamic world
// and of its static twin (the same scene without the things, docs/results.md) with the same mask, and count
// the features that differ. Whatever differs was made by pixels that move.
//
//   const FeatureDifference d = compare_features(extractor.extract(twin, mask), extractor.extract(dynamic, mask));
//   // d.missing: keypoints of the dynamic frame the twin does not have; d.changed: same keypoint, other bits

#include <map>
#include <opencv2/core.hpp>
#include <tuple>

#include "maskslam/features/orb_extractor.hpp"

namespace maskslam {

struct FeatureDifference {
  /// Keypoints of `other` with no keypoint of `reference` at the same point, level and angle: placed or
  /// turned by what moves.
  int missing = 0;
  /// Keypoints found in both whose descriptors differ.
  int changed = 0;
  /// Keypoints of `other`.
  int compared = 0;
};

inline FeatureDifference compare_features(const OrbFeatures& reference, const OrbFeatures& other) {
  std::map<std::tuple<float, float, int, float>, int> index;
  for (std::size_t i = 0; i < reference.keypoints.size(); ++i) {
    const cv::KeyPoint& k = reference.keypoints[i];
    index.emplace(std::tuple(k.pt.x, k.pt.y, k.octave, k.angle), static_cast<int>(i));
  }
  FeatureDifference difference;
  difference.compared = static_cast<int>(other.keypoints.size());
  for (std::size_t j = 0; j < other.keypoints.size(); ++j) {
    const cv::KeyPoint& k = other.keypoints[j];
    const auto found = index.find(std::tuple(k.pt.x, k.pt.y, k.octave, k.angle));
    if (found == index.end()) {
      ++difference.missing;
    } else if (cv::norm(reference.descriptors.row(found->second), other.descriptors.row(static_cast<int>(j)),
                        cv::NORM_HAMMING) > 0) {
      ++difference.changed;
    }
  }
  return difference;
}

}  // namespace maskslam
