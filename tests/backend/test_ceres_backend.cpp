#include <algorithm>
#include <catch2/catch.hpp>
#include <type_traits>
#include <cmath>
#include <limits>
#include <stop_token>
#include <vector>

#include "../support/process_threads.hpp"
#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/backend/no_backend.hpp"
#include "maskslam/testing/synthetic_bundle.hpp"
#include "maskslam/error.hpp"
#include "maskslam/geometry/umeyama.hpp"

using maskslam::BundleProblem;
using maskslam::CeresBackend;
using maskslam::SE3d;
using maskslam::Sim3d;
using maskslam::SyntheticBundle;
using maskslam::SyntheticBundleOptions;

namespace {

double max_pose_error(const BundleProblem& problem, const SyntheticBundle& scene) {
  double worst = 0.0;
  for (std::size_t i = 0; i < problem.keyframes.size(); ++i) {
    const SE3d error = problem.keyframes[i].T_camera_world * scene.T_camera_world_truth[i].inverse();
    worst = std::max({worst, error.translation().norm(), error.angle()});
  }
  return worst;
}

double max_point_error(const BundleProblem& problem, const SyntheticBundle& scene) {
  double worst = 0.0;
  for (std::size_t j = 0; j < problem.points.size(); ++j) {
    worst = std::max(worst, (problem.points[j].p_world - scene.p_world_truth[j]).norm());
  }
  return worst;
}

double median_point_error(const BundleProblem& problem, const SyntheticBundle& scene) {
  std::vector<double> errors;
  for (std::size_t j = 0; j < problem.points.size(); ++j) {
    errors.push_back((problem.points[j].p_world - scene.p_world_truth[j]).norm());
  }
  std::nth_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2), errors.end());
  return errors[errors.size() / 2];
}

// The solved points against the truth after the Sim3 alignment that takes out a global BA's free gauge (the
// monocular scale included): the alignment's scale and the largest point error.
struct AlignedPointError {
  double scale = 0.0;
  double max_error = 0.0;
};

AlignedPointError sim3_aligned_point_error(const BundleProblem& problem, const SyntheticBundle& scene) {
  const auto n = static_cast<Eigen::Index>(problem.points.size());
  Eigen::Matrix3Xd estimated(3, n), truth(3, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    estimated.col(j) = problem.points[std::size_t(j)].p_world;
    truth.col(j) = scene.p_world_truth[std::size_t(j)];
  }
  const auto T_truth_estimate = maskslam::umeyama_alignment(estimated, truth, maskslam::AlignmentModel::kSim3);
  AlignedPointError result{T_truth_estimate.scale(), 0.0};
  for (Eigen::Index j = 0; j < n; ++j) {
    result.max_error =
        std::max(result.max_error, (T_truth_estimate * Eigen::Vector3d(estimated.col(j)) - truth.col(j)).norm());
  }
  return result;
}

// Local BA as the mapper runs it: keyframes 0 and 1 lie outside the window and are fixed, which pins the
// gauge including the monocular scale, so the truth is the unique optimum of a noise-free problem.
SyntheticBundle window_scene(const SyntheticBundleOptions& options) {
  SyntheticBundle scene = maskslam::make_synthetic_bundle(options);
  scene.problem.keyframes[0].fixed = true;
  scene.problem.keyframes[1].fixed = true;
  return scene;
}

}  // namespace

TEST_CASE("local BA recovers perturbed poses and points of a noise-free scene", "[backend][ceres]") {
  SyntheticBundle scene = window_scene({});
  REQUIRE(scene.problem.observations.size() > 800);
  maskslam::perturb_bundle(scene.problem, 0.01, 0.05, 0.1, 99);
  REQUIRE(max_pose_error(scene.problem, scene) > 0.01);

  const auto summary = CeresBackend().optimize_local(scene.problem);
  CHECK(summary.usable);
  CHECK(summary.final_cost < 1e-12);
  CHECK(summary.final_cost < summary.initial_cost);
  CHECK(summary.inliers == scene.problem.observations.size());
  CHECK(max_pose_error(scene.problem, scene) < 1e-6);
  CHECK(max_point_error(scene.problem, scene) < 1e-6);
  // Fixed keyframes did not move at all.
  CHECK((scene.problem.keyframes[0].T_camera_world.matrix() - scene.T_camera_world_truth[0].matrix()).norm() == 0.0);
}

