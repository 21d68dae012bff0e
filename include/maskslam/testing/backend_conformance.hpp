#pragma once

// Conformance suite for Backend models, shipped or your own: call it from a Catch2 test case and it checks
// the contract of concepts/backend.hpp on synthetic bundles with known truth (testing/synthetic_bundle.hpp):
//
//   TEST_CASE("my backend") { maskslam::testing::check_backend_conformance(MyBackend{}); }
//
// or rule by rule with check_backend_pose_conformance, check_backend_bundle_conformance and
// check_backend_rejects_malformed_problems. Every rule runs on fresh copies of the prototype.
//
// - optimize_pose, every backend: a perturbed pose of a noise-free bundle comes back to the truth; with
//   pixel noise and gross outliers it lands close and flags the outliers; only T_camera_world moves; no
//   observations, a point behind the camera and a NaN start are reported, not thrown; repeatable.
// - optimize_local and optimize_global, backends that optimise structure (the default): a noise-free
//   bundle whose gauge and scale are pinned by two fixed keyframes comes back to the truth; with noise and
//   outliers the robust cost does not increase, the solution is as close to the truth as the one reached
//   from the truth itself, and the outliers are flagged; fixed keyframes and points
//   are never moved; an empty problem, a point behind the cameras and a NaN point are survived; repeatable.
// - Backends that do not optimise structure (declare it with BackendOptimizesStructure, as NoBackend
//   does): local and global leave every keyframe, point and observation as they were, still with one
//   inlier flag per observation, and survive the same degenerate problems.
// - Every backend: an observation indexing a keyframe or point that does not exist throws InputError from
//   optimize_local and optimize_global.

#include <Eigen/Core>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <type_traits>
#include <vector>

#include "maskslam/backend/bundle_problem.hpp"
#include "maskslam/backend/no_backend.hpp"
#include "maskslam/testing/synthetic_bundle.hpp"
#include "maskslam/concepts/backend.hpp"
#include "maskslam/error.hpp"
#include "maskslam/geometry/se3.hpp"

namespace maskslam::testing {

/// Whether B's optimize_local and optimize_global move keyframes and points. Specialise it to
/// std::false_type for a backend that only locates single frames; the suite then checks that bundle
/// problems come back untouched instead of solved.
template <class B>
struct BackendOptimizesStructure : std::true_type {};

/// NoBackend is pure visual odometry: its bundle adjustments leave the map as it is (backend/no_backend.hpp).
template <>
struct BackendOptimizesStructure<NoBackend> : std::false_type {};

namespace detail {

inline double rotation_error(const SE3d& estimate, const SE3d& truth) { return (estimate * truth.inverse()).angle(); }

inline double translation_error(const SE3d& estimate, const SE3d& truth) {
  return (estimate * truth.inverse()).translation().norm();
}

// Bit-for-bit equality, so that a NaN left in place counts as unchanged.
template <class Derived>
bool same_bits(const Eigen::MatrixBase<Derived>& a, const Eigen::MatrixBase<Derived>& b) {
  const typename Derived::PlainObject x = a;
  const typename Derived::PlainObject y = b;
  return std::memcmp(x.data(), y.data(), sizeof(typename Derived::Scalar) * std::size_t(x.size())) == 0;
}

inline bool same_bits(const SE3d& a, const SE3d& b) {
  return same_bits(a.quaternion().coeffs(), b.quaternion().coeffs()) && same_bits(a.translation(), b.translation());
}

inline bool same_observations(const std::vector<BundleObservation>& a, const std::vector<BundleObservation>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k].keyframe != b[k].keyframe || a[k].point != b[k].point || !same_bits(a[k].pixel, b[k].pixel) ||
        std::memcmp(&a[k].sigma, &b[k].sigma, sizeof(double)) != 0) {
      return false;
    }
  }
  return true;
}

