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
      options.max_grow > 64) {
    throw InputError("MaskCarrier: grow_per_frame must be finite and >= 0, max_grow in 0..64");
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
    cv::Mat flow;
    flow_->calc(grey(image), grey(source_image), flow);
    cv::Mat map(flow.size(), CV_32FC2);
    for (int y = 0; y < flow.rows; ++y) {
      const auto* f = flow.ptr<cv::Vec2f>(y);
      auto* m = map.ptr<cv::Vec2f>(y);
      for (int x = 0; x < flow.cols; ++x) m[x] = cv::Vec2f(float(x) + f[x][0], float(y) + f[x][1]);
    }
    // Pixels whose origin lies outside the mask's image were not seen then: nothing says they are untrusted.
    cv::remap(mask, carried, map, cv::noArray(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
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
