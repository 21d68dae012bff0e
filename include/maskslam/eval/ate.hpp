#pragma once

// Absolute trajectory error as in Sturm et al., "A benchmark for the evaluation of RGB-D SLAM systems"
// (IROS 2012) and the TUM tools evaluate_ate.py / evaluate_ate_scale.py, which evo's `ape -a` / `ape -as`
// reproduce: associate poses by timestamp, align the estimated camera centres onto the ground truth with
// Umeyama (SE3, or Sim3 for monocular, where the map scale is arbitrary), then take the Euclidean
// distance of each aligned centre to its ground-truth centre, in ground-truth units.

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

#include "maskslam/eval/association.hpp"
#include "maskslam/eval/error_statistics.hpp"
#include "maskslam/geometry/umeyama.hpp"
#include "maskslam/trajectory.hpp"

namespace maskslam {

/// How compute_ate pairs and aligns the trajectories.
struct AteOptions {
  AlignmentModel alignment = AlignmentModel::kSim3;
  double max_time_difference = kDefaultMaxTimeDifference;  ///< seconds
  double time_offset = 0.0;                                ///< seconds, added to the estimate's timestamps
  /// Maps the estimate into the ground-truth frame instead of its own fit (`alignment` is then unused): the
  /// error of a run localised in a saved map, judged by the alignment of the run that made the map.
  std::optional<Sim3d> fixed_alignment = std::nullopt;
};

/// ATE of an estimate against ground truth.
struct AteResult {
  ErrorStatistics error;  ///< position error after alignment, ground-truth units (metres)
  double scale = 1.0;     ///< the Sim3 scale that maps the estimate onto the ground truth (1 for SE3)
  std::size_t n = 0;      ///< number of associated poses
  Sim3d T_gt_est;         ///< maps estimated positions into the ground-truth frame
};

/// ATE of already-paired camera centres (column i of each matrix is the same instant) under a given
/// alignment T_gt_est.
inline AteResult compute_ate(const Eigen::Matrix3Xd& ground_truth_positions,
                             const Eigen::Matrix3Xd& estimated_positions, const Sim3d& T_gt_est) {
  AteResult result;
  result.T_gt_est = T_gt_est;
  result.scale = result.T_gt_est.scale();
  std::vector<double> errors(static_cast<std::size_t>(estimated_positions.cols()));
  for (Eigen::Index i = 0; i < estimated_positions.cols(); ++i) {
    errors[static_cast<std::size_t>(i)] =
        (result.T_gt_est * Eigen::Vector3d(estimated_positions.col(i)) - ground_truth_positions.col(i)).norm();
  }
  result.error = summarize_errors(std::move(errors), "ATE");
  result.n = result.error.n;
  return result;
}

/// ATE of already-paired camera centres after their own Umeyama alignment.
inline AteResult compute_ate(const Eigen::Matrix3Xd& ground_truth_positions,
                             const Eigen::Matrix3Xd& estimated_positions, AlignmentModel alignment) {
  return compute_ate(ground_truth_positions, estimated_positions,
                     umeyama_alignment(estimated_positions, ground_truth_positions, alignment));
}

/// ATE of a trajectory against ground truth, poses paired by timestamp. Throws InputError when fewer
/// than 3 poses associate.
inline AteResult compute_ate(const Trajectory& ground_truth, const Trajectory& estimate,
                             const AteOptions& options = {}) {
  const AssociatedPoses poses =
      associate_poses(ground_truth, estimate, options.max_time_difference, options.time_offset, 3, "ATE");
  const Eigen::Index n = static_cast<Eigen::Index>(poses.estimate.size());
  Eigen::Matrix3Xd ground_truth_positions(3, n);
  Eigen::Matrix3Xd estimated_positions(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    ground_truth_positions.col(i) = poses.ground_truth[static_cast<std::size_t>(i)].translation();
    estimated_positions.col(i) = poses.estimate[static_cast<std::size_t>(i)].translation();
  }
  if (options.fixed_alignment) return compute_ate(ground_truth_positions, estimated_positions, *options.fixed_alignment);
  return compute_ate(ground_truth_positions, estimated_positions, options.alignment);
}

}  // namespace maskslam