// Entries (keyframes or points) whose value or `fixed` flag differ bit-wise; `only_fixed` restricts the
// comparison to the fixed ones.
template <class Entry, class Value>
std::size_t moved_entries(const std::vector<Entry>& before, const std::vector<Entry>& after, Value Entry::*value,
                          bool only_fixed) {
  std::size_t moved = 0;
  for (std::size_t i = 0; i < before.size(); ++i) {
    if (only_fixed && !before[i].fixed) continue;
    moved += before[i].fixed != after[i].fixed || !same_bits(before[i].*value, after[i].*value);
  }
  return moved;
}

inline std::size_t moved_keyframes(const BundleProblem& before, const BundleProblem& after, bool only_fixed) {
  return moved_entries(before.keyframes, after.keyframes, &BundleKeyframe::T_camera_world, only_fixed);
}

inline std::size_t moved_points(const BundleProblem& before, const BundleProblem& after, bool only_fixed) {
  return moved_entries(before.points, after.points, &BundlePoint::p_world, only_fixed);
}

// The problem's size and observations, which no backend may change.
inline void check_layout_kept(const BundleProblem& before, const BundleProblem& after) {
  REQUIRE(after.keyframes.size() == before.keyframes.size());
  REQUIRE(after.points.size() == before.points.size());
  CHECK(same_observations(before.observations, after.observations));
}

// The robust cost every backend is judged by: 1/2 sum of Huber(|r|) over the whitened residuals with the
// threshold sqrt(kChi2TwoDof95), independent of how the backend itself weighs or drops observations.
inline double robust_cost(const BundleProblem& problem) {
  const double delta = std::sqrt(kChi2TwoDof95);
  double cost = 0.0;
  for (const BundleObservation& o : problem.observations) {
    const Eigen::Vector3d p_camera = problem.keyframes[o.keyframe].T_camera_world * problem.points[o.point].p_world;
    if (!(p_camera.z() > 0)) continue;
    const double error = ((problem.camera.project(p_camera) - o.pixel) / o.sigma).norm();
    cost += error <= delta ? 0.5 * error * error : delta * (error - 0.5 * delta);
  }
  return cost;
}

inline double worst_keyframe_error(const BundleProblem& problem, const SyntheticBundle& scene) {
  double worst = 0.0;
  for (std::size_t i = 0; i < problem.keyframes.size(); ++i) {
    worst = std::max({worst, rotation_error(problem.keyframes[i].T_camera_world, scene.T_camera_world_truth[i]),
                      translation_error(problem.keyframes[i].T_camera_world, scene.T_camera_world_truth[i])});
  }
  return worst;
}

inline double worst_point_error(const BundleProblem& problem, const SyntheticBundle& scene) {
  double worst = 0.0;
  for (std::size_t j = 0; j < problem.points.size(); ++j) {
    worst = std::max(worst, (problem.points[j].p_world - scene.p_world_truth[j]).norm());
  }
  return worst;
}

inline double median_point_error(const BundleProblem& problem, const SyntheticBundle& scene) {
  std::vector<double> errors;
  for (std::size_t j = 0; j < problem.points.size(); ++j) {
    errors.push_back((problem.points[j].p_world - scene.p_world_truth[j]).norm());
  }
  const auto middle = errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2);
  std::nth_element(errors.begin(), middle, errors.end());
  return *middle;
}

// A local window as the mapper builds it: keyframes 0 and 1 lie outside and are fixed, which pins the
// gauge and the monocular scale, so the truth is the unique optimum of the noise-free problem; a few
// points are fixed as well, as points shared with keyframes outside a window may be.
inline SyntheticBundle window_scene(const SyntheticBundleOptions& options) {
  SyntheticBundle scene = make_synthetic_bundle(options);
  scene.problem.keyframes[0].fixed = true;
  scene.problem.keyframes[1].fixed = true;
  for (std::size_t j = 0; j < scene.problem.points.size(); j += 25) scene.problem.points[j].fixed = true;
  return scene;
}

