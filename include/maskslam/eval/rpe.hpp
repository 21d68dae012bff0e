#pragma once

// Relative pose error as in Sturm et al. (IROS 2012) and the TUM tool evaluate_rpe.py: for each pose pair
// (i, j) a fixed delta apart, E_ij = (Q_i^-1 Q_j)^-1 (P_i^-1 P_j), with Q the ground truth and P the
// estimate (T_world_camera). The translational error is |t(E_ij)|, the rotational error the angle of
// R(E_ij). RPE is blind to a rigid transform of the whole estimate, but not to its scale: with Sim3
// alignment (the monocular default) the estimate's relative translations are first multiplied by the
// Umeyama scale of its camera centres onto the ground truth's.
//
// The delta is counted in frames (j = i + delta over the associated poses) or in metres (j is the first
// pose whose ground-truth path length from i reaches delta; a pose with no such j yields no pair).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <utility>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/eval/association.hpp"
#include "maskslam/eval/error_statistics.hpp"
#include "maskslam/geometry/se3.hpp"
#include "maskslam/geometry/umeyama.hpp"
#include "maskslam/trajectory.hpp"

namespace maskslam {

/// What the RPE delta counts.
enum class RpeUnit { kFrames, kMetres };

/// How compute_rpe pairs, scales and spaces the poses.
struct RpeOptions {
  double delta = 1.0;  ///< frames (a positive integer) or metres (positive)
  RpeUnit unit = RpeUnit::kFrames;
  AlignmentModel alignment = AlignmentModel::kSim3;
  double max_time_difference = kDefaultMaxTimeDifference;  ///< seconds
  double time_offset = 0.0;                                ///< seconds, added to the estimate's timestamps
};

/// RPE of an estimate against ground truth.
struct RpeResult {
  ErrorStatistics translation;  ///< ground-truth units (metres)
  ErrorStatistics rotation;     ///< radians
  double scale = 1.0;           ///< applied to the estimate's relative translations
  std::size_t n = 0;            ///< number of pose pairs
};

/// RPE of already-paired poses (element k of each vector is the same instant), T_world_camera.
inline RpeResult compute_rpe(const std::vector<SE3d>& ground_truth, const std::vector<SE3d>& estimate,
                             const RpeOptions& options = {}) {
  if (ground_truth.size() != estimate.size()) {
    std::ostringstream message;
    message << "RPE: " << ground_truth.size() << " ground-truth poses but " << estimate.size() << " estimated poses";
    throw InputError(message.str());
  }
  if (!(options.delta > 0.0) || !std::isfinite(options.delta) ||
      (options.unit == RpeUnit::kFrames && options.delta != std::floor(options.delta))) {
    std::ostringstream message;
    message << "RPE: delta = " << options.delta << " must be "
            << (options.unit == RpeUnit::kFrames ? "a positive whole number of frames" : "a positive distance");
    throw InputError(message.str());
  }
  const std::size_t n = ground_truth.size();

  RpeResult result;
  if (options.alignment == AlignmentModel::kSim3) {
    Eigen::Matrix3Xd ground_truth_positions(3, static_cast<Eigen::Index>(n));
    Eigen::Matrix3Xd estimated_positions(3, static_cast<Eigen::Index>(n));
    for (std::size_t k = 0; k < n; ++k) {
      ground_truth_positions.col(static_cast<Eigen::Index>(k)) = ground_truth[k].translation();
      estimated_positions.col(static_cast<Eigen::Index>(k)) = estimate[k].translation();
    }
    result.scale = umeyama_alignment(estimated_positions, ground_truth_positions, AlignmentModel::kSim3).scale();
  }

  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  if (options.unit == RpeUnit::kFrames) {
    const auto step = static_cast<std::size_t>(options.delta);
    for (std::size_t i = 0; i + step < n; ++i) pairs.emplace_back(i, i + step);
  } else {
    std::vector<double> path_length(n, 0.0);
    for (std::size_t k = 1; k < n; ++k) {
      path_length[k] = path_length[k - 1] + (ground_truth[k].translation() - ground_truth[k - 1].translation()).norm();
    }
    std::size_t j = 0;
    for (std::size_t i = 0; i < n; ++i) {
      // Path length is non-decreasing, so the partner index only moves forward as i does.
      j = std::max(j, i + 1);
      while (j < n && path_length[j] - path_length[i] < options.delta) ++j;
      if (j >= n) break;
      pairs.emplace_back(i, j);
    }
  }
  if (pairs.empty()) {
    std::ostringstream message;
    message << "RPE: no pose pair is " << options.delta << (options.unit == RpeUnit::kFrames ? " frames" : " m")
            << " apart among " << n << " poses";
    throw InputError(message.str());
  }

  std::vector<double> translation_errors;
  std::vector<double> rotation_errors;
  translation_errors.reserve(pairs.size());
  rotation_errors.reserve(pairs.size());
  for (const auto& [i, j] : pairs) {
    const SE3d ground_truth_motion = ground_truth[i].inverse() * ground_truth[j];
    SE3d estimated_motion = estimate[i].inverse() * estimate[j];
    estimated_motion.translation() *= result.scale;
    const SE3d error = ground_truth_motion.inverse() * estimated_motion;
    translation_errors.push_back(error.translation().norm());
    rotation_errors.push_back(error.angle());
  }
  result.translation = summarize_errors(std::move(translation_errors), "RPE");
  result.rotation = summarize_errors(std::move(rotation_errors), "RPE");
  result.n = pairs.size();
  return result;
}

/// RPE of a trajectory against ground truth, poses paired by timestamp first.
inline RpeResult compute_rpe(const Trajectory& ground_truth, const Trajectory& estimate,
                             const RpeOptions& options = {}) {
  const AssociatedPoses poses =
      associate_poses(ground_truth, estimate, options.max_time_difference, options.time_offset,
                      options.alignment == AlignmentModel::kSim3 ? 3 : 2, "RPE");
  return compute_rpe(poses.ground_truth, poses.estimate, options);
}

}  // namespace maskslam
