#include "maskslam/segment/mask_ops.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "maskslam/error.hpp"

namespace maskslam::detail {

std::string mat_type_name(int type) {
  static constexpr const char* kDepths[] = {"8U", "8S", "16U", "16S", "32S", "32F", "64F", "16F"};
  return std::string("CV_") + kDepths[CV_MAT_DEPTH(type)] + "C" + std::to_string(CV_MAT_CN(type));
}

void check_segmentation_image(const cv::Mat& image, const char* segmenter, bool accepts_grey) {
  const std::string expected = accepts_grey ? "CV_8UC1 or CV_8UC3" : "CV_8UC3 (BGR)";
  if (image.empty()) throw InputError(std::string(segmenter) + ": empty image, expected " + expected);
  const bool ok = image.type() == CV_8UC3 || (accepts_grey && image.type() == CV_8UC1);
  if (!ok) {
    throw InputError(std::string(segmenter) + ": image of type " + mat_type_name(image.type()) + " (" +
                     std::to_string(image.cols) + "x" + std::to_string(image.rows) + "), expected " + expected);
  }
}

cv::Mat disc(int radius) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

void morph(cv::Mat& mask, int op, int radius) {
  if (radius <= 0) return;
  // A constant border value that is neutral for the operation keeps regions touching the image edge intact.
  cv::morphologyEx(mask, mask, op, disc(radius), cv::Point(-1, -1), 1, cv::BORDER_CONSTANT,
                   cv::morphologyDefaultBorderValue());
}

void remove_small_regions(cv::Mat& mask, int min_area) {
  if (min_area <= 1) return;
  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<uchar> keep(static_cast<std::size_t>(count), 0);
  for (int label = 1; label < count; ++label) keep[label] = stats.at<int>(label, cv::CC_STAT_AREA) >= min_area;
  for (int y = 0; y < mask.rows; ++y) {
    const int* label_row = labels.ptr<int>(y);
    uchar* mask_row = mask.ptr<uchar>(y);
    for (int x = 0; x < mask.cols; ++x) mask_row[x] = keep[label_row[x]] ? 255 : 0;
  }
}

cv::Mat resized_to_width(const cv::Mat& image, int width) {
  if (width <= 0 || width == image.cols) return image;
  const int height = std::max(1, static_cast<int>(std::lround(double(image.rows) * width / image.cols)));
  cv::Mat resized;
  cv::resize(image, resized, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  return resized;
}

int area_in_pixels(const cv::Size& size, double fraction) {
  return std::max(1, static_cast<int>(std::lround(fraction * size.area())));
}

}  // namespace maskslam::detail