// The 2D-3D matches of keyframe `keyframe` of a scene, with the true points.
inline PoseProblem pose_problem_of(const SyntheticBundle& scene, std::size_t keyframe, std::vector<bool>* outlier) {
  PoseProblem problem;
  problem.camera = scene.problem.camera;
  problem.T_camera_world = scene.T_camera_world_truth[keyframe];
  for (std::size_t k = 0; k < scene.problem.observations.size(); ++k) {
    const BundleObservation& o = scene.problem.observations[k];
    if (o.keyframe != keyframe) continue;
    problem.observations.push_back({scene.p_world_truth[o.point], o.pixel, o.sigma});
    if (outlier) outlier->push_back(scene.outlier[k]);
  }
  return problem;
}

inline SE3d perturbed(const SE3d& T, double translation, double rotation) {
  SE3d::Tangent xi;
  xi << translation, -0.6 * translation, 0.8 * translation, rotation, -0.7 * rotation, 0.5 * rotation;
  return SE3d::exp(xi) * T;
}

// How well a summary's flags separate the scene's gross outliers from the clean observations.
struct FlagCounts {
  std::size_t outliers = 0;
  std::size_t outliers_flagged = 0;
  std::size_t clean = 0;
  std::size_t clean_flagged = 0;
};

inline FlagCounts count_flags(const std::vector<bool>& truth_outlier, const std::vector<bool>& inlier) {
  FlagCounts counts;
  for (std::size_t k = 0; k < truth_outlier.size(); ++k) {
    if (truth_outlier[k]) {
      ++counts.outliers;
      counts.outliers_flagged += !inlier[k];
    } else {
      ++counts.clean;
      counts.clean_flagged += !inlier[k];
    }
  }
  return counts;
}

template <class Summary>
void check_inlier_count(const Summary& summary, std::size_t observations) {
  REQUIRE(summary.inlier.size() == observations);
  CHECK(summary.inliers == std::size_t(std::count(summary.inlier.begin(), summary.inlier.end(), true)));
}

// What every bundle solve keeps, whatever the backend: the problem's layout, an inlier count that matches
// its flags, and the fixed keyframes where they were.
inline void check_bundle_contract(const BundleProblem& before, const BundleProblem& after,
                                  const BundleSummary& summary) {
  check_layout_kept(before, after);
  check_inlier_count(summary, before.observations.size());
  CHECK(moved_keyframes(before, after, true) == 0);
}

}  // namespace detail

