#pragma once

// A second drift check that needs no ground truth: how far the map's scale wanders over a run. Monocular
// SLAM fixes its scale when it initialises; a camera kept at a steady distance from the scene (a survey, a car
// in a street, an endoscope in a lumen) keeps the median depth of the points it tracks within a small factor
// of where it began, while a map whose scale collapses or swells takes that depth with it, and every step over
// its depth still looks smooth to find_motion_jumps (docs/slam.md, "Drift: motion against the depth it is seen
// at"). A camera that really walks up to a wall changes it too, so only a large change is worth a warning.
//
//   std::vector<std::optional<double>> depth = ...;      // per frame: median depth it tracked, or none
//   const DepthScale scale = depth_scale_change(depth);  // scale.change: largest smoothed depth over smallest

#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/eval/error_statistics.hpp"

namespace maskslam {

/// The programs warn above this change (report.json's drift.depth_scale_change). On the rendered worlds' runs
/// with a good ATE it stayed at or below 2.42, on the diverging ones it reached 4.83-358; on the real samples
/// long enough to judge, 1.04 and 1.58. So 10 warns only where the scale has surely moved, unless the camera
/// did travel ten times nearer to or farther from the scene.
inline constexpr double kDepthScaleWarnAbove = 10.0;

/// Settings of depth_scale_change; InputError outside the stated ranges.
struct DepthScaleOptions {
  /// The smoothed depth is the median of this many consecutive frames with a depth, >= 1.
  std::size_t window = 50;
  /// A window starts every `stride` frames with a depth, >= 1.
  std::size_t stride = 10;
  /// Frames with a depth left out at the start, while the young map settles.
  std::size_t skip = 10;
};

/// What depth_scale_change found.
struct DepthScale {
  /// Frames given a depth, and windows judged (0 when there are fewer than skip + window frames).
  std::size_t frames = 0;
  std::size_t windows = 0;
  /// The largest window median over the smallest, >= 1 (1 when no window was judged).
  double change = 1.0;
  /// Frame indices of the first frame of the largest and of the smallest window.
  std::size_t largest_frame = 0;
  std::size_t smallest_frame = 0;
};

/// `depth[i]`: the median depth of the points frame i tracked, empty where it has none (not tracked). Values
/// that are not finite and positive are InputError.
inline DepthScale depth_scale_change(const std::vector<std::optional<double>>& depth, const DepthScaleOptions& options = {}) {
  if (options.window < 1 || options.stride < 1) throw InputError("depth_scale_change: window and stride must be >= 1");
  std::vector<double> values;
  std::vector<std::size_t> frames;
  for (std::size_t i = 0; i < depth.size(); ++i) {
    if (!depth[i]) continue;
    if (!std::isfinite(*depth[i]) || !(*depth[i] > 0)) {
      throw InputError("depth_scale_change: frame " + std::to_string(i) + "'s depth " + std::to_string(*depth[i]) +
                       " is not a finite positive number");
    }
    values.push_back(*depth[i]);
    frames.push_back(i);
  }
  DepthScale result;
  result.frames = values.size();
  double largest = 0.0, smallest = 0.0;
  for (std::size_t start = options.skip; start + options.window <= values.size(); start += options.stride) {
    const auto first = values.begin() + std::ptrdiff_t(start);
    const double median = summarize_errors(std::vector<double>(first, first + std::ptrdiff_t(options.window)), "depth_scale_change").median;
    if (result.windows == 0 || median > largest) {
      largest = median;
      result.largest_frame = frames[start];
    }
    if (result.windows == 0 || median < smallest) {
      smallest = median;
      result.smallest_frame = frames[start];
    }
    ++result.windows;
  }
  if (result.windows > 0) result.change = largest / smallest;
  return result;
}

}  // namespace maskslam
