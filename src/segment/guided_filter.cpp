#include "maskslam/segment/guided_filter.hpp"

#include <algorithm>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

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

// q = A I + B with A and B upsampled bilinearly (pixel centres aligned, as cv::resize) from the small
// coefficient images on the fly: two full-size temporaries fewer, whose page faults cost more than the
// arithmetic at 640x480 (profiled).
cv::Mat upsampled_affine(const cv::Mat& small_a, const cv::Mat& small_b, const cv::Mat& guide) {
  struct Tap {
    int low, high;
    float weight;
  };
  const auto taps = [](int small, int full) {
    std::vector<Tap> result(static_cast<std::size_t>(full));
    const double scale = double(small) / full;
    for (int i = 0; i < full; ++i) {
      const double source = std::clamp((i + 0.5) * scale - 0.5, 0.0, double(small - 1));
      const int low = static_cast<int>(source);
      result[static_cast<std::size_t>(i)] = {low, std::min(low + 1, small - 1), static_cast<float>(source - low)};
    }
    return result;
  };
  const std::vector<Tap> rows = taps(small_a.rows, guide.rows), cols = taps(small_a.cols, guide.cols);
  std::vector<float> line_a(static_cast<std::size_t>(small_a.cols)), line_b(line_a.size());
  cv::Mat output(guide.size(), CV_32FC1);
  for (int y = 0; y < guide.rows; ++y) {
    const Tap& row = rows[static_cast<std::size_t>(y)];
    const float* a0 = small_a.ptr<float>(row.low);
    const float* a1 = small_a.ptr<float>(row.high);
    const float* b0 = small_b.ptr<float>(row.low);
    const float* b1 = small_b.ptr<float>(row.high);
    for (int x = 0; x < small_a.cols; ++x) {
      line_a[static_cast<std::size_t>(x)] = a0[x] + row.weight * (a1[x] - a0[x]);
      line_b[static_cast<std::size_t>(x)] = b0[x] + row.weight * (b1[x] - b0[x]);
    }
    const float* in = guide.ptr<float>(y);
    float* out = output.ptr<float>(y);
    for (int x = 0; x < guide.cols; ++x) {
      const Tap& col = cols[static_cast<std::size_t>(x)];
      const float a = line_a[col.low] + col.weight * (line_a[col.high] - line_a[col.low]);
      const float b = line_b[col.low] + col.weight * (line_b[col.high] - line_b[col.low]);
      out[x] = a * in[x] + b;
    }
  }
  return output;
}

}  // namespace

cv::Mat guided_filter(const cv::Mat& guide, const cv::Mat& input, int radius, double eps, int subsample) {
  if (guide.type() != CV_32FC1 || input.type() != CV_32FC1 || guide.empty() || guide.size() != input.size()) {
    throw InputError("guided_filter: guide " + detail::mat_type_name(guide.type()) + " " +
                     std::to_string(guide.cols) + "x" + std::to_string(guide.rows) + " and input " +
                     detail::mat_type_name(input.type()) + " " + std::to_string(input.cols) + "x" +
                     std::to_string(input.rows) + ", expected two non-empty CV_32FC1 images of one size");
  }
  if (radius < 1 || !(eps > 0.0) || subsample < 1) {
    throw InputError("guided_filter: radius = " + std::to_string(radius) + ", eps = " + std::to_string(eps) +
                     ", subsample = " + std::to_string(subsample) + ", expected radius >= 1, eps > 0, subsample >= 1");
  }
  cv::Mat small_guide = guide, small_input = input;
  if (subsample > 1) {
    const cv::Size small_size(std::max(1, guide.cols / subsample), std::max(1, guide.rows / subsample));
    cv::resize(guide, small_guide, small_size, 0, 0, cv::INTER_AREA);
    cv::resize(input, small_input, small_size, 0, 0, cv::INTER_AREA);
    radius = std::max(1, radius / subsample);
  }
  const WindowMean mean(small_guide.size(), radius);
  const cv::Mat mean_guide = mean(small_guide);
  const cv::Mat mean_input = mean(small_input);
  const cv::Mat variance = mean(small_guide.mul(small_guide)) - mean_guide.mul(mean_guide);
  const cv::Mat covariance = mean(small_guide.mul(small_input)) - mean_guide.mul(mean_input);
  const cv::Mat a = covariance / (variance + eps);
  const cv::Mat b = mean_input - a.mul(mean_guide);
  if (subsample > 1) return upsampled_affine(mean(a), mean(b), guide);
  cv::Mat output;
  cv::multiply(mean(a), guide, output);
  output += mean(b);
  return output;
}

}  // namespace maskslam
