#pragma once

#include <opencv2/core.hpp>

#include "maskslam/concepts/segmenter.hpp"

namespace maskslam {

/// Weight-free, domain-agnostic motion segmentation between consecutive frames. Dense optical flow (DIS)
/// from the current frame to the previous one gives every pixel a correspondence; a RANSAC fundamental
/// matrix fitted to a grid of them is the camera's own motion, and pixels whose flow is farther than a
/// threshold from their epipolar line move on their own. When the camera barely moves the epipolar geometry
/// is undefined and any flow at all counts as motion. Stateful: the first frame, and any frame after a
/// reset(), yields an empty mask. Blind to motion along the epipolar lines (an object moving with the
/// camera's translation), as every two-view test is.
class MotionSegmenter {
 public:
  struct Options {
    /// Frames are resized to this width before the flow (0 = full size); the mask is scaled back.
    int processing_width = 320;
    /// Spacing of the flow samples the fundamental matrix is fitted to, pixels at processing size.
    int grid_step = 6;
    /// Epipolar (Sampson) distance above which a pixel moves, pixels at processing size.
    double epipolar_threshold_px = 1.0;
    /// RANSAC inlier threshold of the fundamental matrix, pixels at processing size.
    double ransac_threshold_px = 0.5;
    /// If the median flow is below this, pixels at processing size, the camera is taken as still.
    double still_flow_px = 0.25;
    /// Opening radius, pixels at processing size: removes isolated flow errors.
    int opening_radius = 1;
    /// Closing radius, pixels at processing size: fills textureless parts of a moving object.
    int closing_radius = 3;
    /// Moving regions smaller than this fraction of the image are dropped.
    double min_area_fraction = 0.002;
    /// The mask grows by this many pixels at full size.
    int dilation_radius = 2;
  };

  MotionSegmenter() = default;
  /// InputError for a negative width or radius, a grid step < 1, non-positive thresholds, or an area
  /// fraction outside [0, 1).
  explicit MotionSegmenter(const Options& options);

  /// Accepts CV_8UC1 and CV_8UC3. InputError also when the image size changes within a sequence (reset()
  /// first) or the timestamp does not increase.
  cv::Mat segment(const SegmentationInput& input);

  /// Forgets the previous frame; the next segment() returns an empty mask.
  void reset();

  const Options& options() const { return options_; }

 private:
  Options options_;
  cv::Mat previous_grey_;
  cv::Size previous_size_;
  double previous_timestamp_ = 0.0;
};

}  // namespace maskslam
