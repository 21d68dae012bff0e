#include "maskslam/segment/underwater.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "maskslam/error.hpp"
#include "maskslam/segment/mask_ops.hpp"

namespace maskslam {
namespace {

// The seed's 5x5 Sobel pair (its equations 17 and 18) is separable: a derivative [2 1 0 -1 -2] across and a
// smoothing [1 1 2 1 1] along. On a ramp of slope s the response is 10 * 6 * s, hence the 1/60 that makes
// the magnitude read in grey levels per pixel.
cv::Mat sobel5_magnitude(const cv::Mat& grey) {
  const cv::Matx<float, 5, 1> derivative(2, 1, 0, -1, -2);
  const cv::Matx<float, 5, 1> smoothing(1.0f / 60, 1.0f / 60, 2.0f / 60, 1.0f / 60, 1.0f / 60);
  cv::Mat gx, gy, magnitude;
  cv::sepFilter2D(grey, gx, CV_32F, derivative, smoothing, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
  cv::sepFilter2D(grey, gy, CV_32F, smoothing, derivative, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
  cv::magnitude(gx, gy, magnitude);
  return magnitude;
}

}  // namespace

UnderwaterSegmenter::UnderwaterSegmenter(const Options& options) : options_(options), dehazer_(options.dehazer) {
  if (options.median_size < 1 || options.median_size % 2 == 0) {
    throw InputError("UnderwaterSegmenter: median_size = " + std::to_string(options.median_size) +
                     ", expected an odd size >= 1");
  }
  if (!(options.gradient_threshold > 0.0) || options.processing_width < 0) {
    throw InputError("UnderwaterSegmenter: gradient_threshold = " + std::to_string(options.gradient_threshold) +
                     ", processing_width = " + std::to_string(options.processing_width) + ", expected > 0 and >= 0");
  }
  if (std::min({options.closing_radius, options.dilation_radius, options.opening_radius, options.erosion_radius}) < 0) {
    throw InputError("UnderwaterSegmenter: radii " + std::to_string(options.closing_radius) + ", " +
                     std::to_string(options.dilation_radius) + ", " + std::to_string(options.opening_radius) + ", " +
                     std::to_string(options.erosion_radius) + " (closing, dilation, opening, erosion), expected >= 0");
  }
  if (!(options.min_area_fraction >= 0.0 && options.min_area_fraction < 1.0)) {
    throw InputError("UnderwaterSegmenter: min_area_fraction = " + std::to_string(options.min_area_fraction) +
                     ", expected a value in [0, 1)");
  }
}

cv::Mat UnderwaterSegmenter::structure(const cv::Mat& image) const {
  detail::check_segmentation_image(image, "UnderwaterSegmenter", true);
  cv::Mat working = detail::resized_to_width(image, options_.processing_width);
  if (options_.dehaze) working = dehazer_.dehaze(working);
  cv::Mat grey;
  if (working.channels() == 3) {
    cv::cvtColor(working, grey, cv::COLOR_BGR2GRAY);
  } else {
    grey = working;
  }
  cv::medianBlur(grey, grey, options_.median_size);
  cv::Mat kept;
  cv::compare(sobel5_magnitude(grey), options_.gradient_threshold, kept, cv::CMP_GT);
  detail::morph(kept, cv::MORPH_CLOSE, options_.closing_radius);
  detail::morph(kept, cv::MORPH_DILATE, options_.dilation_radius);
  detail::morph(kept, cv::MORPH_OPEN, options_.opening_radius);
  detail::morph(kept, cv::MORPH_ERODE, options_.erosion_radius);
  detail::remove_small_regions(kept, detail::area_in_pixels(kept.size(), options_.min_area_fraction));
  if (kept.size() != image.size()) cv::resize(kept, kept, image.size(), 0, 0, cv::INTER_NEAREST);
  return kept;
}

cv::Mat UnderwaterSegmenter::segment(const SegmentationInput& input) const {
  cv::Mat rejected;
  cv::bitwise_not(structure(input.image), rejected);
  return rejected;
}

}  // namespace maskslam
