#pragma once

#include <algorithm>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace maskslam {

/// A grey CV_8UC1 image full of corners, for exercising feature code in tests and benchmarks: random filled
/// rectangles, circles and triangles of random intensity on a mid-grey background, lightly smoothed. The
/// same size and seed give the same pixels on every platform (cv::RNG, not <random>).
inline cv::Mat synthetic_texture(cv::Size size, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat image(size, CV_8UC1, cv::Scalar(128));
  const int n_shapes = std::max(1, size.area() / 500);
  const int extent = std::max(4, std::min(size.width, size.height) / 10);
  for (int i = 0; i < n_shapes; ++i) {
    const cv::Point center(rng.uniform(0, size.width), rng.uniform(0, size.height));
    const cv::Scalar intensity(rng.uniform(0, 256));
    switch (rng.uniform(0, 3)) {
      case 0: {
        const cv::Point corner = center + cv::Point(rng.uniform(3, extent), rng.uniform(3, extent));
        cv::rectangle(image, center, corner, intensity, cv::FILLED);
        break;
      }
      case 1:
        cv::circle(image, center, rng.uniform(2, extent / 2 + 3), intensity, cv::FILLED, cv::LINE_AA);
        break;
      default: {
        const cv::Point triangle[3] = {center,
                                       center + cv::Point(rng.uniform(-extent, extent), rng.uniform(-extent, extent)),
                                       center + cv::Point(rng.uniform(-extent, extent), rng.uniform(-extent, extent))};
        cv::fillConvexPoly(image, triangle, 3, intensity, cv::LINE_AA);
        break;
      }
    }
  }
  cv::GaussianBlur(image, image, cv::Size(3, 3), 0.7);
  return image;
}

}  // namespace maskslam