TEST_CASE("local BA gives way once its stop is requested, and a live token changes nothing", "[backend][ceres]") {
  SyntheticBundle scene = window_scene({});
  maskslam::perturb_bundle(scene.problem, 0.01, 0.05, 0.1, 99);
  const BundleProblem perturbed = scene.problem;

  // A token that could stop but does not: the same solution to the bit as with the default token.
  std::stop_source live;
  BundleProblem with_token = perturbed;
  with_token.stop = live.get_token();
  BundleProblem without_token = perturbed;
  const auto solved = CeresBackend().optimize_local(with_token);
  CHECK(CeresBackend().optimize_local(without_token).iterations == solved.iterations);
  CHECK(solved.usable);
  for (std::size_t i = 0; i < perturbed.keyframes.size(); ++i) {
    CHECK((with_token.keyframes[i].T_camera_world.matrix() - without_token.keyframes[i].T_camera_world.matrix())
              .norm() == 0.0);
  }

  // Stopped before it began (a frame asked for the mapper before this adjustment started): nothing moves, and
  // the observations are still classified, at the start.
  std::stop_source stopped;
  stopped.request_stop();
  BundleProblem given_way = perturbed;
  given_way.stop = stopped.get_token();
  const auto summary = CeresBackend().optimize_local(given_way);
  CHECK_FALSE(summary.usable);
  CHECK(summary.iterations == 0);
  CHECK(summary.inlier.size() == perturbed.observations.size());
  CHECK(max_pose_error(given_way, scene) == max_pose_error(perturbed, scene));
  CHECK(max_point_error(given_way, scene) == max_point_error(perturbed, scene));
}

TEST_CASE("global BA with one fixed keyframe recovers the scene up to scale", "[backend][ceres]") {
  SyntheticBundle scene = maskslam::make_synthetic_bundle({});
  // Nothing fixed: the backend pins keyframe 0; the scale stays free, so compare after a Sim3 alignment.
  maskslam::perturb_bundle(scene.problem, 0.01, 0.05, 0.1, 5);
  scene.problem.keyframes[0].T_camera_world = scene.T_camera_world_truth[0];
  const auto summary = CeresBackend().optimize_global(scene.problem);
  CHECK(summary.usable);
  CHECK(summary.final_cost < 1e-10);
  CHECK(summary.inliers == scene.problem.observations.size());
  CHECK((scene.problem.keyframes[0].T_camera_world.matrix() - scene.T_camera_world_truth[0].matrix()).norm() == 0.0);
  const AlignedPointError aligned = sim3_aligned_point_error(scene.problem, scene);
  CHECK(std::abs(aligned.scale - 1.0) < 0.2);
  CHECK(aligned.max_error < 1e-6);
}

