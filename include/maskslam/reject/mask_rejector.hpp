#pragma once

#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "maskslam/concepts/rejector.hpp"
#include "maskslam/error.hpp"
#include "maskslam/reject/validate.hpp"

namespace maskslam {

/// Settings of MaskRejector.
struct MaskRejectorOptions {
  /// Grow the mask by this many pixels (a disc, at most MaskRejector::kMaxDilationRadius), so keypoints on an object's rim, whose patches straddle
  /// the moving edge, go too. 0 = the mask as it is. OrbExtractor, given this rejector's extraction_mask,
  /// already drops corners whose FAST ring touches it (OrbExtractorOptions::mask_support_radius); growing
  /// the mask also covers a segmenter's error at the rim.
  int dilation_radius = 0;
};

/// Drops keypoints whose pixel is masked, after growing the mask by `dilation_radius` pixels: the method of
/// the segmentation-based SLAM systems. An empty mask keeps everything.
class MaskRejector {
 public:
  using Options = MaskRejectorOptions;
  /// keep() scans a disc of this radius around each keypoint: 64 pixels (a tenth of a 640-pixel image) costs
  /// about 13k tests a keypoint, where 1000 would stall a frame for minutes.
  static constexpr int kMaxDilationRadius = 64;

  MaskRejector() = default;
  /// Throws InputError for a negative dilation radius.
  explicit MaskRejector(const Options& options) : options_(options) {
    if (options.dilation_radius < 0 || options.dilation_radius > kMaxDilationRadius) {
      throw InputError("MaskRejector: dilation_radius must be in 0.." + std::to_string(kMaxDilationRadius) + ", got " +
                       std::to_string(options.dilation_radius));
    }
  }

  /// keypoint i is dropped when a non-zero mask pixel lies within dilation_radius (Euclidean) of its pixel.
  std::vector<bool> keep(const std::vector<cv::KeyPoint>& keypoints, const RejectionContext& context) const {
    validate_rejection_input(keypoints, context, "MaskRejector");
    std::vector<bool> kept(keypoints.size(), true);
    if (context.mask.empty()) return kept;
    for (std::size_t i = 0; i < keypoints.size(); ++i) {
      kept[i] = !masked_near(context.mask, keypoint_pixel(keypoints[i], context.image_size));
    }
    return kept;
  }

  /// The mask grown by dilation_radius (a disc), 255 where keep() would drop a keypoint: what the extractor
  /// should avoid. Throws InputError unless the mask is CV_8UC1.
  cv::Mat extraction_mask(const cv::Mat& mask) const {
    if (mask.type() != CV_8UC1) throw InputError("MaskRejector: the mask must be CV_8UC1, got type " + std::to_string(mask.type()));
    cv::Mat binary = mask != 0;
    if (options_.dilation_radius == 0) return binary;
    // The same Euclidean disc as keep() scans, so the two agree pixel for pixel.
    const int r = options_.dilation_radius;
    cv::Mat disc(2 * r + 1, 2 * r + 1, CV_8UC1, cv::Scalar(0));
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) disc.at<std::uint8_t>(dy + r, dx + r) = dx * dx + dy * dy <= r * r;
    }
    cv::Mat grown;
    cv::dilate(binary, grown, disc, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
    return grown;
  }

  const Options& options() const noexcept { return options_; }

 private:
  // Scanning the disc around each keypoint costs O(keypoints x r^2) instead of dilating the whole mask,
  // which is less for the few hundred keypoints and small radii a frame has.
  bool masked_near(const cv::Mat& mask, cv::Point pixel) const {
    const int r = options_.dilation_radius;
    for (int dy = -r; dy <= r; ++dy) {
      const int y = pixel.y + dy;
      if (y < 0 || y >= mask.rows) continue;
      int half_width = r;
      while (half_width * half_width + dy * dy > r * r) --half_width;
      const std::uint8_t* row = mask.ptr<std::uint8_t>(y);
      const int x0 = std::max(0, pixel.x - half_width);
      const int x1 = std::min(mask.cols - 1, pixel.x + half_width);
      if (std::any_of(row + x0, row + x1 + 1, [](std::uint8_t value) { return value != 0; })) return true;
    }
    return false;
  }

  Options options_;
};

}  // namespace maskslam
