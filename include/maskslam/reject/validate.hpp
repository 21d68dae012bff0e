#pragma once

// Input checks every rejector shares, so that a malformed context fails the same way whichever rejector
// meets it. A user's rejector can call validate_rejection_input first to honour concepts/rejector.hpp.

#include <cmath>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "maskslam/concepts/rejector.hpp"
#include "maskslam/error.hpp"
#include "maskslam/features/orb_extractor.hpp"

namespace maskslam {

namespace detail {

inline void require_descriptor_rows(const cv::Mat& descriptors, std::size_t rows, const std::string& what) {
  if (descriptors.empty()) return;
  if (descriptors.type() != CV_8UC1 || descriptors.cols != kOrbDescriptorBytes ||
      descriptors.rows != static_cast<int>(rows)) {
    throw InputError(what + " must be empty or CV_8UC1 with " + std::to_string(kOrbDescriptorBytes) + " columns and " +
                     std::to_string(rows) + " rows, got type " + std::to_string(descriptors.type()) + " of " +
                     std::to_string(descriptors.rows) + "x" + std::to_string(descriptors.cols));
  }
}

}  // namespace detail

/// Throws InputError, naming `rejector` and the offending value, unless `keypoints` and `context` meet
/// the FeatureRejector contract (see concepts/rejector.hpp).
inline void validate_rejection_input(const std::vector<cv::KeyPoint>& keypoints, const RejectionContext& context,
                                     const std::string& rejector) {
  const cv::Size size = context.image_size;
  if (size.width <= 0 || size.height <= 0) {
    throw InputError(rejector + ": image_size must be positive, got " + std::to_string(size.width) + "x" +
                     std::to_string(size.height));
  }
  if (!context.mask.empty() && (context.mask.type() != CV_8UC1 || context.mask.size() != size)) {
    throw InputError(rejector + ": mask must be CV_8UC1 of " + std::to_string(size.width) + "x" +
                     std::to_string(size.height) + ", got type " + std::to_string(context.mask.type()) + " of " +
                     std::to_string(context.mask.cols) + "x" + std::to_string(context.mask.rows));
  }
  detail::require_descriptor_rows(context.descriptors, keypoints.size(), rejector + ": descriptors");
  detail::require_descriptor_rows(context.previous_descriptors, context.previous_keypoints.size(),
                                  rejector + ": previous_descriptors");
  for (const cv::KeyPoint& keypoint : keypoints) {
    const float x = keypoint.pt.x;
    const float y = keypoint.pt.y;
    if (!(x >= 0.0f && y >= 0.0f && x < static_cast<float>(size.width) && y < static_cast<float>(size.height))) {
      throw InputError(rejector + ": keypoint (" + std::to_string(x) + ", " + std::to_string(y) +
                       ") lies outside the " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                       " image");
    }
  }
}

/// The pixel a keypoint stands on: its position rounded, kept inside `size`.
inline cv::Point keypoint_pixel(const cv::KeyPoint& keypoint, cv::Size size) {
  return {std::min(cvRound(keypoint.pt.x), size.width - 1), std::min(cvRound(keypoint.pt.y), size.height - 1)};
}

}  // namespace maskslam
