#pragma once

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "maskslam/concepts/rejector.hpp"
#include "maskslam/error.hpp"
#include "maskslam/features/matcher.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/reject/validate.hpp"

namespace maskslam {

/// Settings of EpipolarRejector.
struct EpipolarRejectorOptions {
  /// Where a keypoint's partner is looked for in the previous frame: within this many pixels of the
  /// keypoint's own position (frame-to-frame motion is small).
  float search_radius = 40.0f;
  /// Acceptance of the frame-to-frame matches.
  MatcherOptions matching = {};
  /// RANSAC inlier distance (pixels) and confidence for the fundamental matrix.
  double ransac_threshold = 1.0;
  double ransac_confidence = 0.99;
  /// A matched keypoint farther than this from its epipolar line is dropped. In pixels of the keypoint's
  /// own pyramid level (size / kOrbPatchSize level-0 pixels each), since coarse keypoints sit less precisely.
  double epipolar_threshold = 1.0;
  /// With fewer matches than this the geometry is not trusted and every keypoint is kept.
  int min_matches = 20;
};

/// Moving-consistency check in the manner of DS-SLAM: match the keypoints to the previous frame, estimate
/// the dominant (static-scene) fundamental matrix with RANSAC, and drop keypoints whose match lies too far
/// from its epipolar line. Unmatched keypoints, and every keypoint when there is no previous frame,
/// no descriptors or too few matches, are kept: the check can only accuse what it can see move. Motion
/// along the epipolar line goes unnoticed, which is why it is usually chained after a MaskRejector.
class EpipolarRejector {
 public:
  using Options = EpipolarRejectorOptions;

  EpipolarRejector() = default;
  /// Throws InputError for non-positive radius or thresholds, a confidence outside (0, 1) or
  /// min_matches below 8 (the fundamental matrix needs 8 points).
  explicit EpipolarRejector(const Options& options) : options_(options) {
    const auto reject = [](const std::string& what) { throw InputError("EpipolarRejector: " + what); };
    if (!(options.search_radius > 0.0f))
      reject("search_radius must be positive, got " + std::to_string(options.search_radius));
    if (!(options.ransac_threshold > 0.0)) {
      reject("ransac_threshold must be positive, got " + std::to_string(options.ransac_threshold));
    }
    if (!(options.ransac_confidence > 0.0 && options.ransac_confidence < 1.0)) {
      reject("ransac_confidence must be in (0, 1), got " + std::to_string(options.ransac_confidence));
    }
    if (!(options.epipolar_threshold > 0.0)) {
      reject("epipolar_threshold must be positive, got " + std::to_string(options.epipolar_threshold));
    }
    if (options.min_matches < 8) reject("min_matches must be at least 8, got " + std::to_string(options.min_matches));
  }

  std::vector<bool> keep(const std::vector<cv::KeyPoint>& keypoints, const RejectionContext& context) const {
    validate_rejection_input(keypoints, context, "EpipolarRejector");
    std::vector<bool> kept(keypoints.size(), true);
    if (keypoints.empty() || context.descriptors.empty() || context.previous_descriptors.empty()) return kept;

    const FeatureView current(keypoints, context.descriptors);
    const FeatureView previous(context.previous_keypoints, context.previous_descriptors);
    const KeypointGrid previous_grid(context.previous_keypoints, context.image_size);
    std::vector<cv::Point2f> expected(keypoints.size());
    std::transform(keypoints.begin(), keypoints.end(), expected.begin(), [](const cv::KeyPoint& k) { return k.pt; });
    const std::vector<cv::DMatch> matches =
        match_in_window(current, expected, previous, previous_grid, options_.search_radius, options_.matching);
    if (matches.size() < static_cast<std::size_t>(options_.min_matches)) return kept;

    std::vector<cv::Point2f> previous_points;
    std::vector<cv::Point2f> current_points;
    for (const cv::DMatch& match : matches) {
      previous_points.push_back(context.previous_keypoints[static_cast<std::size_t>(match.trainIdx)].pt);
      current_points.push_back(keypoints[static_cast<std::size_t>(match.queryIdx)].pt);
    }
    // x_current^T F x_previous = 0. OpenCV's RANSAC seeds its generator the same way on every call, so the
    // estimate, and with it the decisions, are repeatable.
    const cv::Mat F = cv::findFundamentalMat(previous_points, current_points, cv::FM_RANSAC, options_.ransac_threshold,
                                             options_.ransac_confidence);
    if (F.rows != 3 || F.cols != 3) return kept;
    cv::Matx33d F_current_previous;
    F.convertTo(F_current_previous, CV_64F);

    for (std::size_t m = 0; m < matches.size(); ++m) {
      const cv::KeyPoint& now = keypoints[static_cast<std::size_t>(matches[m].queryIdx)];
      const cv::KeyPoint& before = context.previous_keypoints[static_cast<std::size_t>(matches[m].trainIdx)];
      const cv::Vec3d line = F_current_previous * cv::Vec3d(before.pt.x, before.pt.y, 1.0);
      const double norm = std::hypot(line[0], line[1]);
      if (norm == 0.0) continue;
      const double distance = std::abs(line[0] * now.pt.x + line[1] * now.pt.y + line[2]) / norm;
      const double level_scale = std::max(
          {1.0, static_cast<double>(now.size) / kOrbPatchSize, static_cast<double>(before.size) / kOrbPatchSize});
      if (distance > options_.epipolar_threshold * level_scale)
        kept[static_cast<std::size_t>(matches[m].queryIdx)] = false;
    }
    return kept;
  }

  const Options& options() const noexcept { return options_; }

 private:
  Options options_;
};

}  // namespace maskslam
