#pragma once

// A drift check that needs no ground truth: jumps in the camera's per-frame motion measured against the
// depth of what it sees. Monocular scale is arbitrary, but the step between consecutive tracked frames over
// the median depth of the points they track is not: a camera moving smoothly keeps it within a small
// factor of its recent median (at most 1.71x on the rendered worlds' good runs), and a track that follows
// moving objects as if they were static stalls and leaps (37x and 63x on the dynamic driving world, 9.75x on
// the underwater one, without rejection; docs/slam.md, "What a run reports").
//
//   std::vector<std::optional<double>> motion = ...;   // per frame: step / median depth, or none
//   const MotionJumps jumps = find_motion_jumps(motion);
//   if (jumps.flagged()) ...                            // jumps.indices: the frames that leapt

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "maskslam/error.hpp"

namespace maskslam {

/// Settings of find_motion_jumps; InputError outside the stated ranges.
struct MotionJumpOptions {
  /// A step is a jump when it exceeds this many times its reference, > 1.
  double ratio = 5.0;
  /// The reference is the median of up to this many preceding steps, >= 1 (100: about 3 s at 30 fps, so a
  /// camera that speeds up gradually moves its reference along).
  std::size_t window = 100;
  /// Steps needed before one is judged, 1..window.
  std::size_t warm_up = 10;
  /// The reference never falls below this (motion over depth), >= 0: a camera that stood still (a car at
  /// a light) and moves off again would otherwise leap from a median of noise.
  double still = 0.003;
};

/// What find_motion_jumps found.
struct MotionJumps {
  /// Steps given (frames with a value), and their median.
  std::size_t steps = 0;
  double median = 0.0;
  /// The largest step over its reference, and the frame index of that step; 0 when no step was judged.
  double worst_ratio = 0.0;
  std::size_t worst_index = 0;
  /// Frame indices of the jumps, in order.
  std::vector<std::size_t> indices;

  bool flagged() const { return !indices.empty(); }
};

/// `motion[i]`: frame i's step from frame i - 1 over its median depth, empty where there is none (a frame or
/// its predecessor not tracked, a map correction between them). Non-finite or negative values are InputError.
inline MotionJumps find_motion_jumps(const std::vector<std::optional<double>>& motion,
                                     const MotionJumpOptions& options = {}) {
  if (!(options.ratio > 1) || options.window < 1 || options.warm_up < 1 || options.warm_up > options.window ||
      !(options.still >= 0) || !std::isfinite(options.still) || !std::isfinite(options.ratio)) {
    throw InputError("find_motion_jumps: ratio must be > 1, window >= 1, warm_up in 1..window, still >= 0");
  }
  // The upper median (the middle element, the higher of two), taken from a copy.
  const auto upper_median = [](std::vector<double> values) {
    std::nth_element(values.begin(), values.begin() + std::ptrdiff_t(values.size() / 2), values.end());
    return values[values.size() / 2];
  };
  MotionJumps result;
  std::vector<double> steps;
  for (std::size_t i = 0; i < motion.size(); ++i) {
    if (!motion[i]) continue;
    const double step = *motion[i];
    if (!std::isfinite(step) || step < 0) {
      throw InputError("find_motion_jumps: frame " + std::to_string(i) + "'s motion " + std::to_string(step) +
                       " is not a finite non-negative number");
    }
    if (steps.size() >= options.warm_up) {
      const std::vector<double> recent(steps.end() - std::ptrdiff_t(std::min(options.window, steps.size())), steps.end());
      const double reference = std::max(upper_median(recent), options.still);
      if (reference > 0) {
        const double ratio = step / reference;
        if (ratio > result.worst_ratio) {
          result.worst_ratio = ratio;
          result.worst_index = i;
        }
        if (ratio > options.ratio) result.indices.push_back(i);
      }
    }
    steps.push_back(step);
  }
  result.steps = steps.size();
  if (!steps.empty()) result.median = upper_median(steps);
  return result;
}

}  // namespace maskslam