/// Motion-only optimisation: recovery of a perturbed pose, robustness, degenerate problems, repeatability.
template <class B>
void check_backend_pose_conformance(const B& prototype) {
  static_assert(check_backend<B>());
  {
    INFO("optimize_pose, noise-free bundle, pose perturbed by 0.1 m and 0.05 rad");
    const SyntheticBundle scene = make_synthetic_bundle({});
    PoseProblem problem = detail::pose_problem_of(scene, 2, nullptr);
    REQUIRE(problem.observations.size() > 100);
    problem.T_camera_world = detail::perturbed(problem.T_camera_world, 0.1, 0.05);
    const PoseProblem before = problem;
    B backend = prototype;
    const PoseSummary summary = backend.optimize_pose(problem);
    CHECK(summary.usable);
    detail::check_inlier_count(summary, problem.observations.size());
    CHECK(summary.inliers == problem.observations.size());
    CHECK(detail::translation_error(problem.T_camera_world, scene.T_camera_world_truth[2]) < 1e-7);
    CHECK(detail::rotation_error(problem.T_camera_world, scene.T_camera_world_truth[2]) < 1e-7);
    REQUIRE(problem.observations.size() == before.observations.size());
    for (std::size_t k = 0; k < problem.observations.size(); ++k) {
      CHECK(detail::same_bits(problem.observations[k].p_world, before.observations[k].p_world));
      CHECK(detail::same_bits(problem.observations[k].pixel, before.observations[k].pixel));
    }
  }
  {
    INFO("optimize_pose, 1-sigma pixel noise and 25% gross outliers");
    SyntheticBundleOptions options;
    options.points = 400;
    options.pixel_noise = 1.0;
    options.outlier_fraction = 0.25;
    options.seed = 8;
    const SyntheticBundle scene = make_synthetic_bundle(options);
    std::vector<bool> outlier;
    PoseProblem problem = detail::pose_problem_of(scene, 3, &outlier);
    problem.T_camera_world = detail::perturbed(problem.T_camera_world, 0.1, 0.03);
    const PoseProblem start = problem;
    B backend = prototype;
    const PoseSummary summary = backend.optimize_pose(problem);
    REQUIRE(summary.usable);
    detail::check_inlier_count(summary, problem.observations.size());
    // 1 px at 500 px focal length and 4-8 m depth, about 250 matches: millimetres laterally, more in depth.
    CHECK(detail::translation_error(problem.T_camera_world, scene.T_camera_world_truth[3]) < 0.015);
    CHECK(detail::rotation_error(problem.T_camera_world, scene.T_camera_world_truth[3]) < 0.002);
    const detail::FlagCounts flags = detail::count_flags(outlier, summary.inlier);
    REQUIRE(flags.outliers > 30);
    CHECK(flags.outliers_flagged == flags.outliers);
    // The chi-square test at 95% rejects about 5% of clean observations by design.
    CHECK(double(flags.clean_flagged) < 0.08 * double(flags.clean));

    B again = prototype;
    PoseProblem repeat = start;
    const PoseSummary repeated = again.optimize_pose(repeat);
    CHECK(detail::same_bits(repeat.T_camera_world, problem.T_camera_world));
    CHECK(repeated.inlier == summary.inlier);
  }
  {
    INFO("optimize_pose without observations");
    PoseProblem problem;
    problem.camera = synthetic_camera();
    problem.T_camera_world = detail::perturbed(SE3d(), 0.2, 0.1);
    const SE3d before = problem.T_camera_world;
    B backend = prototype;
    PoseSummary summary;
    CHECK_NOTHROW(summary = backend.optimize_pose(problem));
    CHECK_FALSE(summary.usable);
    CHECK(summary.inlier.empty());
    CHECK(detail::same_bits(problem.T_camera_world, before));
  }
  {
    INFO("optimize_pose with one point behind the camera");
    const SyntheticBundle scene = make_synthetic_bundle({});
    PoseProblem problem = detail::pose_problem_of(scene, 1, nullptr);
    const SE3d T_world_camera = scene.T_camera_world_truth[1].inverse();
    problem.observations.front().p_world = T_world_camera * Eigen::Vector3d(0.1, -0.2, -5.0);
    problem.T_camera_world = detail::perturbed(problem.T_camera_world, 0.02, 0.01);
    B backend = prototype;
    PoseSummary summary;
    REQUIRE_NOTHROW(summary = backend.optimize_pose(problem));
    CHECK(summary.usable);
    detail::check_inlier_count(summary, problem.observations.size());
    CHECK_FALSE(summary.inlier.front());
    CHECK(detail::translation_error(problem.T_camera_world, scene.T_camera_world_truth[1]) < 1e-6);
  }
  {
    INFO("optimize_pose from a NaN start");
    const SyntheticBundle scene = make_synthetic_bundle({});
    PoseProblem problem = detail::pose_problem_of(scene, 1, nullptr);
    problem.T_camera_world.translation().x() = std::numeric_limits<double>::quiet_NaN();
    B backend = prototype;
    PoseSummary summary;
    REQUIRE_NOTHROW(summary = backend.optimize_pose(problem));
    CHECK_FALSE(summary.usable);
    CHECK(summary.inlier.size() == problem.observations.size());
    CHECK(std::isnan(problem.T_camera_world.translation().x()));
  }
}

