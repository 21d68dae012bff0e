#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>

#include "maskslam/error.hpp"
#include "maskslam/eval/ate.hpp"
#include "maskslam/eval/error_statistics.hpp"
#include "maskslam/eval/rpe.hpp"

using maskslam::AlignmentModel;
using maskslam::SE3d;
using maskslam::Sim3d;
using maskslam::Trajectory;

namespace {

SE3d pose_at(const Eigen::Vector3d& position, double yaw = 0.0) {
  return SE3d(Eigen::Matrix3d(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())), position);
}

// A world-frame similarity applied to a whole trajectory: what a monocular estimate differs from ground
// truth by when it is otherwise perfect.
Trajectory transformed(const Trajectory& trajectory, double scale, const SE3d& T_new_old, double time_shift) {
  Trajectory result;
  for (const auto& pose : trajectory) {
    SE3d T_new_camera = T_new_old * pose.T_world_camera;
    T_new_camera.translation() =
        scale * (T_new_old.rotation() * pose.T_world_camera.translation()) + T_new_old.translation();
    result.push_back({pose.timestamp + time_shift, T_new_camera});
  }
  return result;
}

Trajectory helix(int n) {
  Trajectory trajectory;
  for (int k = 0; k < n; ++k) {
    const double t = 0.1 * k;
    trajectory.push_back({t, pose_at({std::cos(t), std::sin(t), 0.2 * t}, t)});
  }
  return trajectory;
}

}  // namespace

TEST_CASE("error statistics of a hand-made list", "[eval][ate]") {
  const auto s = maskslam::summarize_errors({3.0, 1.0, 4.0, 2.0}, "test");
  CHECK(s.n == 4);
  CHECK(s.mean == Approx(2.5));
  CHECK(s.median == Approx(2.5));
  CHECK(s.max == 4.0);
  CHECK(s.rmse == Approx(std::sqrt(30.0 / 4.0)));
  CHECK(maskslam::summarize_errors({5.0, 1.0, 3.0}, "test").median == 3.0);
  CHECK_THROWS_AS(maskslam::summarize_errors({}, "test"), maskslam::InputError);
}

TEST_CASE("ATE of known offsets, with SE3 and with Sim3 alignment", "[eval][ate]") {
  // Ground truth on the unit cross in z = 0; the estimate lifts two points by c and lowers two by c. The
  // cross-covariance is diag(1/2, 1/2, 0), so the best rotation is I and the best translation 0:
  // SE3 leaves an error of exactly c at every point. Sim3 adds scale s = tr(D) / sigma_x^2 = 1 / (1 + c^2),
  // and each point then errs by sqrt((s - 1)^2 + s^2 c^2).
  const double c = 0.5;
  Eigen::Matrix3Xd ground_truth(3, 4);
  ground_truth << 1, -1, 0, 0, 0, 0, 1, -1, 0, 0, 0, 0;
  Eigen::Matrix3Xd estimate = ground_truth;
  estimate.row(2) << c, c, -c, -c;

  // Moving the estimate by any similarity changes nothing once it is aligned.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  const double s0 = 3.0;
  const Eigen::Matrix3Xd moved = ((s0 * R) * estimate).colwise() + Eigen::Vector3d(5, -1, 2);

  const auto se3 = maskslam::compute_ate(ground_truth, estimate, AlignmentModel::kSE3);
  CHECK(se3.n == 4);
  CHECK(se3.scale == 1.0);
  CHECK(se3.error.rmse == Approx(c));
  CHECK(se3.error.mean == Approx(c));
  CHECK(se3.error.median == Approx(c));
  CHECK(se3.error.max == Approx(c));

  const double s = 1.0 / (1.0 + c * c);
  const double expected = std::sqrt((s - 1) * (s - 1) + s * s * c * c);  // sqrt(0.2) for c = 0.5
  const auto sim3 = maskslam::compute_ate(ground_truth, moved, AlignmentModel::kSim3);
  CHECK(sim3.scale == Approx(s / s0));
  CHECK(sim3.error.rmse == Approx(expected));
  CHECK(sim3.error.max == Approx(expected));
  CHECK(expected == Approx(std::sqrt(0.2)));
}

