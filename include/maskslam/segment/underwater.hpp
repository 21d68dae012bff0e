#pragma once

#include <opencv2/core.hpp>

#include "maskslam/concepts/segmenter.hpp"
#include "maskslam/segment/dehaze.hpp"

namespace maskslam {

/// Weight-free underwater segmentation, the pipeline the underwater seed used to bootstrap its labels:
/// dark-channel dehazing, median filter, 5x5 Sobel gradient magnitude, threshold, closing and dilation
/// (edges become regions), opening and erosion (thin spurs and the dilation's growth go), removal of small
/// regions. What survives is textured static structure (seabed, rocks, reef, wrecks) and is kept; the rest
/// (open water, and anything smooth) is rejected. Fish and divers are textured too and are not rejected by
/// this path; that takes the network or a MotionSegmenter in a UnionSegmenter.
class UnderwaterSegmenter {
 public:
  struct Options {
    /// Dehaze first (the seed's contrast enhancement).
    bool dehaze = true;
    Dehazer::Options dehazer{};
    /// Frames are resized to this width before processing (0 = full size); the mask is scaled back. The
    /// radii below are in pixels at this size.
    int processing_width = 320;
    /// Aperture of the median filter (odd).
    int median_size = 5;
    /// Gradient magnitude, in grey levels per pixel, above which a pixel is textured.
    double gradient_threshold = 4.0;
    int closing_radius = 5;
    int dilation_radius = 3;
    int opening_radius = 7;
    int erosion_radius = 3;
    /// Structure regions smaller than this fraction of the image are dropped.
    double min_area_fraction = 0.01;
  };

  UnderwaterSegmenter() = default;
  /// InputError for invalid dehazer options, an even or non-positive median size, a non-positive
  /// threshold, a negative width or radius, or an area fraction outside [0, 1).
  explicit UnderwaterSegmenter(const Options& options);

  /// InputError unless the image is a non-empty CV_8UC3 or CV_8UC1.
  cv::Mat segment(const SegmentationInput& input) const;

  /// The kept structure (255) before inversion, at the image's size: the seed's bootstrap label.
  cv::Mat structure(const cv::Mat& image) const;

  const Options& options() const { return options_; }

 private:
  Options options_;
  Dehazer dehazer_;
};

}  // namespace maskslam
