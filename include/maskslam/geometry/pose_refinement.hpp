#pragma once

// Levenberg-Marquardt on one camera pose against fixed 3D points, with a Huber loss: the solver behind PnP's
// refinement, NoBackend's pose and CeresBackend's motion-only BA. The residual of an observation is the
// caller's (normalized image coordinates, whitened pixels, ...); the pose is updated by left perturbations
// T <- exp(delta) T, delta = [rho; phi], which rotate about the camera's own centre. That keeps the six
// Jacobian columns as independent far from the world's origin as near it, unlike a rotation of (q, t) about
// the origin, whose step a translation can nearly undo once the camera has travelled far.

#include <Eigen/Core>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <span>

#include "maskslam/geometry/damped_step.hpp"
#include "maskslam/geometry/se3.hpp"

namespace maskslam {

/// Settings of pose refinement.
struct PoseRefinementOptions {
  int max_iterations = 10;
  /// Huber threshold on the residual norm, in the residual's units; must be > 0. Infinity is plain least
  /// squares.
  double huber_delta = 0.0;
  /// Converged once a step lowers the cost by less than this fraction of it.
  double relative_decrease = 1e-14;
};

/// The refined pose and the robust cost before and after.
struct PoseRefinementResult {
  SE3d T_camera_world;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int iterations = 0;
};

namespace detail {

inline double huber_cost(double error_sq, double delta) {
  if (error_sq <= delta * delta) return 0.5 * error_sq;
  return delta * (std::sqrt(error_sq) - 0.5 * delta);
}

/// Signature of an observation's residual: `bool residual(i, T_camera_world, r, J)` writes the 2-vector r and,
/// when J is not null, d r / d delta (2x6); it returns false when point i is not in front of the camera.
template <class Residual>
concept PoseResidual = requires(Residual residual, std::size_t i, const SE3d& T, Eigen::Vector2d& r,
                                Eigen::Matrix<double, 2, 6>* J) {
  { residual(i, T, r, J) } -> std::same_as<bool>;
};

/// The robust cost of the selected observations (use empty = all). A point behind the camera costs as much as
/// a residual of norm `behind_camera_error`, so stepping through the image plane is never rewarded.
template <PoseResidual Residual>
double robust_pose_cost(const SE3d& T_camera_world, std::size_t count, std::span<const char> use, double delta,
                        double behind_camera_error, Residual& residual) {
  double cost = 0.0;
  Eigen::Vector2d r;
  for (std::size_t i = 0; i < count; ++i) {
    if (!use.empty() && !use[i]) continue;
    cost += residual(i, T_camera_world, r, nullptr) ? huber_cost(r.squaredNorm(), delta)
                                                    : huber_cost(behind_camera_error * behind_camera_error, delta);
  }
  return cost;
}

/// Levenberg-Marquardt over `count` observations (use empty = all, else one flag each) with the Huber loss of
/// options.huber_delta, iteratively reweighted. The caller validates the sizes and the options.
template <PoseResidual Residual>
PoseRefinementResult refine_pose_with(const SE3d& T_camera_world, std::size_t count, std::span<const char> use,
                                      const PoseRefinementOptions& options, double behind_camera_error,
                                      Residual&& residual) {
  const double delta = options.huber_delta;
  PoseRefinementResult result;
  result.T_camera_world = T_camera_world;
  double cost = robust_pose_cost(T_camera_world, count, use, delta, behind_camera_error, residual);
  result.initial_cost = cost;
  double lambda = 1e-4;
  Eigen::Vector2d r;
  Eigen::Matrix<double, 2, 6> J;
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    result.iterations = iteration + 1;
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (std::size_t i = 0; i < count; ++i) {
      if (!use.empty() && !use[i]) continue;
      if (!residual(i, result.T_camera_world, r, &J)) continue;
      const double e = r.norm();
      // IRLS weight of the Huber loss.
      const double w = e <= delta ? 1.0 : delta / e;
      H.noalias() += w * J.transpose() * J;
      g.noalias() += w * J.transpose() * r;
    }
    const bool improved = levenberg_marquardt_step(H, g, lambda, 1e-12, [&](const auto& step) {
      const SE3d candidate = SE3d::exp(step) * result.T_camera_world;
      const double candidate_cost = robust_pose_cost(candidate, count, use, delta, behind_camera_error, residual);
      if (!(candidate_cost < cost)) return false;
      const double decrease = cost - candidate_cost;
      result.T_camera_world = candidate;
      cost = candidate_cost;
      if (decrease < options.relative_decrease * cost || step.norm() < 1e-12) iteration = options.max_iterations;
      return true;
    });
    if (!improved) break;
  }
  result.final_cost = cost;
  return result;
}

}  // namespace detail

}  // namespace maskslam