TEST_CASE("ATE of a similarity-transformed trajectory is zero after Sim3 alignment", "[eval][ate]") {
  const Trajectory ground_truth = helix(60);
  const SE3d T_new_old = pose_at({3.0, -4.0, 1.0}, 0.8);
  // Estimate stamps are 5 ms late and only every other pose exists: association must pair them.
  Trajectory estimate;
  const Trajectory all = transformed(ground_truth, 0.25, T_new_old, 0.005);
  for (std::size_t k = 0; k < all.size(); k += 2) estimate.push_back(all[k]);

  const auto sim3 = maskslam::compute_ate(ground_truth, estimate);
  CHECK(sim3.n == 30);
  CHECK(sim3.scale == Approx(4.0).epsilon(1e-10));
  CHECK(sim3.error.max < 1e-9);

  // Without scale the same estimate is off; and a 4 ms maximum difference finds no pair at all.
  const auto se3 = maskslam::compute_ate(ground_truth, estimate, {AlignmentModel::kSE3});
  CHECK(se3.error.rmse > 0.1);
  CHECK_THROWS_AS(maskslam::compute_ate(ground_truth, estimate, {AlignmentModel::kSim3, 0.004}), maskslam::InputError);
  maskslam::AteOptions shifted;
  shifted.max_time_difference = 0.004;
  shifted.time_offset = -0.005;
  CHECK(maskslam::compute_ate(ground_truth, estimate, shifted).n == 30);
}

TEST_CASE("ATE under a fixed alignment keeps an offset that the estimate's own fit would hide", "[eval][ate]") {
  // A map's run fixes the map-to-world similarity; a later run localised in that map is judged by it. An
  // estimate displaced as a whole by 0.3 m looks perfect under its own fit and is 0.3 m off under the map's.
  const Trajectory mapped_truth = helix(60);
  const SE3d T_map_world = pose_at({3.0, -4.0, 1.0}, 0.8);
  const Trajectory mapped = transformed(mapped_truth, 0.25, T_map_world, 0.0);
  const Sim3d T_world_map = maskslam::compute_ate(mapped_truth, mapped).T_gt_est;

  Trajectory later_truth;
  for (const auto& pose : helix(40)) later_truth.push_back({pose.timestamp + 100.0, pose.T_world_camera});
  Trajectory displaced;
  for (const auto& pose : later_truth) {
    SE3d moved = pose.T_world_camera;
    moved.translation() += Eigen::Vector3d(0.3, 0.0, 0.0);
    displaced.push_back({pose.timestamp, moved});
  }
  const Trajectory later = transformed(displaced, 0.25, T_map_world, 0.0);

  CHECK(maskslam::compute_ate(later_truth, later).error.max < 1e-9);
  maskslam::AteOptions fixed;
  fixed.fixed_alignment = T_world_map;
  const auto judged = maskslam::compute_ate(later_truth, later, fixed);
  CHECK(judged.error.rmse == Approx(0.3).epsilon(1e-9));
  CHECK(judged.error.max == Approx(0.3).epsilon(1e-9));
  CHECK(judged.scale == Approx(4.0).epsilon(1e-10));
}

