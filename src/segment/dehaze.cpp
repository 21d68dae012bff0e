#include "maskslam/segment/dehaze.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/segment/guided_filter.hpp"
#include "maskslam/segment/mask_ops.hpp"

namespace maskslam {
namespace {

cv::Mat channel_minimum(const std::vector<cv::Mat>& channels) {
  cv::Mat minimum = channels.front().clone();
  for (std::size_t c = 1; c < channels.size(); ++c) cv::min(minimum, channels[c], minimum);
  return minimum;
}

cv::Mat patch_minimum(const cv::Mat& values, int patch_size) {
  cv::Mat minimum;
  // erode's default border is the type's maximum, so windows are clipped at the image edge.
  cv::erode(values, minimum, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(patch_size, patch_size)));
  return minimum;
}

// Mean colour of the `count` brightest dark-channel pixels; ties at the cut are taken in raster order so the
// set is exactly `count` pixels and does not depend on anything but the image.
cv::Scalar atmospheric_light(const cv::Mat& image, const cv::Mat& dark, double fraction) {
  const int count = std::max(1, static_cast<int>(std::lround(fraction * dark.total())));
  std::array<int, 256> histogram{};
  for (int y = 0; y < dark.rows; ++y) {
    const uchar* row = dark.ptr<uchar>(y);
    for (int x = 0; x < dark.cols; ++x) ++histogram[row[x]];
  }
  int cut = 255, above = 0;
  while (above + histogram[cut] < count) above += histogram[cut--];
  int at_cut_left = count - above;
  const int channels = image.channels();
  std::array<double, 3> sum{};
  for (int y = 0; y < dark.rows; ++y) {
    const uchar* dark_row = dark.ptr<uchar>(y);
    const uchar* image_row = image.ptr<uchar>(y);
    for (int x = 0; x < dark.cols; ++x) {
      const bool take = dark_row[x] > cut || (dark_row[x] == cut && at_cut_left-- > 0);
      if (!take) continue;
      for (int c = 0; c < channels; ++c) sum[c] += image_row[x * channels + c];
    }
  }
  cv::Scalar light;
  for (int c = 0; c < channels; ++c) light[c] = sum[c] / count;
  return light;
}

void check_fraction(double value, const char* name, bool zero_allowed) {
  const bool ok = (zero_allowed ? value >= 0.0 : value > 0.0) && value <= 1.0;
  if (!ok) {
    throw InputError(std::string("Dehazer: ") + name + " = " + std::to_string(value) + ", expected a value in " +
                     (zero_allowed ? "[0, 1]" : "(0, 1]"));
  }
}

}  // namespace

Dehazer::Dehazer(const Options& options) : options_(options) {
  if (options.patch_size < 1 || options.patch_size % 2 == 0) {
    throw InputError("Dehazer: patch_size = " + std::to_string(options.patch_size) + ", expected an odd size >= 1");
  }
  check_fraction(options.omega, "omega", true);
  check_fraction(options.t0, "t0", true);
  check_fraction(options.bright_fraction, "bright_fraction", false);
  if (options.guided_radius < 1 || !(options.guided_eps > 0.0)) {
    throw InputError("Dehazer: guided_radius = " + std::to_string(options.guided_radius) +
                     ", guided_eps = " + std::to_string(options.guided_eps) + ", expected radius >= 1 and eps > 0");
  }
}

Dehazer::Estimate Dehazer::estimate(const cv::Mat& image) const {
  detail::check_segmentation_image(image, "Dehazer", true);
  std::vector<cv::Mat> channels;
  cv::split(image, channels);
  Estimate result;
  result.dark_channel = patch_minimum(channel_minimum(channels), options_.patch_size);
  result.atmospheric_light = atmospheric_light(image, result.dark_channel, options_.bright_fraction);

  std::vector<cv::Mat> normalised(channels.size());
  for (std::size_t c = 0; c < channels.size(); ++c) {
    // A black atmospheric light would divide by zero; one grey level is already "no haze".
    const double light = std::max(result.atmospheric_light[static_cast<int>(c)], 1.0);
    channels[c].convertTo(normalised[c], CV_32F, 1.0 / light);
  }
  const cv::Mat raw_transmission = 1.0 - options_.omega * patch_minimum(channel_minimum(normalised), options_.patch_size);

  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = image;
  }
  cv::Mat guide;
  grey.convertTo(guide, CV_32F, 1.0 / 255.0);
  result.transmission = guided_filter(guide, raw_transmission, options_.guided_radius, options_.guided_eps);
  cv::min(cv::max(result.transmission, 0.0), 1.0, result.transmission);
  return result;
}

cv::Mat Dehazer::recover(const cv::Mat& image, const Estimate& estimate) const {
  detail::check_segmentation_image(image, "Dehazer", true);
  if (estimate.transmission.type() != CV_32FC1 || estimate.transmission.size() != image.size()) {
    throw InputError("Dehazer::recover: transmission " + detail::mat_type_name(estimate.transmission.type()) + " " +
                     std::to_string(estimate.transmission.cols) + "x" + std::to_string(estimate.transmission.rows) +
                     ", expected CV_32FC1 of the image's size " + std::to_string(image.cols) + "x" +
                     std::to_string(image.rows));
  }
  const cv::Mat bounded = cv::max(estimate.transmission, options_.t0);
  std::vector<cv::Mat> channels;
  cv::split(image, channels);
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const double light = estimate.atmospheric_light[static_cast<int>(c)];
    cv::Mat value;
    channels[c].convertTo(value, CV_32F, 1.0, -light);
    cv::divide(value, bounded, value);
    value.convertTo(channels[c], CV_8U, 1.0, light);
  }
  cv::Mat recovered;
  cv::merge(channels, recovered);
  return recovered;
}

cv::Mat Dehazer::dehaze(const cv::Mat& image) const { return recover(image, estimate(image)); }

}  // namespace maskslam
