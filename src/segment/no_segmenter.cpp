#include "maskslam/segment/no_segmenter.hpp"

#include "maskslam/segment/mask_ops.hpp"

namespace maskslam {

cv::Mat NoSegmenter::segment(const SegmentationInput& input) const {
  detail::check_segmentation_image(input.image, "NoSegmenter", true);
  return cv::Mat::zeros(input.image.size(), CV_8UC1);
}

}  // namespace maskslam