// SuiteSparse's CHOLMOD opens an OpenMP team of four inside a supernodal factorisation whatever Ceres'
// num_threads says; a one-thread backend, and a deterministic System with it, must not start those threads.
TEST_CASE("A one-thread CeresBackend solves its sparse problems on the calling thread", "[backend][ceres][thread_count]") {
  const auto threads = [] { return maskslam::test_support::process_threads().value_or(0); };
  const std::size_t before = threads();
  if (before == 0) WARN("no /proc/self/task here: the thread count is not checked");
  const CeresBackend backend;
  REQUIRE(backend.options().threads == 1);

  // A global BA of more keyframes than a dense reduced camera system is used for (50), so the sparse Schur
  // solver factorises it; noise-free, from a perturbed start.
  SyntheticBundleOptions options;
  options.keyframes = 60;
  options.points = 400;
  options.baseline = 6.0;
  SyntheticBundle scene = maskslam::make_synthetic_bundle(options);
  maskslam::perturb_bundle(scene.problem, 0.005, 0.02, 0.05, 7);
  scene.problem.keyframes[0].T_camera_world = scene.T_camera_world_truth[0];
  const auto summary = backend.optimize_global(scene.problem);
  REQUIRE(summary.usable);
  CHECK(summary.final_cost < 1e-10);
  CHECK(sim3_aligned_point_error(scene.problem, scene).max_error < 1e-6);
  CHECK(threads() <= before);

  // Sixty similarities on a circle, each tied to its next eight (a covisibility graph's band), from a
  // perturbed start: the sparse normal equations have 420 columns.
  constexpr int kNodes = 60;
  constexpr int kNeighbours = 8;
  std::vector<Sim3d> truth;
  for (int i = 0; i < kNodes; ++i) {
    const double angle = 2.0 * M_PI * i / kNodes;
    const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
    truth.push_back(Sim3d(R, Eigen::Vector3d(5.0 * std::sin(angle), 0.0, -5.0 * std::cos(angle)), 1.0).inverse());
  }
  Eigen::Matrix<double, 7, 1> nudge;
  nudge << 0.02, -0.01, 0.03, 0.01, -0.02, 0.01, 0.02;
  maskslam::PoseGraphProblem graph;
  for (int i = 0; i < kNodes; ++i) {
    graph.nodes.push_back({i == 0 ? truth[0] : Sim3d::exp(nudge) * truth[std::size_t(i)], i == 0});
  }
  for (int i = 0; i < kNodes; ++i) {
    for (int step = 1; step <= kNeighbours; ++step) {
      const auto a = std::size_t(i);
      const auto b = std::size_t((i + step) % kNodes);
      graph.edges.push_back({a, b, truth[a] * truth[b].inverse(), 1.0});
    }
  }
  REQUIRE(backend.optimize_pose_graph(graph).usable);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    INFO("node " << i);
    CHECK((graph.nodes[i].S_camera_world.inverse() * truth[i]).log().norm() < 1e-7);
  }
  CHECK(threads() <= before);
}

TEST_CASE("local BA with noise and outliers lands close to the truth and flags the outliers", "[backend][ceres]") {
  SyntheticBundleOptions options;
  options.pixel_noise = 1.0;
  options.outlier_fraction = 0.1;
  options.seed = 3;
  SyntheticBundle scene = window_scene(options);
  // The noise-limited optimum, reached from the truth itself, is what the perturbed start is measured by.
  BundleProblem from_truth = scene.problem;
  maskslam::perturb_bundle(scene.problem, 0.01, 0.05, 0.1, 4);

  const CeresBackend backend;
  const auto summary = backend.optimize_local(scene.problem);
  REQUIRE(summary.usable);
  REQUIRE(backend.optimize_local(from_truth).usable);
  // The two may settle on slightly different inlier sets (borderline observations), so the perturbed
  // start is held to the accuracy of the optimum found from the truth, not to that optimum exactly.
  const double pose_error = max_pose_error(scene.problem, scene);
  const double reference_pose_error = max_pose_error(from_truth, scene);
  CAPTURE(pose_error, reference_pose_error);
  CHECK(pose_error < 1.25 * reference_pose_error + 1e-3);
  CHECK(pose_error < 0.05);
  std::size_t outliers = 0, caught = 0, inliers = 0, false_alarms = 0;
  for (std::size_t k = 0; k < scene.outlier.size(); ++k) {
    if (scene.outlier[k]) {
      ++outliers;
      caught += !summary.inlier[k];
    } else {
      ++inliers;
      false_alarms += !summary.inlier[k];
    }
  }
  REQUIRE(outliers > 50);
  CHECK(caught == outliers);
  // Unit whitened noise exceeds the 95 % chi-square bound about 5 % of the time.
  CHECK(double(false_alarms) / double(inliers) < 0.08);

  const double point_error = median_point_error(scene.problem, scene);
  const double reference_point_error = median_point_error(from_truth, scene);
  CAPTURE(point_error, reference_point_error);
  CHECK(point_error < 1.25 * reference_point_error + 1e-3);
  CHECK(point_error < 0.1);
}

