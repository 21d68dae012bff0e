#include "maskslam/segment/motion.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <string>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/segment/mask_ops.hpp"

namespace maskslam {
namespace {

cv::Mat processing_grey(const cv::Mat& image, int width) {
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = image.clone();
  }
  return detail::resized_to_width(grey, width);
}

bool inside(const cv::Size& size, float x, float y) {
  return x >= 0.0f && y >= 0.0f && x <= float(size.width - 1) && y <= float(size.height - 1);
}

// Per-pixel distance of the flow from the camera's own motion, in pixels; 0 where it cannot be judged
// (the correspondence leaves the previous frame, or no epipolar geometry could be fitted).
cv::Mat motion_residual(const cv::Mat& flow, const MotionSegmenter::Options& options) {
  std::vector<cv::Point2f> current, previous;
  std::vector<float> magnitudes;
  for (int y = options.grid_step / 2; y < flow.rows; y += options.grid_step) {
    for (int x = options.grid_step / 2; x < flow.cols; x += options.grid_step) {
      const cv::Point2f f = flow.at<cv::Point2f>(y, x);
      if (!inside(flow.size(), float(x) + f.x, float(y) + f.y)) continue;
      current.emplace_back(float(x), float(y));
      previous.emplace_back(float(x) + f.x, float(y) + f.y);
      magnitudes.push_back(std::hypot(f.x, f.y));
    }
  }
  cv::Mat residual = cv::Mat::zeros(flow.size(), CV_32FC1);
  if (magnitudes.size() < 16) return residual;
  std::nth_element(magnitudes.begin(), magnitudes.begin() + magnitudes.size() / 2, magnitudes.end());
  const bool camera_still = magnitudes[magnitudes.size() / 2] < options.still_flow_px;

  cv::Matx33d F = cv::Matx33d::zeros();
  if (!camera_still) {
    const cv::Mat fitted = cv::findFundamentalMat(current, previous, cv::FM_RANSAC, options.ransac_threshold_px, 0.999);
    if (fitted.rows != 3 || fitted.cols != 3) return residual;
    F = cv::Matx33d(fitted);
  }
  for (int y = 0; y < flow.rows; ++y) {
    const cv::Point2f* flow_row = flow.ptr<cv::Point2f>(y);
    float* residual_row = residual.ptr<float>(y);
    for (int x = 0; x < flow.cols; ++x) {
      const cv::Point2f f = flow_row[x];
      if (!inside(flow.size(), float(x) + f.x, float(y) + f.y)) continue;
      if (camera_still) {
        residual_row[x] = std::hypot(f.x, f.y);
        continue;
      }
      // Sampson distance of (x_current, x_previous) to x_previous^T F x_current = 0.
      const cv::Vec3d x1(x, y, 1.0), x2(x + f.x, y + f.y, 1.0);
      const cv::Vec3d line_previous = F * x1;
      const cv::Vec3d line_current = F.t() * x2;
      const double error = x2.dot(line_previous);
      const double norm = line_previous[0] * line_previous[0] + line_previous[1] * line_previous[1] +
                          line_current[0] * line_current[0] + line_current[1] * line_current[1];
      residual_row[x] = norm > 0.0 ? static_cast<float>(std::abs(error) / std::sqrt(norm)) : 0.0f;
    }
  }
  return residual;
}

}  // namespace

MotionSegmenter::MotionSegmenter(const Options& options) : options_(options) {
  if (options.processing_width < 0 || options.grid_step < 1) {
    throw InputError("MotionSegmenter: processing_width = " + std::to_string(options.processing_width) +
                     ", grid_step = " + std::to_string(options.grid_step) + ", expected >= 0 and >= 1");
  }
  if (!(options.epipolar_threshold_px > 0.0) || !(options.ransac_threshold_px > 0.0) ||
      !(options.still_flow_px > 0.0)) {
    throw InputError("MotionSegmenter: thresholds " + std::to_string(options.epipolar_threshold_px) + ", " +
                     std::to_string(options.ransac_threshold_px) + ", " + std::to_string(options.still_flow_px) +
                     " px (epipolar, RANSAC, still), expected > 0");
  }
  if (options.opening_radius < 0 || options.closing_radius < 0 || options.dilation_radius < 0) {
    throw InputError("MotionSegmenter: radii " + std::to_string(options.opening_radius) + ", " +
                     std::to_string(options.closing_radius) + ", " + std::to_string(options.dilation_radius) +
                     " (opening, closing, dilation), expected >= 0");
  }
  if (!(options.min_area_fraction >= 0.0 && options.min_area_fraction < 1.0)) {
    throw InputError("MotionSegmenter: min_area_fraction = " + std::to_string(options.min_area_fraction) +
                     ", expected a value in [0, 1)");
  }
}

void MotionSegmenter::reset() {
  previous_grey_.release();
  previous_size_ = cv::Size();
  previous_timestamp_ = 0.0;
}

cv::Mat MotionSegmenter::segment(const SegmentationInput& input) {
  detail::check_segmentation_image(input.image, "MotionSegmenter", true);
  const bool first = previous_grey_.empty();
  if (!first && input.image.size() != previous_size_) {
    throw InputError("MotionSegmenter: image " + std::to_string(input.image.cols) + "x" +
                     std::to_string(input.image.rows) + " after frames of " + std::to_string(previous_size_.width) +
                     "x" + std::to_string(previous_size_.height) + " (call reset() between sequences)");
  }
  if (!first && !(input.timestamp > previous_timestamp_)) {
    throw InputError("MotionSegmenter: timestamp " + std::to_string(input.timestamp) + " s after " +
                     std::to_string(previous_timestamp_) + " s, expected strictly increasing timestamps");
  }
  cv::Mat grey = processing_grey(input.image, options_.processing_width);
  cv::Mat mask = cv::Mat::zeros(input.image.size(), CV_8UC1);
  if (!first) {
    cv::Mat flow;
    cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_FAST)->calc(grey, previous_grey_, flow);
    cv::Mat moving;
    cv::compare(motion_residual(flow, options_), options_.epipolar_threshold_px, moving, cv::CMP_GT);
    detail::morph(moving, cv::MORPH_OPEN, options_.opening_radius);
    detail::morph(moving, cv::MORPH_CLOSE, options_.closing_radius);
    detail::remove_small_regions(moving, detail::area_in_pixels(moving.size(), options_.min_area_fraction));
    cv::resize(moving, mask, input.image.size(), 0, 0, cv::INTER_NEAREST);
    detail::morph(mask, cv::MORPH_DILATE, options_.dilation_radius);
  }
  previous_grey_ = std::move(grey);
  previous_size_ = input.image.size();
  previous_timestamp_ = input.timestamp;
  return mask;
}

}  // namespace maskslam
