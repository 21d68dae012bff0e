#pragma once

// A Backend refines the map: bundle adjustment over a window of keyframes, over the whole map, and the
// pose of one frame against known points. The contract (data types in backend/bundle_problem.hpp):
// - optimize_local(BundleProblem&) and optimize_global(BundleProblem&) may move every keyframe pose
//   (T_camera_world, metres) and point (p_world, metres) not marked fixed, never a fixed one, and return
//   a BundleSummary whose `inlier` has one entry per observation, in order;
// - optimize_pose(PoseProblem&) may move only problem.T_camera_world and returns a PoseSummary whose
//   `inlier` has one entry per observation;
// - pixels are distorted pixels of problem.camera; errors are whitened by each observation's sigma, and an
//   observation is an inlier when its point is in front of the camera and its squared whitened error is
//   at most kChi2TwoDof95;
// - no call throws on a degenerate problem (no observations, a point behind the camera, a NaN start):
//   it reports usable = false and leaves what it cannot improve unchanged; only a malformed problem (an
//   observation indexing a keyframe or point that does not exist) throws maskslam::InputError;
// - the same problem given to the same backend yields the same result (fixed thread count);
// - optimize_local may end early once problem.stop.stop_requested(), with the solution reached so far (or
//   unchanged and usable = false if it had not begun). The threaded System requests it when the tracker needs
//   a keyframe while the mapper is still adjusting the last one, as ORB-SLAM interrupts its local BA; a
//   backend that ignores the token is correct, it only keeps the tracker waiting for its keyframe.
// Backends are held by value (movable) and own an Options struct. Outside deterministic mode System calls
// one backend from three threads at once (the tracker's optimize_pose, the mapper's optimize_local, a loop's
// optimize_global in the background), so the calls must not share mutable state; CeresBackend's and
// NoBackend's are const and keep none.
//
// Optionally a backend also solves a 7-DoF pose graph (OptimizesPoseGraph below): optimize_pose_graph(
// PoseGraphProblem&) moves the nodes not marked fixed and returns a PoseGraphSummary, under the same rules
// (InputError only for a malformed problem). Loop closing needs it; with a backend without it (NoBackend, pure
// visual odometry) the system runs without loop closing.

#include <concepts>

#include "maskslam/backend/bundle_problem.hpp"
#include "maskslam/backend/pose_graph_problem.hpp"

namespace maskslam {

namespace detail {

template <class B>
inline constexpr bool kBackendHasOptions = requires {
  typename B::Options;
};

template <class B>
inline constexpr bool kBackendOptimizesLocal = requires(B& backend, BundleProblem& bundle) {
  { backend.optimize_local(bundle) } -> std::same_as<BundleSummary>;
};

template <class B>
inline constexpr bool kBackendOptimizesGlobal = requires(B& backend, BundleProblem& bundle) {
  { backend.optimize_global(bundle) } -> std::same_as<BundleSummary>;
};

template <class B>
inline constexpr bool kBackendOptimizesPose = requires(B& backend, PoseProblem& pose) {
  { backend.optimize_pose(pose) } -> std::same_as<PoseSummary>;
};

}  // namespace detail

/// A bundle-adjustment policy; the contract is stated at the top of concepts/backend.hpp.
template <class B>
concept Backend = std::movable<B> && detail::kBackendHasOptions<B> && detail::kBackendOptimizesLocal<B> &&
    detail::kBackendOptimizesGlobal<B> && detail::kBackendOptimizesPose<B>;

/// A Backend that can also correct a loop (see the top of concepts/backend.hpp).
template <class B>
concept OptimizesPoseGraph = requires(B& backend, PoseGraphProblem& graph) {
  { backend.optimize_pose_graph(graph) } -> std::same_as<PoseGraphSummary>;
};

/// True when B models Backend; `static_assert(check_backend<B>())` instead reports which requirement
/// failed, one line each.
template <class B>
consteval bool check_backend() {
  static_assert(std::movable<B>, "Backend: the type must be movable, it is held by value (see concepts/backend.hpp)");
  static_assert(detail::kBackendHasOptions<B>, "Backend: needs a nested `Options` type (see concepts/backend.hpp)");
  static_assert(
      detail::kBackendOptimizesLocal<B>,
      "Backend: needs `maskslam::BundleSummary optimize_local(maskslam::BundleProblem&)` (see concepts/backend.hpp)");
  static_assert(
      detail::kBackendOptimizesGlobal<B>,
      "Backend: needs `maskslam::BundleSummary optimize_global(maskslam::BundleProblem&)` (see concepts/backend.hpp)");
  static_assert(
      detail::kBackendOptimizesPose<B>,
      "Backend: needs `maskslam::PoseSummary optimize_pose(maskslam::PoseProblem&)` (see concepts/backend.hpp)");
  return Backend<B>;
}

}  // namespace maskslam
