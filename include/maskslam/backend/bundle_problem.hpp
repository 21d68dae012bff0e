#pragma once

// The data a Backend optimises, as plain structs the SLAM map fills and reads back. Units and frames:
// - a keyframe pose is T_camera_world (world point -> camera frame), metres;
// - a point is p_world, metres;
// - an observation is the measured, distorted pixel (u, v) of one point in one keyframe, as the ORB
//   extractor returned it, with sigma the keypoint's standard deviation in pixels; ORB-SLAM takes
//   sigma = scale_factor^octave, so a keypoint of pyramid level 3 at scale 1.2 has sigma 1.728;
// - residuals are whitened, r = (project(T_camera_world p_world) - pixel) / sigma, so one robust
//   threshold (kChi2TwoDof95) holds at every octave.
// Keyframes and points marked `fixed` are used but never moved. Indices refer to the vectors' positions.

#include <Eigen/Core>
#include <cstddef>
#include <stop_token>
#include <string>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/geometry/camera.hpp"
#include "maskslam/geometry/se3.hpp"

namespace maskslam {

/// 95 % quantile of the chi-square distribution with 2 degrees of freedom: a whitened reprojection
/// error with |r|^2 above it is an outlier (as in ORB-SLAM).
inline constexpr double kChi2TwoDof95 = 5.991;

/// A keyframe's pose in a bundle problem.
struct BundleKeyframe {
  SE3d T_camera_world;
  bool fixed = false;
};

/// A map point in a bundle problem.
struct BundlePoint {
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  bool fixed = false;
};

/// Point `point` seen in keyframe `keyframe` at distorted pixel `pixel` with std deviation `sigma` (px).
struct BundleObservation {
  std::size_t keyframe = 0;
  std::size_t point = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double sigma = 1.0;
};

/// Keyframes, points and their observations, all seen by one camera.
struct BundleProblem {
  PinholeCamera camera;
  std::vector<BundleKeyframe> keyframes;
  std::vector<BundlePoint> points;
  std::vector<BundleObservation> observations;
  /// Once stop_requested(), optimize_local may end early with what it has reached (see concepts/backend.hpp).
  /// The default token never stops.
  std::stop_token stop;
};

/// Throws InputError for an invalid camera or an observation that refers to a keyframe or point the
/// problem does not hold; every Backend checks this first, whether or not it moves anything.
inline void validate_bundle_problem(const BundleProblem& problem) {
  problem.camera.validate();
  for (std::size_t k = 0; k < problem.observations.size(); ++k) {
    const BundleObservation& observation = problem.observations[k];
    if (observation.keyframe >= problem.keyframes.size() || observation.point >= problem.points.size()) {
      throw InputError("bundle problem: observation #" + std::to_string(k) + " refers to keyframe " +
                       std::to_string(observation.keyframe) + " of " + std::to_string(problem.keyframes.size()) +
                       " and point " + std::to_string(observation.point) + " of " +
                       std::to_string(problem.points.size()));
    }
  }
}

/// What a bundle adjustment did. `inlier[k]` refers to problem.observations[k]: true when, at the
/// solution, the point lies in front of the camera and its whitened squared error is at most
/// kChi2TwoDof95 (the map culls the others).
struct BundleSummary {
  bool usable = false;  ///< the solver ran and the problem holds its solution
  int iterations = 0;   ///< solver iterations over all passes
  /// 1/2 sum of the (robustified) squared whitened residuals the solver saw: initial_cost at the start of
  /// its first pass, final_cost at the end of its last pass (a later pass may drop outliers and the loss).
  double initial_cost = 0.0;
  double final_cost = 0.0;
  std::vector<bool> inlier;
  std::size_t inliers = 0;
};

/// A world point with known position seen at a pixel of the camera being located.
struct PoseObservation {
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double sigma = 1.0;
};

/// Motion-only problem: the pose of one frame from its 2D-3D matches; T_camera_world is the initial
/// guess (e.g. from the motion model or PnP) and receives the result.
struct PoseProblem {
  PinholeCamera camera;
  SE3d T_camera_world;
  std::vector<PoseObservation> observations;
};

/// What a motion-only optimisation did; `inlier[k]` refers to problem.observations[k], same test as
/// in BundleSummary.
struct PoseSummary {
  bool usable = false;
  int iterations = 0;
  double initial_cost = 0.0;  ///< as in BundleSummary
  double final_cost = 0.0;
  std::vector<bool> inlier;
  std::size_t inliers = 0;
};

}  // namespace maskslam
