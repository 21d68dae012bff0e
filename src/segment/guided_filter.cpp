#include "maskslam/segment/guided_filter.hpp"

#include <opencv2/imgproc.hpp>
#include <string>

#include "maskslam/error.hpp"
#include "maskslam/segment/mask_ops.hpp"

namespace maskslam {
namespace {

// Sums over the window clipped to the image: zero padding adds nothing, and dividing by the clipped pixel
// count gives the true mean near the border instead of a reflected one.
class WindowMean {
 public:
  WindowMean(const cv::Size& size, int radius) : kernel_(2 * radius + 1, 2 * radius + 1) {
    cv::boxFilter(cv::Mat::ones(size, CV_32FC1), count_, CV_32F, kernel_, cv::Point(-1, -1), false,
                  cv::BORDER_CONSTANT);
  }

  cv::Mat operator()(const cv::Mat& values) const {
    cv::Mat sum;
    cv::boxFilter(values, sum, CV_32F, kernel_, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
    return sum / count_;
  }

 private:
  cv::Size kernel_;
  cv::Mat count_;
};

}  // namespace

cv::Mat guided_filter(const cv::Mat& guide, const cv::Mat& input, int radius, double eps) {
  if (guide.type() != CV_32FC1 || input.type() != CV_32FC1 || guide.empty() || guide.size() != input.size()) {
    throw InputError("guided_filter: guide " + detail::mat_type_name(guide.type()) + " " +
                     std::to_string(guide.cols) + "x" + std::to_string(guide.rows) + " and input " +
                     detail::mat_type_name(input.type()) + " " + std::to_string(input.cols) + "x" +
                     std::to_string(input.rows) + ", expected two non-empty CV_32FC1 images of one size");
  }
  if (radius < 1 || !(eps > 0.0)) {
    throw InputError("guided_filter: radius = " + std::to_string(radius) + ", eps = " + std::to_string(eps) +
                     ", expected radius >= 1 and eps > 0");
  }
  const WindowMean mean(guide.size(), radius);
  const cv::Mat mean_guide = mean(guide);
  const cv::Mat mean_input = mean(input);
  const cv::Mat variance = mean(guide.mul(guide)) - mean_guide.mul(mean_guide);
  const cv::Mat covariance = mean(guide.mul(input)) - mean_guide.mul(mean_input);
  const cv::Mat a = covariance / (variance + eps);
  const cv::Mat b = mean_input - a.mul(mean_guide);
  cv::Mat output = mean(a).mul(guide) + mean(b);
  return output;
}

}  // namespace maskslam