/// Local and global bundle adjustment: solved (or, for a backend that declares it does not optimise
/// structure, left untouched), fixed blocks kept, degenerate problems survived, repeatable.
template <class B>
void check_backend_bundle_conformance(const B& prototype) {
  static_assert(check_backend<B>());
  constexpr bool kOptimizes = BackendOptimizesStructure<B>::value;
  const auto solve = [&](bool global, BundleProblem& problem) {
    B backend = prototype;
    return global ? backend.optimize_global(problem) : backend.optimize_local(problem);
  };

  for (const bool global : {false, true}) {
    INFO((global ? "optimize_global" : "optimize_local"));
    {
      INFO("noise-free window, keyframes 0 and 1 and every 25th point fixed, the rest perturbed");
      SyntheticBundle scene = detail::window_scene({});
      perturb_bundle(scene.problem, 0.01, 0.05, 0.1, 99);
      const BundleProblem before = scene.problem;
      const BundleSummary summary = solve(global, scene.problem);
      detail::check_bundle_contract(before, scene.problem, summary);
      CHECK(detail::moved_points(before, scene.problem, true) == 0);
      if constexpr (kOptimizes) {
        CHECK(summary.usable);
        CHECK(summary.final_cost <= summary.initial_cost);
        CHECK(summary.inliers == before.observations.size());
        CHECK(detail::worst_keyframe_error(scene.problem, scene) < 1e-6);
        CHECK(detail::worst_point_error(scene.problem, scene) < 1e-6);
      } else {
        CHECK(detail::moved_keyframes(before, scene.problem, false) == 0);
        CHECK(detail::moved_points(before, scene.problem, false) == 0);
      }
    }
    {
      INFO("window with 1-sigma pixel noise and 5% gross outliers");
      SyntheticBundleOptions options;
      options.keyframes = 8;
      options.points = 400;
      options.pixel_noise = 1.0;
      options.outlier_fraction = 0.05;
      options.seed = 3;
      SyntheticBundle scene = detail::window_scene(options);
      // The noise-limited optimum, reached from the truth itself, is what the perturbed start is judged by.
      BundleProblem from_truth = scene.problem;
      const BundleSummary reference = solve(global, from_truth);
      perturb_bundle(scene.problem, 0.005, 0.02, 0.05, 7);
      const BundleProblem before = scene.problem;
      const double cost_before = detail::robust_cost(before);
      const BundleSummary summary = solve(global, scene.problem);
      detail::check_bundle_contract(before, scene.problem, summary);
      CHECK(detail::moved_points(before, scene.problem, true) == 0);
      if constexpr (kOptimizes) {
        REQUIRE(summary.usable);
        const double cost_after = detail::robust_cost(scene.problem);
        INFO("robust cost " << cost_before << " -> " << cost_after);
        CHECK(cost_after <= cost_before);
        REQUIRE(reference.usable);
        const double keyframe_error = detail::worst_keyframe_error(scene.problem, scene);
        const double point_error = detail::median_point_error(scene.problem, scene);
        const double reference_keyframe_error = detail::worst_keyframe_error(from_truth, scene);
        const double reference_point_error = detail::median_point_error(from_truth, scene);
        INFO("worst keyframe error " << keyframe_error << " (from the truth " << reference_keyframe_error
                                     << "), median point error " << point_error << " (from the truth "
                                     << reference_point_error << ")");
        CHECK(keyframe_error < 1.25 * reference_keyframe_error + 1e-3);
        CHECK(point_error < 1.25 * reference_point_error + 1e-3);
        const detail::FlagCounts flags = detail::count_flags(scene.outlier, summary.inlier);
        REQUIRE(flags.outliers > 20);
        CHECK(double(flags.outliers_flagged) >= 0.95 * double(flags.outliers));
        CHECK(double(flags.clean_flagged) < 0.08 * double(flags.clean));

        BundleProblem repeat = before;
        const BundleSummary repeated = solve(global, repeat);
        CHECK(detail::moved_keyframes(scene.problem, repeat, false) == 0);
        CHECK(detail::moved_points(scene.problem, repeat, false) == 0);
        CHECK(repeated.inlier == summary.inlier);
      } else {
        CHECK(detail::moved_keyframes(before, scene.problem, false) == 0);
        CHECK(detail::moved_points(before, scene.problem, false) == 0);
      }
    }
    {
      INFO("keyframes and points without observations, and a problem with nothing at all");
      SyntheticBundle scene = detail::window_scene({});
      scene.problem.observations.clear();
      perturb_bundle(scene.problem, 0.01, 0.05, 0.1, 5);
      const BundleProblem before = scene.problem;
      BundleSummary summary;
      REQUIRE_NOTHROW(summary = solve(global, scene.problem));
      CHECK(summary.inlier.empty());
      CHECK(summary.inliers == 0);
      CHECK(detail::moved_keyframes(before, scene.problem, false) == 0);
      CHECK(detail::moved_points(before, scene.problem, false) == 0);

      BundleProblem nothing;
      nothing.camera = synthetic_camera();
      REQUIRE_NOTHROW(summary = solve(global, nothing));
      CHECK(summary.inlier.empty());
    }
    {
      INFO("a point behind every camera and a NaN point among good ones");
      SyntheticBundle scene = detail::window_scene({});
      BundleProblem& problem = scene.problem;
      REQUIRE_FALSE(problem.points[1].fixed);
      REQUIRE_FALSE(problem.points[2].fixed);
      problem.points[1].p_world = Eigen::Vector3d(0.0, 0.0, -20.0);
      problem.points[2].p_world.x() = std::numeric_limits<double>::quiet_NaN();
      perturb_bundle(problem, 0.005, 0.02, 0.0, 12);
      const BundleProblem before = problem;
      BundleSummary summary;
      REQUIRE_NOTHROW(summary = solve(global, problem));
      detail::check_bundle_contract(before, problem, summary);
      CHECK(std::isnan(problem.points[2].p_world.x()));
      if constexpr (kOptimizes) {
        CHECK(summary.usable);
        for (std::size_t k = 0; k < problem.observations.size(); ++k) {
          const std::size_t point = problem.observations[k].point;
          if (point == 1 || point == 2) CHECK_FALSE(summary.inlier[k]);
        }
        CHECK(detail::worst_keyframe_error(problem, scene) < 1e-6);
      } else {
        CHECK(detail::moved_keyframes(before, problem, false) == 0);
        CHECK(detail::moved_points(before, problem, false) == 0);
      }
    }
  }
}

