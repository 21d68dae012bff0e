#include "maskslam/backend/ceres_backend.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <utility>
#include <vector>

#include "maskslam/backend/reprojection_error.hpp"
#include "maskslam/error.hpp"
#include "maskslam/geometry/pose_refinement.hpp"
#include "solver_summary.hpp"
#include "sparse_cholesky.hpp"

namespace maskslam {
namespace {

// Below this many moving keyframes the reduced camera system is small enough that a dense Cholesky beats
// the sparse one's bookkeeping.
constexpr std::size_t kDenseSchurMaxKeyframes = 50;
// Motion-only BA needs a few more matches than the 3 of a minimal pose to be worth solving.
constexpr std::size_t kMinPoseObservations = 6;
// A round of motion-only BA has converged once a step lowers its cost by less than this fraction, Ceres'
// default function tolerance.
constexpr double kPoseFunctionTolerance = 1e-6;

struct PoseBlock {
  std::array<double, 4> q{};  // x, y, z, w as Eigen stores it
  std::array<double, 3> t{};
};

PoseBlock to_block(const SE3d& T) {
  PoseBlock block;
  const Eigen::Quaterniond& q = T.quaternion();
  block.q = {q.x(), q.y(), q.z(), q.w()};
  block.t = {T.translation().x(), T.translation().y(), T.translation().z()};
  return block;
}

SE3d from_block(const PoseBlock& block) {
  return SE3d(Eigen::Quaterniond(block.q[3], block.q[0], block.q[1], block.q[2]),
              Eigen::Vector3d(block.t[0], block.t[1], block.t[2]));
}

template <std::size_t N>
bool all_finite(const std::array<double, N>& values) {
  for (const double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

// One residual to give the solver: which pose and point blocks, and the measurement.
struct Residual {
  std::size_t pose = 0;
  std::size_t point = 0;
  Eigen::Vector2d pixel;
  double sigma = 1.0;
};

// Working copies of every parameter block, so that a failed solve can be undone and fixed blocks are
// never written back.
struct Parameters {
  std::vector<PoseBlock> poses;
  std::vector<std::array<double, 3>> points;
  std::vector<bool> pose_fixed;
  std::vector<bool> point_fixed;
};

// Whitened squared error of a residual at the current parameters, or nullopt when the observation is
// unusable (point at or behind the camera, non-finite values, non-positive sigma).
std::optional<double> squared_error(const PinholeCamera& camera, const Parameters& parameters,
                                    const Residual& residual) {
  if (!(residual.sigma > 0.0) || !std::isfinite(residual.sigma) || !residual.pixel.allFinite()) return std::nullopt;
  const PoseBlock& pose = parameters.poses[residual.pose];
  const std::array<double, 3>& point = parameters.points[residual.point];
  if (!all_finite(pose.q) || !all_finite(pose.t) || !all_finite(point)) return std::nullopt;
  if (!(ReprojectionError::reprojection_depth(pose.q.data(), pose.t.data(), point.data()) > 0.0)) return std::nullopt;
  const ReprojectionError error(camera, residual.pixel, residual.sigma);
  std::array<double, 2> r{};
  error(pose.q.data(), pose.t.data(), point.data(), r.data());
  const double chi2 = r[0] * r[0] + r[1] * r[1];
  if (!std::isfinite(chi2)) return std::nullopt;
  return chi2;
}

std::vector<bool> classify(const PinholeCamera& camera, const Parameters& parameters,
                           const std::vector<Residual>& residuals, double outlier_chi2) {
  std::vector<bool> inlier(residuals.size(), false);
  for (std::size_t k = 0; k < residuals.size(); ++k) {
    const std::optional<double> chi2 = squared_error(camera, parameters, residuals[k]);
    inlier[k] = chi2 && *chi2 <= outlier_chi2;
  }
  return inlier;
}

std::vector<bool> usable_now(const PinholeCamera& camera, const Parameters& parameters,
                             const std::vector<Residual>& residuals) {
  std::vector<bool> usable(residuals.size(), false);
  for (std::size_t k = 0; k < residuals.size(); ++k)
    usable[k] = squared_error(camera, parameters, residuals[k]).has_value();
  return usable;
}

// A residual whose point is held fixed (BundlePoint::fixed): the point is a constant of the cost rather than
// a constant parameter block, so Ceres has no point block to track for it.
class FixedPointReprojectionCost final : public ceres::SizedCostFunction<ReprojectionError::kResiduals,
                                                                         ReprojectionError::kQuaternionSize,
                                                                         ReprojectionError::kTranslationSize> {
 public:
  FixedPointReprojectionCost(const ReprojectionError& error, const std::array<double, 3>& p_world)
      : error_(error), p_world_(p_world) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    return error_.evaluate_with_jacobians(parameters[0], parameters[1], p_world_.data(), residuals,
                                          jacobians != nullptr ? jacobians[0] : nullptr,
                                          jacobians != nullptr ? jacobians[1] : nullptr, nullptr);
  }

 private:
  ReprojectionError error_;
  std::array<double, 3> p_world_;
};

// A residual of a free point: the written-out Jacobians, which Ceres asks only for the blocks that are not
// held constant (a fixed keyframe's pose gets none).
class ReprojectionCost final
    : public ceres::SizedCostFunction<ReprojectionError::kResiduals, ReprojectionError::kQuaternionSize,
                                      ReprojectionError::kTranslationSize, ReprojectionError::kPointSize> {
 public:
  explicit ReprojectionCost(const ReprojectionError& error) : error_(error) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    return error_.evaluate_with_jacobians(parameters[0], parameters[1], parameters[2], residuals,
                                          jacobians != nullptr ? jacobians[0] : nullptr,
                                          jacobians != nullptr ? jacobians[1] : nullptr,
                                          jacobians != nullptr ? jacobians[2] : nullptr);
  }

 private:
  ReprojectionError error_;
};

struct PassResult {
  bool usable = false;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
};

// Ends a solve after the iteration in which a stop was requested; Ceres keeps that iteration's parameters.
class StopWhenRequested : public ceres::IterationCallback {
 public:
  explicit StopWhenRequested(std::stop_token stop) : stop_(std::move(stop)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return stop_.stop_requested() ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  std::stop_token stop_;
};

// One Levenberg-Marquardt solve over the active residuals. On failure the parameters are restored.
PassResult solve_pass(const PinholeCamera& camera, Parameters& parameters, const std::vector<Residual>& residuals,
                      const std::vector<bool>& active, bool robust, int iterations, const CeresBackendOptions& options,
                      const std::stop_token& stop) {
  PassResult result;
  std::vector<std::size_t> used;
  for (std::size_t k = 0; k < residuals.size(); ++k) {
    if (active[k]) used.push_back(k);
  }
  if (used.empty() || iterations <= 0) return result;

  const Parameters saved = parameters;
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::HuberLoss huber(options.huber_delta);
  ceres::EigenQuaternionManifold quaternion_manifold;

  std::vector<bool> pose_added(parameters.poses.size(), false);
  std::vector<bool> point_added(parameters.points.size(), false);
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  std::size_t moving_poses = 0;
  bool moving_points = false;
  for (const std::size_t k : used) {
    const Residual& residual = residuals[k];
    PoseBlock& pose = parameters.poses[residual.pose];
    double* point = parameters.points[residual.point].data();
    const ReprojectionError error(camera, residual.pixel, residual.sigma);
    if (parameters.point_fixed[residual.point]) {
      auto* cost = new FixedPointReprojectionCost(error, parameters.points[residual.point]);
      problem.AddResidualBlock(cost, robust ? &huber : nullptr, pose.q.data(), pose.t.data());
    } else {
      auto* cost = new ReprojectionCost(error);
      problem.AddResidualBlock(cost, robust ? &huber : nullptr, pose.q.data(), pose.t.data(), point);
    }
    if (!pose_added[residual.pose]) {
      pose_added[residual.pose] = true;
      problem.SetManifold(pose.q.data(), &quaternion_manifold);
      ordering->AddElementToGroup(pose.q.data(), 1);
      ordering->AddElementToGroup(pose.t.data(), 1);
      if (parameters.pose_fixed[residual.pose]) {
        problem.SetParameterBlockConstant(pose.q.data());
        problem.SetParameterBlockConstant(pose.t.data());
      } else {
        ++moving_poses;
      }
    }
    if (!point_added[residual.point] && !parameters.point_fixed[residual.point]) {
      point_added[residual.point] = true;
      ordering->AddElementToGroup(point, 0);
      moving_points = true;
    }
  }
  if (moving_poses == 0 && !moving_points) return result;

  ceres::Solver::Options solver_options;
  solver_options.max_num_iterations = iterations;
  solver_options.num_threads = std::max(1, options.threads);
  solver_options.logging_type = ceres::SILENT;
  solver_options.minimizer_progress_to_stdout = false;
  StopWhenRequested stop_when_requested(stop);
  if (stop.stop_possible()) solver_options.callbacks.push_back(&stop_when_requested);
  if (moving_points && moving_poses > 0) {
    const bool sparse = moving_poses > kDenseSchurMaxKeyframes &&
                        detail::choose_sparse_cholesky(solver_options, options.threads);
    solver_options.linear_solver_type = sparse ? ceres::SPARSE_SCHUR : ceres::DENSE_SCHUR;
    solver_options.linear_solver_ordering = ordering;
  } else if (moving_points) {
    // Points alone decouple into independent 3x3 systems; the block-sparse Cholesky exploits that.
    detail::choose_sparse_cholesky(solver_options, options.threads);
    solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  } else {
    // Poses alone (every point fixed): a few 6-dof blocks over hundreds of residuals, where forming the small
    // normal equations costs a fraction of a QR of the tall Jacobian.
    solver_options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  }

  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  detail::take_solver_summary(summary, result);
  if (!result.usable) parameters = saved;
  return result;
}

Parameters parameters_of(const BundleProblem& problem) {
  Parameters parameters;
  for (const BundleKeyframe& keyframe : problem.keyframes) {
    parameters.poses.push_back(to_block(keyframe.T_camera_world));
    parameters.pose_fixed.push_back(keyframe.fixed);
  }
  for (const BundlePoint& point : problem.points) {
    parameters.points.push_back({point.p_world.x(), point.p_world.y(), point.p_world.z()});
    parameters.point_fixed.push_back(point.fixed);
  }
  return parameters;
}

std::vector<Residual> residuals_of(const BundleProblem& problem) {
  std::vector<Residual> residuals;
  residuals.reserve(problem.observations.size());
  for (const BundleObservation& observation : problem.observations) {
    residuals.push_back({observation.keyframe, observation.point, observation.pixel, observation.sigma});
  }
  return residuals;
}

// Pins the rigid gauge: without a fixed keyframe every pose and point could move together.
void fix_gauge(Parameters& parameters, const std::vector<Residual>& residuals, const std::vector<bool>& active) {
  std::optional<std::size_t> first;
  for (std::size_t k = 0; k < residuals.size(); ++k) {
    if (!active[k]) continue;
    if (parameters.pose_fixed[residuals[k].pose]) return;
    if (!first || residuals[k].pose < *first) first = residuals[k].pose;
  }
  if (first) parameters.pose_fixed[*first] = true;
}

void write_back(const Parameters& parameters, BundleProblem& problem) {
  for (std::size_t i = 0; i < problem.keyframes.size(); ++i) {
    if (!problem.keyframes[i].fixed) problem.keyframes[i].T_camera_world = from_block(parameters.poses[i]);
  }
  for (std::size_t j = 0; j < problem.points.size(); ++j) {
    if (!problem.points[j].fixed) {
      const auto& p = parameters.points[j];
      problem.points[j].p_world = Eigen::Vector3d(p[0], p[1], p[2]);
    }
  }
}

template <class Summary>
void set_inliers(Summary& summary, std::vector<bool> inlier) {
  summary.inliers = static_cast<std::size_t>(std::count(inlier.begin(), inlier.end(), true));
  summary.inlier = std::move(inlier);
}

// The passes of a bundle adjustment: each is (robust?, iterations); between passes the inlier set is
// re-evaluated and only inliers go on.
BundleSummary run_bundle(BundleProblem& problem, const std::vector<std::pair<bool, int>>& passes,
                         const CeresBackendOptions& options) {
  validate_bundle_problem(problem);
  Parameters parameters = parameters_of(problem);
  const std::vector<Residual> residuals = residuals_of(problem);
  std::vector<bool> active = usable_now(problem.camera, parameters, residuals);
  fix_gauge(parameters, residuals, active);

  BundleSummary summary;
  bool first_pass = true;
  for (const auto& [robust, iterations] : passes) {
    if (problem.stop.stop_requested()) break;
    if (!first_pass) active = classify(problem.camera, parameters, residuals, options.outlier_chi2);
    const PassResult pass =
        solve_pass(problem.camera, parameters, residuals, active, robust, iterations, options, problem.stop);
    if (!pass.usable) break;
    if (first_pass) summary.initial_cost = pass.initial_cost;
    summary.final_cost = pass.final_cost;
    summary.iterations += pass.iterations;
    summary.usable = true;
    first_pass = false;
  }
  if (summary.usable) write_back(parameters, problem);
  // A failed pass restored its start, so `parameters` is the problem's state either way.
  set_inliers(summary, classify(problem.camera, parameters, residuals, options.outlier_chi2));
  return summary;
}

}  // namespace

BundleSummary CeresBackend::optimize_local(BundleProblem& problem) const {
  return run_bundle(problem, {{true, options_.local_iterations_robust}, {false, options_.local_iterations_refine}},
                    options_);
}

BundleSummary CeresBackend::optimize_global(BundleProblem& problem) const {
  return run_bundle(problem, {{true, options_.global_iterations}}, options_);
}

PoseSummary CeresBackend::optimize_pose(PoseProblem& problem) const {
  problem.camera.validate();
  const PinholeCamera& camera = problem.camera;
  Parameters parameters;
  parameters.poses.push_back(to_block(problem.T_camera_world));
  parameters.pose_fixed.push_back(false);
  std::vector<Residual> residuals;
  for (std::size_t k = 0; k < problem.observations.size(); ++k) {
    const PoseObservation& observation = problem.observations[k];
    parameters.points.push_back({observation.p_world.x(), observation.p_world.y(), observation.p_world.z()});
    parameters.point_fixed.push_back(true);
    residuals.push_back({0, k, observation.pixel, observation.sigma});
  }
  // Whitened pixel residuals, the cost local BA minimises, with the Jacobian of a perturbation in the camera
  // frame. The inactive ones (behind the camera or with a bad sigma at the start, outliers later) are never
  // evaluated.
  const auto whitened = [&](std::size_t k, const SE3d& T, Eigen::Vector2d& r, Eigen::Matrix<double, 2, 6>* J) {
    const PoseObservation& observation = problem.observations[k];
    const Eigen::Vector3d p_camera = T * observation.p_world;
    if (!(p_camera.z() > 0)) return false;
    r = (camera.project(p_camera) - observation.pixel) / observation.sigma;
    if (J) {
      const Eigen::Matrix<double, 2, 3> d_pixel = camera.project_jacobian(p_camera) / observation.sigma;
      J->leftCols<3>() = d_pixel;
      J->rightCols<3>() = -d_pixel * hat(p_camera);
    }
    return true;
  };
  // A point that crosses behind the camera costs as much as one a thousand sigmas off.
  constexpr double kBehindCameraError = 1e3;

  PoseSummary summary;
  SE3d T = problem.T_camera_world;
  std::vector<bool> active = usable_now(camera, parameters, residuals);
  std::vector<char> use(residuals.size());
  for (int round = 0; round < options_.pose_rounds; ++round) {
    if (round > 0) active = classify(camera, parameters, residuals, options_.outlier_chi2);
    if (static_cast<std::size_t>(std::count(active.begin(), active.end(), true)) < kMinPoseObservations) break;
    std::copy(active.begin(), active.end(), use.begin());
    PoseRefinementOptions refinement;
    refinement.max_iterations = options_.pose_iterations;
    refinement.huber_delta =
        round < options_.pose_robust_rounds ? options_.huber_delta : std::numeric_limits<double>::infinity();
    refinement.relative_decrease = kPoseFunctionTolerance;
    const PoseRefinementResult refined =
        detail::refine_pose_with(T, residuals.size(), use, refinement, kBehindCameraError, whitened);
    const SE3d& solved = refined.T_camera_world;
    if (!solved.translation().allFinite() || !solved.quaternion().coeffs().allFinite() ||
        !std::isfinite(refined.final_cost))
      break;
    T = solved;
    parameters.poses[0] = to_block(T);
    if (!summary.usable) summary.initial_cost = refined.initial_cost;
    summary.final_cost = refined.final_cost;
    summary.iterations += refined.iterations;
    summary.usable = true;
  }
  if (summary.usable) problem.T_camera_world = T;
  set_inliers(summary, classify(camera, parameters, residuals, options_.outlier_chi2));
  return summary;
}

}  // namespace maskslam