namespace {

// The observations of keyframe `index` as a motion-only problem against the true points.
maskslam::PoseProblem pose_problem(const SyntheticBundle& scene, std::size_t index) {
  maskslam::PoseProblem problem;
  problem.camera = scene.problem.camera;
  problem.T_camera_world = scene.T_camera_world_truth[index];
  for (const auto& observation : scene.problem.observations) {
    if (observation.keyframe != index) continue;
    problem.observations.push_back({scene.p_world_truth[observation.point], observation.pixel, observation.sigma});
  }
  return problem;
}

std::vector<bool> outliers_of(const SyntheticBundle& scene, std::size_t index) {
  std::vector<bool> flags;
  for (std::size_t k = 0; k < scene.outlier.size(); ++k) {
    if (scene.problem.observations[k].keyframe == index) flags.push_back(scene.outlier[k]);
  }
  return flags;
}

}  // namespace

TEMPLATE_TEST_CASE("motion-only BA recovers a noise-free pose exactly", "[backend][pose]", CeresBackend, maskslam::NoBackend) {
  const SyntheticBundle scene = maskslam::make_synthetic_bundle({});
  maskslam::PoseProblem problem = pose_problem(scene, 2);
  SE3d::Tangent xi;
  xi << 0.1, -0.05, 0.08, 0.02, -0.03, 0.01;
  problem.T_camera_world = SE3d::exp(xi) * problem.T_camera_world;
  const auto summary = TestType().optimize_pose(problem);
  CHECK(summary.usable);
  CHECK(summary.inliers == problem.observations.size());
  const SE3d error = problem.T_camera_world * scene.T_camera_world_truth[2].inverse();
  CHECK(error.translation().norm() < 1e-8);
  CHECK(error.angle() < 1e-8);
}

TEMPLATE_TEST_CASE("motion-only BA with noise and outliers recovers the pose and flags the outliers", "[backend][pose]", CeresBackend, maskslam::NoBackend) {
  SyntheticBundleOptions options;
  options.points = 400;
  options.pixel_noise = 1.0;
  options.outlier_fraction = 0.25;
  options.seed = 8;
  const SyntheticBundle scene = maskslam::make_synthetic_bundle(options);
  maskslam::PoseProblem problem = pose_problem(scene, 3);
  const std::vector<bool> truth = outliers_of(scene, 3);
  SE3d::Tangent xi;
  xi << -0.08, 0.05, 0.1, -0.02, 0.015, 0.03;
  problem.T_camera_world = SE3d::exp(xi) * problem.T_camera_world;

  const auto summary = TestType().optimize_pose(problem);
  REQUIRE(summary.usable);
  const SE3d error = problem.T_camera_world * scene.T_camera_world_truth[3].inverse();
  // NoBackend's Eigen refinement weighs every match alike instead of whitening by its octave's sigma, so
  // its estimate is a little less efficient.
  const double translation_bound = std::is_same_v<TestType, CeresBackend> ? 0.01 : 0.015;
  CHECK(error.translation().norm() < translation_bound);
  CHECK(error.angle() < 0.002);
  std::size_t outliers = 0, caught = 0, false_alarms = 0;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    outliers += truth[k];
    caught += truth[k] && !summary.inlier[k];
    false_alarms += !truth[k] && !summary.inlier[k];
  }
  REQUIRE(outliers > 30);
  CHECK(caught == outliers);
  CHECK(double(false_alarms) / double(truth.size() - outliers) < 0.08);
  CHECK(summary.inliers == truth.size() - caught - false_alarms);
}

