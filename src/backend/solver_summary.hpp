#pragma once

// What every CeresBackend entry point reports of one Ceres solve. Internal to src/backend.

#include <ceres/ceres.h>

#include <cmath>

namespace maskslam::detail {

/// Copies iterations, initial and final cost into `result` and sets result.usable when Ceres says the
/// parameters hold a usable solution of finite cost.
template <class Result>
void take_solver_summary(const ceres::Solver::Summary& solved, Result& result) {
  result.iterations = solved.num_successful_steps + solved.num_unsuccessful_steps;
  result.initial_cost = solved.initial_cost;
  result.final_cost = solved.final_cost;
  result.usable = solved.IsSolutionUsable() && std::isfinite(solved.final_cost);
}

}  // namespace maskslam::detail
