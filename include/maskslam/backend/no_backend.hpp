#pragma once

// Visual odometry without bundle adjustment: the Backend that never moves the map, so that a comparison
// isolates what local and global BA add. Tracking still needs each frame's pose from its 2D-3D matches,
// which is not bundle adjustment, so optimize_pose refines the pose with the Eigen Levenberg-Marquardt of
// geometry/pnp.hpp (Huber loss, then the same chi-square inlier test as CeresBackend).

#include <cstddef>
#include <vector>

#include "maskslam/backend/bundle_problem.hpp"
#include "maskslam/geometry/pnp.hpp"

namespace maskslam {

/// Backend that leaves keyframes and points as they are and only locates single frames; models
/// maskslam::Backend.
class NoBackend {
 public:
  struct Options {
    /// Levenberg-Marquardt iterations of the pose refinement.
    int pose_iterations = 10;
    /// Huber threshold on the whitened reprojection error, as in CeresBackend.
    double huber_delta = 2.447651936;
  };

  NoBackend() = default;
  explicit NoBackend(const Options& options) : options_(options) {}

  /// Validates the problem like every Backend (InputError for a bad camera or index), then leaves it be.
  BundleSummary optimize_local(BundleProblem& problem) const { return unchanged(problem); }
  BundleSummary optimize_global(BundleProblem& problem) const { return unchanged(problem); }

  PoseSummary optimize_pose(PoseProblem& problem) const {
    PoseSummary summary;
    const std::size_t n = problem.observations.size();
    summary.inlier.assign(n, false);
    if (n == 0 || !problem.T_camera_world.translation().allFinite()) return summary;
    problem.camera.validate();
    // Refinement works in normalized coordinates; a mean sigma turns the whitened Huber threshold into them.
    std::vector<Eigen::Vector3d> points(n);
    std::vector<Eigen::Vector2d> observed(n);
    double sigma_sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      points[i] = problem.observations[i].p_world;
      observed[i] = problem.camera.normalize_pixel(problem.observations[i].pixel);
      sigma_sum += problem.observations[i].sigma;
    }
    const double focal = 0.5 * (problem.camera.fx + problem.camera.fy);
    PoseRefinementOptions refinement;
    refinement.max_iterations = options_.pose_iterations;
    refinement.huber_delta = options_.huber_delta * (sigma_sum / double(n)) / focal;
    // Two rounds as in ORB-SLAM's motion-only BA: all matches under the Huber loss, then the inliers alone.
    std::vector<char> use;
    for (int round = 0; round < 2; ++round) {
      const PoseRefinementResult refined = refine_pose(problem.T_camera_world, points, observed, use, refinement);
      summary.iterations += refined.iterations;
      if (round == 0) summary.initial_cost = refined.initial_cost;
      summary.final_cost = refined.final_cost;
      if (!refined.T_camera_world.translation().allFinite()) return summary;
      problem.T_camera_world = refined.T_camera_world;
      classify(problem, summary);
      if (summary.inliers < 3) break;
      use.assign(summary.inlier.begin(), summary.inlier.end());
    }
    summary.usable = true;
    return summary;
  }

  const Options& options() const { return options_; }

 private:
  static void classify(const PoseProblem& problem, PoseSummary& summary) {
    summary.inliers = 0;
    for (std::size_t i = 0; i < problem.observations.size(); ++i) {
      const PoseObservation& o = problem.observations[i];
      const Eigen::Vector3d p_camera = problem.T_camera_world * o.p_world;
      summary.inlier[i] = p_camera.z() > 0 && o.sigma > 0 &&
                          ((problem.camera.project(p_camera) - o.pixel) / o.sigma).squaredNorm() <= kChi2TwoDof95;
      summary.inliers += summary.inlier[i];
    }
  }

  static BundleSummary unchanged(const BundleProblem& problem) {
    validate_bundle_problem(problem);
    const std::size_t observations = problem.observations.size();
    BundleSummary summary;
    summary.usable = true;
    summary.inlier.assign(observations, true);
    summary.inliers = observations;
    return summary;
  }

  Options options_;
};

}  // namespace maskslam