TEST_CASE("RPE of hand-made perturbations", "[eval][rpe]") {
  // Ground truth moves 1 m along x per frame. The estimate has pose 2 displaced 0.1 m in y and pose 3
  // yawed by theta. Pairs (k, k+1): (0,1) exact; (1,2) and (2,3) err 0.1 m; (2,3) and (3,4) err theta in
  // rotation; (3,4) errs |Rz(-theta) e_x - e_x| = 2 sin(theta / 2) in translation.
  const double theta = 0.2;
  std::vector<SE3d> ground_truth;
  std::vector<SE3d> estimate;
  for (int k = 0; k < 5; ++k) {
    ground_truth.push_back(pose_at({double(k), 0, 0}));
    estimate.push_back(pose_at({double(k), k == 2 ? 0.1 : 0.0, 0}, k == 3 ? theta : 0.0));
  }
  maskslam::RpeOptions options;
  options.alignment = AlignmentModel::kSE3;
  const auto rpe = maskslam::compute_rpe(ground_truth, estimate, options);
  const double last = 2 * std::sin(theta / 2);
  CHECK(rpe.n == 4);
  CHECK(rpe.scale == 1.0);
  CHECK(rpe.translation.rmse == Approx(std::sqrt((0.01 + 0.01 + last * last) / 4)));
  CHECK(rpe.translation.mean == Approx((0.2 + last) / 4));
  CHECK(rpe.translation.median == Approx(0.1));
  CHECK(rpe.translation.max == Approx(last));
  CHECK(rpe.rotation.rmse == Approx(std::sqrt(2 * theta * theta / 4)));
  CHECK(rpe.rotation.mean == Approx(theta / 2));
  CHECK(rpe.rotation.median == Approx(theta / 2));
  CHECK(rpe.rotation.max == Approx(theta));

  // Ground truth spacing is 1 m, so a 2 m delta pairs exactly the poses 2 frames apart.
  options.delta = 2;
  const auto frames = maskslam::compute_rpe(ground_truth, estimate, options);
  options.unit = maskslam::RpeUnit::kMetres;
  const auto metres = maskslam::compute_rpe(ground_truth, estimate, options);
  CHECK(frames.n == 3);
  CHECK(metres.n == 3);
  CHECK(metres.translation.rmse == Approx(frames.translation.rmse));
  CHECK(metres.rotation.max == Approx(frames.rotation.max));
}

TEST_CASE("RPE in metres follows the ground-truth path length", "[eval][rpe]") {
  // Steps of 0.5, 0.5, 2, 0.5, 0.5 m: a 1 m delta pairs 0->2, 1->3 (2.5 m), 2->3, 3->5, 4->5 is short.
  const std::vector<double> x{0, 0.5, 1.0, 3.0, 3.5, 4.0};
  std::vector<SE3d> ground_truth;
  std::vector<SE3d> estimate;
  for (std::size_t k = 0; k < x.size(); ++k) {
    ground_truth.push_back(pose_at({x[k], 0, 0}));
    // The estimate overshoots every step by 10 %, so each pair errs by 10 % of its length.
    estimate.push_back(pose_at({1.1 * x[k], 0, 0}));
  }
  maskslam::RpeOptions options;
  options.alignment = AlignmentModel::kSE3;
  options.unit = maskslam::RpeUnit::kMetres;
  options.delta = 1.0;
  const auto rpe = maskslam::compute_rpe(ground_truth, estimate, options);
  CHECK(rpe.n == 4);
  CHECK(rpe.translation.max == Approx(0.25));  // 1 -> 3 covers 2.5 m
  CHECK(rpe.translation.mean == Approx((0.1 + 0.25 + 0.2 + 0.1) / 4));
  // Sim3 alignment removes the 10 % overshoot entirely.
  options.alignment = AlignmentModel::kSim3;
  const auto scaled = maskslam::compute_rpe(ground_truth, estimate, options);
  CHECK(scaled.scale == Approx(1.0 / 1.1));
  CHECK(scaled.translation.max < 1e-12);
}

TEST_CASE("RPE of a similarity-transformed trajectory is zero after Sim3 alignment", "[eval][rpe]") {
  const Trajectory ground_truth = helix(40);
  const Trajectory estimate = transformed(ground_truth, 2.5, pose_at({1, 2, 3}, -0.4), 0.0);
  maskslam::RpeOptions options;
  options.delta = 3;
  const auto rpe = maskslam::compute_rpe(ground_truth, estimate, options);
  CHECK(rpe.n == 37);
  CHECK(rpe.scale == Approx(0.4));
  CHECK(rpe.translation.max < 1e-9);
  CHECK(rpe.rotation.max < 1e-9);
}

TEST_CASE("RPE rejects bad deltas", "[eval][rpe]") {
  const Trajectory ground_truth = helix(5);
  maskslam::RpeOptions options;
  options.delta = 1.5;
  CHECK_THROWS_AS(maskslam::compute_rpe(ground_truth, ground_truth, options), maskslam::InputError);
  options.delta = 0;
  CHECK_THROWS_AS(maskslam::compute_rpe(ground_truth, ground_truth, options), maskslam::InputError);
  options.delta = 5;
  CHECK_THROWS_WITH(maskslam::compute_rpe(ground_truth, ground_truth, options), Catch::Contains("no pose pair"));
}
