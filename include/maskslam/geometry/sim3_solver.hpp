#pragma once

// The similarity between two keyframes of a monocular map from their matched map points, the geometric test
// of a loop closure (ORB-SLAM2's Sim3Solver and OptimizeSim3). Each match is one map point seen by keyframe 1
// and one seen by keyframe 2, both expressed in their keyframe's camera frame; the similarity S_12 maps
// camera-2 coordinates into camera 1 (x1 = s R x2 + t) and so also holds the scale drift accumulated
// between the two visits.
// - RANSAC draws three matches and aligns them in closed form (Umeyama, geometry/umeyama.hpp); a match is an
//   inlier when S_12 x2 reprojects onto keyframe 1's keypoint and S_12^-1 x1 onto keyframe 2's, each within
//   chi2 sigma^2 pixels squared (9.21, chi-square 2 dof at 99 %, as ORB-SLAM).
// - refine_sim3 then minimises both reprojection errors over S_12 with Levenberg-Marquardt on the Huber loss:
//   a monocular point's depth is far less certain than its direction, so an alignment of 3D positions alone
//   would be dominated by the distant points.

#include <array>
#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/geometry/damped_step.hpp"
#include "maskslam/geometry/ransac.hpp"
#include "maskslam/geometry/sim3.hpp"
#include "maskslam/geometry/umeyama.hpp"

namespace maskslam {

/// One matched pair of map points: positions in each keyframe's camera frame, and the undistorted pixels
/// (pinhole, level 0) and standard deviations (pixels) of the keypoints that observe them.
struct Sim3Match {
  Eigen::Vector3d x1;
  Eigen::Vector3d x2;
  Eigen::Vector2d pixel1;
  Eigen::Vector2d pixel2;
  double sigma1 = 1.0;
  double sigma2 = 1.0;
};

/// Pinhole intrinsics of the ideal (undistorted) image both keyframes share.
struct Sim3Intrinsics {
  double fx = 1.0;
  double fy = 1.0;
  double cx = 0.0;
  double cy = 0.0;
};

struct Sim3SolverOptions {
  /// Squared reprojection error, in sigma units, below which a match is an inlier in one image.
  double chi2 = 9.210;
  RansacOptions ransac{300, 0, 0.99, 0};
  /// Levenberg-Marquardt iterations of each refinement round; two rounds, inliers re-selected between.
  int refine_iterations = 10;
  /// Huber threshold of the refinement, on the whitened error of one image (ORB-SLAM: sqrt(10)).
  double huber_delta = 3.1622776601683795;
  /// The images see the scale only through parallax. When the keyframes stand at (nearly) the same place, or
  /// the points are far off against the distance between them, pushing the points out (scale up,
  /// translation down) costs nothing in either image, and the refinement can slide towards a pure rotation:
  /// on the masked driving circuit, whose second lap replays the first lap's images, it took the three-point
  /// alignment's 0.974 to 77.5 and gained inliers. A refined scale further than this factor from the
  /// alignment's, which measures it in 3D, is replaced by a refinement that keeps the alignment's scale.
  double max_refined_scale_change = 1.5;
};

struct Sim3Estimate {
  bool success = false;
  Sim3d S_12;
  /// One flag per match, 1 = inlier of S_12.
  std::vector<char> inliers;
  int num_inliers = 0;
};

namespace detail {

/// Whitened reprojection errors of a match under S_12 (first two: in keyframe 1, last two: in keyframe 2),
/// or nullopt when a transformed point is not in front of the camera that should see it.
std::optional<Eigen::Vector4d> sim3_match_error(const Sim3d& S_12, const Sim3d& S_21, const Sim3Match& m,
                                                const Sim3Intrinsics& k);

/// Marks the inliers of S_12; returns their count.
int classify_sim3_matches(const Sim3d& S_12, std::span<const Sim3Match> matches, const Sim3Intrinsics& k,
                          double chi2, std::vector<char>& inliers);

}  // namespace detail

/// Whether refine_sim3 may change the scale of its start.
enum class Sim3Scale { Free, Fixed };

/// Levenberg-Marquardt on both reprojection errors of the matches flagged in `use` (all when empty), from
/// `initial`; two rounds, the second on the inliers of the first. Returns the refined similarity and its
/// inliers among all matches. success is false when fewer than 3 matches are usable or the result is not
/// finite; then S_12 is `initial`. With Sim3Scale::Fixed only rotation and translation move.
Sim3Estimate refine_sim3(const Sim3d& initial, std::span<const Sim3Match> matches, const Sim3Intrinsics& k,
                         std::vector<char> use, const Sim3SolverOptions& options = {},
                         Sim3Scale scale = Sim3Scale::Free);

/// RANSAC over minimal three-match alignments, then refine_sim3 from the best on its inliers. When that
/// refinement slides the scale by more than `max_refined_scale_change`, the refinement is redone with the
/// alignment's scale fixed. success is false when there are fewer than 3 matches or no sample or refinement
/// explains more than `min_inliers` of them.
Sim3Estimate estimate_sim3(std::span<const Sim3Match> matches, const Sim3Intrinsics& k, int min_inliers,
                           const Sim3SolverOptions& options = {});

}  // namespace maskslam
