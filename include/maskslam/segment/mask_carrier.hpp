#pragma once

/// Carrying a segmentation mask from the image it was computed on to a later image, for frames that have
/// no mask of their own (a slow segmenter run every k-th frame, or on its own thread). The background moves
/// with the camera and the moving objects on their own, so the carrier follows the image itself: a dense
/// optical flow (OpenCV's DIS) from the later image back to the mask's image says, for every pixel, where
/// it was then, and the mask is read there. Since flow errs most on the objects' silhouettes, the carried
/// mask is also grown by a margin that rises with its age.

#include <opencv2/core.hpp>

namespace cv {
class DISOpticalFlow;
}

namespace maskslam {

enum class MaskCarry {
  /// The mask as it was, grown with age only: what a stale mask gives without carrying.
  Hold,
  /// Read through the dense flow from the later image back to the mask's image, then grown with age.
  Flow,
};

struct MaskCarrierOptions {
  MaskCarry method = MaskCarry::Flow;
  /// Pixels the carried mask grows by per frame of age, and at most (0..64).
  double grow_per_frame = 1.0;
  int max_grow = 12;
  /// The flow is computed on the images scaled by this (0.1..1) and read back at full size: fewer pixels
  /// for a flow that is smooth over the mask's regions anyway.
  double flow_scale = 0.5;
};

class MaskCarrier {
 public:
  /// InputError for options out of range.
  explicit MaskCarrier(const MaskCarrierOptions& options = {});

  /// The mask of `source_image` (CV_8UC1, 0/255, its size) as seen in `image`, `age_frames` frames later.
  /// Both images CV_8UC1 or CV_8UC3 of the mask's size; InputError otherwise. Age 0 gives the mask itself.
  cv::Mat carry(const cv::Mat& mask, const cv::Mat& source_image, const cv::Mat& image, int age_frames);

  const MaskCarrierOptions& options() const { return options_; }

  // Copies would share the flow's state and buffers.
  MaskCarrier(const MaskCarrier&) = delete;
  MaskCarrier& operator=(const MaskCarrier&) = delete;
  MaskCarrier(MaskCarrier&&) = default;
  MaskCarrier& operator=(MaskCarrier&&) = default;

 private:
  MaskCarrierOptions options_;
  cv::Ptr<cv::DISOpticalFlow> flow_;
  cv::Mat flow_buffer_, coarse_flow_, scaled_image_, scaled_source_;
};

}  // namespace maskslam
