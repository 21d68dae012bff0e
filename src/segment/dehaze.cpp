#include "maskslam/segment/dehaze.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "maskslam/error.hpp"
#include "maskslam/segment/guided_filter.hpp"
#include "maskslam/segment/mask_ops.hpp"

namespace maskslam {
namespace {

// The per-pixel loops below replace chains of whole-image OpenCV calls: at 320x240 the page faults of their
// full-size temporaries cost more than the arithmetic (profiled: 9 of the 10 ms of an estimate).

cv::Mat channel_minimum(const cv::Mat& image) {
  const int channels = image.channels();
  cv::Mat minimum(image.size(), CV_8UC1);
  for (int y = 0; y < image.rows; ++y) {
    const uchar* in = image.ptr<uchar>(y);
    uchar* out = minimum.ptr<uchar>(y);
    for (int x = 0; x < image.cols; ++x, in += channels) {
      uchar value = in[0];
      for (int c = 1; c < channels; ++c) value = std::min(value, in[c]);
      out[x] = value;
    }
  }
  return minimum;
}

// t = 1 - omega min_c(P_c / A_c), P the patch minima of the image.
cv::Mat raw_transmission(const cv::Mat& patch_minima, const cv::Scalar& light, double omega) {
  const int channels = patch_minima.channels();
  std::array<float, 3> inverse_light{};
  // A black atmospheric light would divide by zero; one grey level is already "no haze".
  for (int c = 0; c < channels; ++c) inverse_light[c] = static_cast<float>(1.0 / std::max(light[c], 1.0));
  const float weight = static_cast<float>(omega);
  cv::Mat transmission(patch_minima.size(), CV_32FC1);
  for (int y = 0; y < patch_minima.rows; ++y) {
    const uchar* in = patch_minima.ptr<uchar>(y);
    float* out = transmission.ptr<float>(y);
    for (int x = 0; x < patch_minima.cols; ++x, in += channels) {
      float value = in[0] * inverse_light[0];
      for (int c = 1; c < channels; ++c) value = std::min(value, in[c] * inverse_light[c]);
      out[x] = 1.0f - weight * value;
    }
  }
  return transmission;
}

// Per channel, for multi-channel images too.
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
  if (options.guided_radius < 1 || !(options.guided_eps > 0.0) || options.guided_subsample < 1) {
    throw InputError("Dehazer: guided_radius = " + std::to_string(options.guided_radius) +
                     ", guided_eps = " + std::to_string(options.guided_eps) + ", guided_subsample = " +
                     std::to_string(options.guided_subsample) + ", expected radius >= 1, eps > 0 and subsample >= 1");
  }
}

Dehazer::Estimate Dehazer::estimate(const cv::Mat& image) const {
  detail::check_segmentation_image(image, "Dehazer", true);
  // The patch minimum commutes with the minimum over channels and with dividing a channel by its (positive)
  // atmospheric light, so one 8-bit erosion of the image serves both dark channels, exactly.
  const cv::Mat patch_minima = patch_minimum(image, options_.patch_size);
  Estimate result;
  result.dark_channel = channel_minimum(patch_minima);
  result.atmospheric_light = atmospheric_light(image, result.dark_channel, options_.bright_fraction);
  const cv::Mat raw = raw_transmission(patch_minima, result.atmospheric_light, options_.omega);

  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = image;
  }
  cv::Mat guide;
  grey.convertTo(guide, CV_32F, 1.0 / 255.0);
  result.transmission =
      guided_filter(guide, raw, options_.guided_radius, options_.guided_eps, options_.guided_subsample);
  cv::max(result.transmission, 0.0, result.transmission);
  cv::min(result.transmission, 1.0, result.transmission);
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
  const int channels = image.channels();
  std::array<float, 3> light{};
  for (int c = 0; c < channels; ++c) light[c] = static_cast<float>(estimate.atmospheric_light[c]);
  const float t0 = static_cast<float>(options_.t0);
  cv::Mat recovered(image.size(), image.type());
  for (int y = 0; y < image.rows; ++y) {
    const uchar* in = image.ptr<uchar>(y);
    const float* transmission = estimate.transmission.ptr<float>(y);
    uchar* out = recovered.ptr<uchar>(y);
    for (int x = 0; x < image.cols; ++x) {
      const float inverse = 1.0f / std::max(transmission[x], t0);
      for (int c = 0; c < channels; ++c, ++in, ++out) *out = cv::saturate_cast<uchar>((*in - light[c]) * inverse + light[c]);
    }
  }
  return recovered;
}

cv::Mat Dehazer::dehaze(const cv::Mat& image) const { return recover(image, estimate(image)); }

}  // namespace maskslam