TEMPLATE_TEST_CASE("motion-only BA converges as well 200 m from the world's origin as at it", "[backend][pose]",
                   CeresBackend, maskslam::NoBackend) {
  // The same scene and the same perturbation in the camera frame, once as generated and once with the world
  // shifted by 200 m, a hundred times the scene's baseline: only the world's coordinates differ.
  const SyntheticBundle scene = maskslam::make_synthetic_bundle({});
  SE3d::Tangent xi;
  xi << 0.1, -0.05, 0.08, 0.02, -0.03, 0.01;
  const Eigen::Vector3d offset(150.0, -100.0, 80.0);
  const SE3d T_world_shifted(Eigen::Quaterniond::Identity(), -offset);

  maskslam::PoseProblem near = pose_problem(scene, 2);
  near.T_camera_world = SE3d::exp(xi) * near.T_camera_world;
  maskslam::PoseProblem far = pose_problem(scene, 2);
  for (auto& observation : far.observations) observation.p_world += offset;
  far.T_camera_world = SE3d::exp(xi) * scene.T_camera_world_truth[2] * T_world_shifted;

  const auto near_summary = TestType().optimize_pose(near);
  const auto far_summary = TestType().optimize_pose(far);
  REQUIRE(near_summary.usable);
  REQUIRE(far_summary.usable);
  CHECK(far_summary.iterations == near_summary.iterations);
  CHECK(far_summary.inliers == far.observations.size());
  const SE3d far_error = far.T_camera_world * (scene.T_camera_world_truth[2] * T_world_shifted).inverse();
  CHECK(far_error.translation().norm() < 1e-8);
  CHECK(far_error.angle() < 1e-8);
}

TEST_CASE("the Ceres backend survives degenerate problems and rejects malformed ones", "[backend][ceres]") {
  const CeresBackend backend;
  SyntheticBundle scene = window_scene({});

  BundleProblem empty;
  empty.camera = scene.problem.camera;
  const auto nothing = backend.optimize_local(empty);
  CHECK_FALSE(nothing.usable);
  CHECK(nothing.inlier.empty());

  BundleProblem bad_index = scene.problem;
  bad_index.observations.push_back({0, bad_index.points.size(), {1, 1}, 1});
  CHECK_THROWS_AS(backend.optimize_local(bad_index), maskslam::InputError);
  BundleProblem bad_camera = scene.problem;
  bad_camera.camera.fx = 0;
  CHECK_THROWS_AS(backend.optimize_global(bad_camera), maskslam::InputError);

  // A point moved behind every camera and one made NaN: both flagged, the rest still solved exactly.
  BundleProblem& problem = scene.problem;
  problem.points[0].p_world = Eigen::Vector3d(0, 0, -20);
  problem.points[1].p_world.x() = std::numeric_limits<double>::quiet_NaN();
  problem.observations.front().sigma = 0.0;
  maskslam::perturb_bundle(problem, 0.005, 0.02, 0.0, 12);
  const auto summary = backend.optimize_local(problem);
  CHECK(summary.usable);
  for (std::size_t k = 0; k < problem.observations.size(); ++k) {
    if (problem.observations[k].point <= 1 || k == 0) CHECK_FALSE(summary.inlier[k]);
  }
  CHECK(max_pose_error(problem, scene) < 1e-6);

  maskslam::PoseProblem few;
  few.camera = problem.camera;
  few.observations.push_back({Eigen::Vector3d(0, 0, 5), Eigen::Vector2d(320, 240), 1.0});
  const SE3d before = few.T_camera_world;
  const auto pose = backend.optimize_pose(few);
  CHECK_FALSE(pose.usable);
  CHECK((few.T_camera_world.matrix() - before.matrix()).norm() == 0.0);
  CHECK(pose.inlier.size() == 1);
}

TEST_CASE("NoBackend leaves every problem unchanged", "[backend][none]") {
  SyntheticBundle scene = maskslam::make_synthetic_bundle({});
  maskslam::perturb_bundle(scene.problem, 0.01, 0.05, 0.1, 1);
  const BundleProblem before = scene.problem;
  const auto summary = maskslam::NoBackend().optimize_local(scene.problem);
  CHECK(summary.usable);
  CHECK(summary.inliers == before.observations.size());
  for (std::size_t i = 0; i < before.keyframes.size(); ++i) {
    CHECK((scene.problem.keyframes[i].T_camera_world.matrix() - before.keyframes[i].T_camera_world.matrix()).norm() ==
          0.0);
  }
  for (std::size_t j = 0; j < before.points.size(); ++j)
    CHECK(scene.problem.points[j].p_world == before.points[j].p_world);
}
