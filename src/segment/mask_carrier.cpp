#include "maskslam/segment/mask_carrier.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <string>

#include "maskslam/error.hpp"
#include "maskslam/segment/mask_ops.hpp"

namespace maskslam {
namespace {

cv::Mat grey(const cv::Mat& image) {
  if (image.type() == CV_8UC1) return image;
  cv::Mat out;
  cv::cvtColor(image, out, cv::COLOR_BGR2GRAY);
  return out;
}

}  // namespace

MaskCarrier::MaskCarrier(const MaskCarrierOptions& options) : options_(options) {
  if (!(options.grow_per_frame >= 0.0) || !std::isfinite(options.grow_per_frame) || options.max_grow < 0 ||
      options.max_grow > 64 || !(options.flow_scale >= 0.1 && options.flow_scale <= 1.0)) {
    throw InputError("MaskCarrier: grow_per_frame must be finite and >= 0, max_grow in 0..64, flow_scale in 0.1..1");
  }
  // The fast preset: at 640x480 a few milliseconds, and displacements of tens of pixels through its pyramid.
  flow_ = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_FAST);
}

cv::Mat MaskCarrier::carry(const cv::Mat& mask, const cv::Mat& source_image, const cv::Mat& image, int age_frames) {
  const auto check = [&](const cv::Mat& m, const char* what) {
    if (m.empty() || m.size() != mask.size() || (m.type() != CV_8UC1 && m.type() != CV_8UC3)) {
      throw InputError(std::string("MaskCarrier: ") + what + " must be CV_8UC1 or CV_8UC3 of the mask's size, got " +
                       detail::mat_type_name(m.type()) + " " + std::to_string(m.cols) + "x" + std::to_string(m.rows));
    }
  };
  if (mask.empty() || mask.type() != CV_8UC1) throw InputError("MaskCarrier: the mask must be CV_8UC1");
  check(source_image, "the mask's image");
  check(image, "the image");
  if (age_frames <= 0) return mask.clone();

  cv::Mat carried;
  if (options_.method == MaskCarry::Flow) {
    // DIS starts from the flow it is handed when that has the right size, so it gets an empty one; the
    // full-size flow of the scaled path is kept instead (a fresh one costs more in page faults than the
    // scaled flow itself).
    cv::Mat& flow = flow_buffer_;
    coarse_flow_.release();
    if (options_.flow_scale < 1.0) {
      const auto scaled = [&](const cv::Mat& m, cv::Mat& out) -> const cv::Mat& {
        cv::resize(grey(m), out, cv::Size(), options_.flow_scale, options_.flow_scale, cv::INTER_AREA);
        return out;
      };
      flow_->calc(scaled(image, scaled_image_), scaled(source_image, scaled_source_), coarse_flow_);
      cv::resize(coarse_flow_, flow, mask.size(), 0, 0, cv::INTER_LINEAR);
      cv::multiply(flow, cv::Scalar(double(mask.cols) / coarse_flow_.cols, double(mask.rows) / coarse_flow_.rows),
                   flow);
    } else {
      flow.release();
      flow_->calc(grey(image), grey(source_image), flow);
    }
    // In place, the flow becomes the map remap reads: each pixel's origin in the mask's image.
    for (int y = 0; y < flow.rows; ++y) {
      auto* f = flow.ptr<cv::Vec2f>(y);
      for (int x = 0; x < flow.cols; ++x) f[x] += cv::Vec2f(float(x), float(y));
    }
    // Pixels whose origin lies outside the mask's image were not seen then: nothing says they are untrusted.
    cv::remap(mask, carried, flow, cv::noArray(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
  } else {
    carried = mask.clone();
  }
  const int grow = int(std::lround(std::min(double(options_.max_grow), options_.grow_per_frame * age_frames)));
  if (grow > 0) {
    cv::dilate(carried, carried, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * grow + 1, 2 * grow + 1}));
  }
  return carried;
}

}  // namespace maskslam
