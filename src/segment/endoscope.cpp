#include "maskslam/segment/endoscope.hpp"

#include <array>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/segment/mask_ops.hpp"

namespace maskslam {
namespace {

void check_level(int value, const char* name) {
  if (value < 0 || value > 255) {
    throw InputError(std::string("EndoscopeSegmenter: ") + name + " = " + std::to_string(value) +
                     ", expected 0..255");
  }
}

// Median of `values` over the non-zero pixels of `where`; 0 when there are none.
int median_over(const cv::Mat& values, const cv::Mat& where) {
  std::array<int, 256> histogram{};
  int total = 0;
  for (int y = 0; y < values.rows; ++y) {
    const uchar* value_row = values.ptr<uchar>(y);
    const uchar* where_row = where.ptr<uchar>(y);
    for (int x = 0; x < values.cols; ++x) {
      if (where_row[x] == 0) continue;
      ++histogram[value_row[x]];
      ++total;
    }
  }
  int level = 0, seen = histogram[0];
  while (2 * seen < total) seen += histogram[++level];
  return level;
}

// Keeps the regions of `candidates` with enough area that touch `contact` (image frame and outside of
// the field of view).
cv::Mat regions_touching(const cv::Mat& candidates, const cv::Mat& contact, int min_area) {
  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(candidates, labels, stats, centroids, 8, CV_32S);
  std::vector<uchar> touching(static_cast<std::size_t>(count), 0);
  for (int y = 0; y < labels.rows; ++y) {
    const int* label_row = labels.ptr<int>(y);
    const uchar* contact_row = contact.ptr<uchar>(y);
    for (int x = 0; x < labels.cols; ++x) {
      if (contact_row[x] != 0) touching[label_row[x]] = 1;
    }
  }
  touching[0] = 0;
  for (int label = 1; label < count; ++label) {
    if (stats.at<int>(label, cv::CC_STAT_AREA) < min_area) touching[label] = 0;
  }
  cv::Mat kept(candidates.size(), CV_8UC1);
  for (int y = 0; y < labels.rows; ++y) {
    const int* label_row = labels.ptr<int>(y);
    uchar* kept_row = kept.ptr<uchar>(y);
    for (int x = 0; x < labels.cols; ++x) kept_row[x] = touching[label_row[x]] ? 255 : 0;
  }
  return kept;
}

}  // namespace

EndoscopeSegmenter::EndoscopeSegmenter(const Options& options) : options_(options) {
  check_level(options.max_saturation, "max_saturation");
  check_level(options.specular_value, "specular_value");
  check_level(options.min_value, "min_value");
  if (!(options.relative_saturation > 0.0 && options.relative_saturation <= 1.0)) {
    throw InputError("EndoscopeSegmenter: relative_saturation = " + std::to_string(options.relative_saturation) +
                     ", expected a value in (0, 1]");
  }
  if (options.processing_width < 0) {
    throw InputError("EndoscopeSegmenter: processing_width = " + std::to_string(options.processing_width) +
                     ", expected >= 0");
  }
  if (options.opening_radius < 0 || options.closing_radius < 0 || options.dilation_radius < 0) {
    throw InputError("EndoscopeSegmenter: radii " + std::to_string(options.opening_radius) + ", " +
                     std::to_string(options.closing_radius) + ", " + std::to_string(options.dilation_radius) +
                     " (opening, closing, dilation), expected >= 0");
  }
  if (!(options.min_area_fraction >= 0.0 && options.min_area_fraction < 1.0)) {
    throw InputError("EndoscopeSegmenter: min_area_fraction = " + std::to_string(options.min_area_fraction) +
                     ", expected a value in [0, 1)");
  }
}

cv::Mat EndoscopeSegmenter::segment(const SegmentationInput& input) const {
  detail::check_segmentation_image(input.image, "EndoscopeSegmenter", false);
  cv::Mat hsv;
  cv::cvtColor(detail::resized_to_width(input.image, options_.processing_width), hsv, cv::COLOR_BGR2HSV);
  std::array<cv::Mat, 3> planes;
  cv::split(hsv, planes.data());
  const cv::Mat& saturation = planes[1];
  const cv::Mat& value = planes[2];

  cv::Mat in_view;
  cv::compare(value, options_.min_value, in_view, cv::CMP_GE);
  const int threshold = std::min(options_.max_saturation,
                                 static_cast<int>(options_.relative_saturation * median_over(saturation, in_view)));

  cv::Mat pale, specular, candidates;
  cv::compare(saturation, threshold, pale, cv::CMP_LE);
  cv::compare(value, options_.specular_value, specular, cv::CMP_GE);
  cv::bitwise_and(pale | specular, in_view, candidates);
  detail::morph(candidates, cv::MORPH_OPEN, options_.opening_radius);
  detail::morph(candidates, cv::MORPH_CLOSE, options_.closing_radius);

  cv::Mat contact;
  cv::dilate(~in_view, contact, cv::Mat());
  contact.row(0).setTo(255);
  contact.row(contact.rows - 1).setTo(255);
  contact.col(0).setTo(255);
  contact.col(contact.cols - 1).setTo(255);
  cv::Mat mask = regions_touching(candidates, contact, detail::area_in_pixels(hsv.size(), options_.min_area_fraction));
  detail::morph(mask, cv::MORPH_DILATE, options_.dilation_radius);
  if (mask.size() != input.image.size()) cv::resize(mask, mask, input.image.size(), 0, 0, cv::INTER_NEAREST);
  return mask;
}

}  // namespace maskslam
