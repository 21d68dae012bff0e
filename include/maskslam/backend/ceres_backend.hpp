#pragma once

// Bundle adjustment with Ceres (Levenberg-Marquardt on the Schur complement), kept behind this header: Ceres is
// included only in src/backend/ceres_backend.cpp. The three entry points follow ORB-SLAM2's optimiser:
// - optimize_local: the covisibility window. Keyframes outside the window that see its points come in
//   marked `fixed`; if the caller fixes none, the lowest-numbered observed keyframe is fixed so the rigid gauge is
//   pinned (the monocular scale is pinned by the fixed points or a second fixed keyframe, or else left to the damping,
//   as ORB-SLAM does). Huber loss; then observations failing the chi-square test are dropped and the problem is solved
//   again without the loss.
// - optimize_pose: motion-only BA of one frame against fixed map points, in rounds: after each round
//   every observation is re-classified by the chi-square test (outliers may come back), the next round
//   uses the inliers only, and the Huber loss is dropped for the last rounds. Its six parameters are solved
//   by the dense Levenberg-Marquardt of geometry/pose_refinement.hpp on the same whitened pixel cost, not by
//   Ceres: building and preprocessing a Ceres problem for each round made a call four times as slow, and
//   Ceres' (q, t) parameters rotate about the world's origin, which conditions the step worse the farther
//   the camera travels (docs/performance.md).
// - optimize_global: every keyframe and point, the same gauge rule, Huber loss.
// - optimize_pose_graph: the similarity pose graph of loop closing (src/backend/ceres_pose_graph.cpp).
// A bundle problem's stop token, once requested, ends the solve after the current iteration with the
// solution so far; a pass not yet begun is skipped.
// Observations with a point behind the camera or a non-positive sigma are outliers from the start. A camera
// that fails PinholeCamera::validate() or an observation indexing a missing keyframe or point throws
// InputError; a problem the solver cannot improve is left as it was, with usable = false.

#include "maskslam/backend/bundle_problem.hpp"
#include "maskslam/backend/pose_graph_problem.hpp"

namespace maskslam {

/// Solver settings of CeresBackend. Iteration counts are Levenberg-Marquardt iterations.
struct CeresBackendOptions {
  /// Huber threshold on the whitened residual norm, sqrt(kChi2TwoDof95) pixels-per-sigma as in ORB-SLAM.
  double huber_delta = 2.447651936;
  /// Squared whitened error above which an observation is an outlier.
  double outlier_chi2 = kChi2TwoDof95;
  int local_iterations_robust = 5;   ///< first local pass, with the Huber loss and every observation
  int local_iterations_refine = 10;  ///< second local pass, inliers only, plain least squares
  int global_iterations = 20;
  int pose_graph_iterations = 20;
  int pose_rounds = 4;
  int pose_robust_rounds = 2;  ///< the first rounds that use the Huber loss
  int pose_iterations = 10;    ///< per round
  /// Threads of each solve. One keeps every solve on the calling thread: sparse problems (more than 50
  /// moving keyframes, pose graphs) then factorise with Eigen's sparse Cholesky, because SuiteSparse's starts
  /// OpenMP threads of its own.
  int threads = 1;
};

/// Backend policy solving with Ceres; models maskslam::Backend (concepts/backend.hpp).
class CeresBackend {
 public:
  using Options = CeresBackendOptions;

  CeresBackend() = default;
  explicit CeresBackend(const Options& options) : options_(options) {}

  /// Local BA over the problem's keyframes and points (moves those not fixed).
  BundleSummary optimize_local(BundleProblem& problem) const;
  /// Motion-only BA: moves problem.T_camera_world, flags inliers.
  PoseSummary optimize_pose(PoseProblem& problem) const;
  /// Global BA over everything in the problem.
  BundleSummary optimize_global(BundleProblem& problem) const;
  /// The 7-DoF pose graph of a loop closure, without a robust loss (its edges are the map's own geometry);
  /// models maskslam::OptimizesPoseGraph.
  PoseGraphSummary optimize_pose_graph(PoseGraphProblem& graph) const;

  const Options& options() const { return options_; }
  Options& options() { return options_; }

 private:
  Options options_;
};

}  // namespace maskslam
