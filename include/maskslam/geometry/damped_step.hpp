#pragma once

// The damping loop of Levenberg-Marquardt, shared by the small Eigen solvers (pose refinement, Sim3
// refinement) whose parameter blocks are a handful of numbers and need no sparse machinery.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>

namespace maskslam::detail {

/// Solves (H + lambda diag(H)) step = -g, with diag(H) floored at `floor`, for up to ten values of lambda:
/// each rejected step raises lambda tenfold, the accepted one lowers it tenfold (not below `floor`).
/// `try_step(step)` evaluates the step and returns true, keeping it, when it lowers the cost. Returns whether
/// a step was kept; false as well when the system gives no finite step.
template <int N, class TryStep>
bool levenberg_marquardt_step(const Eigen::Matrix<double, N, N>& H, const Eigen::Matrix<double, N, 1>& g,
                              double& lambda, double floor, TryStep&& try_step) {
  for (int attempt = 0; attempt < 10; ++attempt) {
    Eigen::Matrix<double, N, N> damped = H;
    damped.diagonal() += lambda * H.diagonal().cwiseMax(floor);
    const Eigen::Matrix<double, N, 1> step = damped.ldlt().solve(-g);
    if (!step.allFinite()) return false;
    if (try_step(step)) {
      lambda = std::max(lambda / 10, floor);
      return true;
    }
    lambda *= 10;
  }
  return false;
}

}  // namespace maskslam::detail