/// Observations that index a keyframe or point that does not exist are malformed problems: InputError.
template <class B>
void check_backend_rejects_malformed_problems(const B& prototype) {
  static_assert(check_backend<B>());
  const SyntheticBundle scene = detail::window_scene({});
  BundleProblem bad_point = scene.problem;
  bad_point.observations.push_back({0, bad_point.points.size(), Eigen::Vector2d(100, 100), 1.0});
  BundleProblem bad_keyframe = scene.problem;
  bad_keyframe.observations.push_back({bad_keyframe.keyframes.size(), 0, Eigen::Vector2d(100, 100), 1.0});
  for (const BundleProblem* malformed : {&bad_point, &bad_keyframe}) {
    INFO((malformed == &bad_point ? "observation of a missing point" : "observation in a missing keyframe"));
    BundleProblem local = *malformed;
    BundleProblem global = *malformed;
    B backend = prototype;
    CHECK_THROWS_AS(backend.optimize_local(local), InputError);
    CHECK_THROWS_AS(backend.optimize_global(global), InputError);
  }
}

/// Every rule of this suite.
template <class B>
void check_backend_conformance(const B& prototype) {
  check_backend_pose_conformance(prototype);
  check_backend_bundle_conformance(prototype);
  check_backend_rejects_malformed_problems(prototype);
}

}  // namespace maskslam::testing
