#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "maskslam/concepts/rejector.hpp"
#include "maskslam/reject/validate.hpp"

namespace maskslam {

/// Keeps every keypoint: the plain ORB-SLAM baseline every rejector is compared against.
class NoRejector {
 public:
  /// All true; still throws InputError for a malformed context, like every rejector.
  std::vector<bool> keep(const std::vector<cv::KeyPoint>& keypoints, const RejectionContext& context) const {
    validate_rejection_input(keypoints, context, "NoRejector");
    return std::vector<bool>(keypoints.size(), true);
  }
};

}  // namespace maskslam
