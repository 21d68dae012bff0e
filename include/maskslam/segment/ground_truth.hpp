#pragma once

#include <opencv2/core.hpp>

#include "maskslam/concepts/segmenter.hpp"

namespace maskslam {

/// Passes on the dataset's own mask (SequenceFrame::mask), so that the rejector and the SLAM core can be
/// measured apart from segmentation quality.
class GroundTruthMasks {
 public:
  struct Options {
    /// Grows the mask by this many pixels: keypoints just outside an object still describe its pixels.
    int dilation_radius_px = 0;
  };

  GroundTruthMasks() = default;
  explicit GroundTruthMasks(const Options& options);

  /// The frame's mask binarised to 0/255 (any non-zero value rejects). InputError when the input carries
  /// no mask, or a mask that is not CV_8UC1 of the image's size.
  cv::Mat segment(const SegmentationInput& input) const;

  const Options& options() const { return options_; }

 private:
  Options options_;
};

}  // namespace maskslam
