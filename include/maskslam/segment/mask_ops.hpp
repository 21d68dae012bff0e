#pragma once

// Helpers the shipped segmenters share: input validation with readable messages and the morphology steps
// every weight-free pipeline ends with. Internal; the public face is the segmenters themselves.

#include <opencv2/core.hpp>
#include <string>

namespace maskslam::detail {

/// "CV_8UC3", "CV_32FC1", ... for error messages.
std::string mat_type_name(int type);

/// Throws InputError unless `image` is non-empty and CV_8UC3, or CV_8UC1 when `accepts_grey`.
void check_segmentation_image(const cv::Mat& image, const char* segmenter, bool accepts_grey);

/// An elliptical structuring element of diameter 2 * radius + 1.
cv::Mat disc(int radius);

/// Applies cv::morphologyEx(op) with a disc; radius 0 leaves the mask untouched.
void morph(cv::Mat& mask, int op, int radius);

/// Zeroes the 8-connected regions of the 0/255 `mask` smaller than `min_area` pixels.
void remove_small_regions(cv::Mat& mask, int min_area);

/// `image` resized (INTER_AREA) to `width` with its aspect ratio kept; width 0 or equal returns it as is.
cv::Mat resized_to_width(const cv::Mat& image, int width);

/// `fraction` of the image area in pixels, at least 1.
int area_in_pixels(const cv::Size& size, double fraction);

}  // namespace maskslam::detail
