#include "maskslam/segment/ground_truth.hpp"

#include <opencv2/imgproc.hpp>
#include <string>

#include "maskslam/error.hpp"
#include "maskslam/segment/mask_ops.hpp"

namespace maskslam {

GroundTruthMasks::GroundTruthMasks(const Options& options) : options_(options) {
  if (options.dilation_radius_px < 0) {
    throw InputError("GroundTruthMasks: dilation_radius_px = " + std::to_string(options.dilation_radius_px) +
                     ", expected >= 0");
  }
}

cv::Mat GroundTruthMasks::segment(const SegmentationInput& input) const {
  detail::check_segmentation_image(input.image, "GroundTruthMasks", true);
  const cv::Mat* mask = input.ground_truth_mask;
  if (mask == nullptr || mask->empty()) {
    throw InputError("GroundTruthMasks: the frame at t = " + std::to_string(input.timestamp) +
                     " s has no ground-truth mask (does the sequence provide masks?)");
  }
  if (mask->type() != CV_8UC1 || mask->size() != input.image.size()) {
    throw InputError("GroundTruthMasks: the mask at t = " + std::to_string(input.timestamp) + " s is " +
                     detail::mat_type_name(mask->type()) + " " + std::to_string(mask->cols) + "x" +
                     std::to_string(mask->rows) + ", expected CV_8UC1 " + std::to_string(input.image.cols) +
                     "x" + std::to_string(input.image.rows));
  }
  cv::Mat binary;
  cv::compare(*mask, 0, binary, cv::CMP_GT);
  detail::morph(binary, cv::MORPH_DILATE, options_.dilation_radius_px);
  return binary;
}

}  // namespace maskslam
