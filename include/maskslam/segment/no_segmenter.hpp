#pragma once

#include <opencv2/core.hpp>

#include "maskslam/concepts/segmenter.hpp"

namespace maskslam {

/// The null segmenter: trusts every pixel. With it the System is plain ORB-SLAM-style monocular SLAM, the
/// baseline every comparison is made against. It has nothing to configure, hence no Options.
class NoSegmenter {
 public:
  /// An all-zero mask of the image's size; InputError for an empty image or one not CV_8UC1/CV_8UC3.
  cv::Mat segment(const SegmentationInput& input) const;
};

}  // namespace maskslam
