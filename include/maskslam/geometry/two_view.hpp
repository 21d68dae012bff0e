#pragma once

// Two-view geometry for monocular initialisation, after ORB-SLAM (Mur-Artal et al. 2015, sec. IV):
// a homography and a fundamental matrix are fitted with RANSAC and scored by symmetric transfer error,
//   S_M = sum_i rho(d^2(x2, M x1) / sigma^2) + rho(d^2(x1, M^-1 x2) / sigma^2),
//   rho(c) = 5.991 - c when c < T_M, else 0 (T_H = 5.991, T_F = 3.841: chi-square 95% with 2 and 1 dof),
// then the homography is chosen when R_H = S_H / (S_H + S_F) > 0.45 and the motion is recovered from it
// (Faugeras' decomposition, eight solutions) or from the essential matrix (four solutions), keeping the
// solution under which most points triangulate in front of both cameras with small reprojection error.
//
// Points are normalized image coordinates (x, y) = K^-1 (u, v, 1) of undistorted keypoints
// (PinholeCamera::normalize_pixel), so the fundamental matrix fitted on them is an essential matrix up to
// its singular value constraint; every threshold is in those units (TwoViewOptions::for_camera converts).
// Convention: x2^T F x1 = 0, x2 ~ H x1, and the motion is T_camera2_camera1 with |t| = 1.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <span>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/geometry/camera.hpp"
#include "maskslam/geometry/ransac.hpp"
#include "maskslam/geometry/se3.hpp"
#include "maskslam/geometry/triangulation.hpp"

namespace maskslam {

/// Chi-square 95% quantiles with one and two degrees of freedom.
inline constexpr double kChiSquare1Dof = 3.841;
inline constexpr double kChiSquare2Dof = 5.991;

/// Settings of two-view initialisation. sigma is the keypoint noise in normalized units.
struct TwoViewOptions {
  /// Standard deviation of point noise in normalized units (pixel sigma / focal length); must be > 0.
  double sigma = 0.0;
  /// ORB-SLAM draws 200 samples for each model.
  RansacOptions ransac{200, 0, 0.999, 0};
  /// The homography is chosen when S_H / (S_H + S_F) exceeds this.
  double homography_ratio_threshold = 0.45;
  /// Parallax (degrees) of the 50th most parallactic point must reach this.
  double min_parallax_deg = 1.0;
  /// The chosen motion must triangulate at least this many points, and its model must have as many inliers.
  int min_triangulated = 50;
  /// A match is still when it moved by at most still_sigmas x sigma between the views. The camera counts as
  /// still when at least still_share of the matches are: points at infinity do not move under translation
  /// either, but the caller keeps its reference while the camera is still, so the baseline grows.
  double still_sigmas = 3.0;
  double still_share = 0.8;
  /// A failed reconstruction is blamed on a rotation without translation when a rotation alone maps this share
  /// of the model's inliers within the homography's inlier bound (no parallax: nothing can be triangulated).
  double rotation_share = 0.9;

  /// Options whose sigma is pixel_sigma pixels of `camera` (divided by the mean focal length).
  static TwoViewOptions for_camera(const PinholeCamera& camera, double pixel_sigma = 1.0) {
    TwoViewOptions options;
    options.sigma = pixel_sigma * 2.0 / (camera.fx + camera.fy);
    return options;
  }
};

/// Which model the motion was recovered from.
enum class TwoViewModel { Homography, Fundamental };

/// Why two-view reconstruction did (not) produce a motion.
/// The statuses name what a user can act on: a still or only rotating camera needs to move sideways, too few
/// inliers means the matches are mostly wrong (repeated texture, a stale reference, moving objects).
enum class TwoViewStatus {
  Ok,
  TooFewMatches,
  NoModel,
  NoMotion,
  TooFewInliers,
  Rotation,
  TooFewTriangulated,
  AmbiguousMotion,
  LowParallax
};

/// A short English explanation of a status, for logs and TrackResult.
const char* to_string(TwoViewStatus status);

/// Relative motion and structure from two views.
struct TwoViewResult {
  TwoViewStatus status = TwoViewStatus::TooFewMatches;
  bool success() const { return status == TwoViewStatus::Ok; }
  TwoViewModel model = TwoViewModel::Fundamental;
  /// R_H = S_H / (S_H + S_F); 0 when neither model fitted.
  double homography_ratio = 0.0;
  double score_homography = 0.0;
  double score_fundamental = 0.0;
  /// Inlier matches of each model (0 where it did not fit).
  int inliers_homography = 0;
  int inliers_fundamental = 0;
  /// Share of the matches that stayed within still_sigmas x sigma.
  double still_share = 0.0;
  /// Maps camera-1 coordinates to camera-2 coordinates; |translation| = 1.
  SE3d T_camera2_camera1;
  /// One entry per match; meaningful where triangulated[i] is 1.
  std::vector<Eigen::Vector3d> points_camera1;
  std::vector<char> triangulated;
  int num_triangulated = 0;
  /// Inliers of the chosen model.
  std::vector<char> inliers;
  /// Parallax in degrees of the 50th most parallactic triangulated point (the smallest if fewer).
  double parallax_deg = 0.0;
};

/// One motion of a homography decomposition, with the plane normal in camera-1 coordinates.
struct HomographyMotion {
  SE3d T_camera2_camera1;
  Eigen::Vector3d normal_camera1;
};

namespace detail {

// Hartley's normalisation of the selected points: centroid to the origin, mean distance sqrt(2).
std::optional<Eigen::Matrix3d> hartley_normalization(std::span<const Eigen::Vector2d> x,
                                                     std::span<const int> indices);

// Null vector of A (rows = equations, 9 columns), or nullopt when the null space has more than one
// dimension (the second smallest singular value vanishes: a degenerate configuration).
std::optional<Eigen::Matrix3d> dlt_null_vector(Eigen::Matrix<double, Eigen::Dynamic, 9>& A);

// Normalized 8-point (or more) fundamental matrix of the selected matches, rank 2 enforced.
std::optional<Eigen::Matrix3d> fundamental_dlt(std::span<const Eigen::Vector2d> x1,
                                               std::span<const Eigen::Vector2d> x2,
                                               std::span<const int> indices);

// Normalized 4-point (or more) DLT homography of the selected matches, x2 ~ H x1.
std::optional<Eigen::Matrix3d> homography_dlt(std::span<const Eigen::Vector2d> x1,
                                              std::span<const Eigen::Vector2d> x2,
                                              std::span<const int> indices);

std::vector<int> all_indices(std::size_t n);

void require_same_size(std::span<const Eigen::Vector2d> x1, std::span<const Eigen::Vector2d> x2);

// Counts the inlier matches that triangulate in front of both cameras (or at near-zero parallax, where the
// sign of depth means nothing) with reprojection error below 2 sigma in both views; ORB-SLAM's CheckRT.
struct MotionCheck {
  int num_good = 0;
  double parallax_deg = 0.0;
  std::vector<Eigen::Vector3d> points;
  std::vector<char> triangulated;
};

inline constexpr double kMinParallaxCosine = 0.99998;

MotionCheck check_motion(const SE3d& T_camera2_camera1, std::span<const Eigen::Vector2d> x1,
                         std::span<const Eigen::Vector2d> x2, const std::vector<char>& inliers, double sigma);

struct RotationFit {
  double share = 0.0;
  double angle = 0.0;  // radians
};

// The least-squares rotation between the selected matches' bearings (Kabsch), and the share of them it maps
// within the homography's inlier bound in both directions: 1 for a camera that turns on the spot.
RotationFit fit_rotation(std::span<const Eigen::Vector2d> x1, std::span<const Eigen::Vector2d> x2,
                         const std::vector<char>& selected, double sigma);

}  // namespace detail

/// Normalized 8-point fundamental matrix (x2^T F x1 = 0, rank 2, unit Frobenius norm) from >= 8 matches
/// (least squares beyond 8); nullopt for fewer matches or a degenerate configuration (e.g. a plane).
std::optional<Eigen::Matrix3d> fundamental_8point(std::span<const Eigen::Vector2d> x1,
                                                  std::span<const Eigen::Vector2d> x2);

/// The nearest essential matrix (singular values 1, 1, 0) to a 3x3 matrix.
Eigen::Matrix3d project_to_essential(const Eigen::Matrix3d& M);

/// Essential matrix from >= 8 matches of normalized points: the 8-point fit projected onto the essential
/// manifold.
std::optional<Eigen::Matrix3d> essential_8point(std::span<const Eigen::Vector2d> x1,
                                                std::span<const Eigen::Vector2d> x2);

/// Normalized DLT homography x2 ~ H x1 (unit Frobenius norm) from >= 4 matches; nullopt for fewer or for a
/// degenerate configuration (three collinear points among four).
std::optional<Eigen::Matrix3d> homography_dlt(std::span<const Eigen::Vector2d> x1,
                                              std::span<const Eigen::Vector2d> x2);

/// ORB-SLAM's fundamental score: squared distances to the epipolar lines in both images over sigma^2; a
/// match is an inlier when both are below 3.841, and then adds 5.991 - chi^2 per image to the score.
double fundamental_score(const Eigen::Matrix3d& F, std::span<const Eigen::Vector2d> x1,
                         std::span<const Eigen::Vector2d> x2, double sigma, std::vector<char>& inliers);

/// ORB-SLAM's homography score: squared transfer errors x2 vs H x1 and x1 vs H^-1 x2 over sigma^2; a match
/// is an inlier when both are below 5.991, and then adds 5.991 - chi^2 per direction to the score.
double homography_score(const Eigen::Matrix3d& H, std::span<const Eigen::Vector2d> x1,
                        std::span<const Eigen::Vector2d> x2, double sigma, std::vector<char>& inliers);

/// RANSAC over 8-point fundamental matrices scored by fundamental_score, refitted on the inliers.
RansacResult<Eigen::Matrix3d> fundamental_ransac(std::span<const Eigen::Vector2d> x1,
                                                 std::span<const Eigen::Vector2d> x2, double sigma,
                                                 const RansacOptions& options);

/// RANSAC over 4-point homographies scored by homography_score, refitted on the inliers.
RansacResult<Eigen::Matrix3d> homography_ransac(std::span<const Eigen::Vector2d> x1,
                                                std::span<const Eigen::Vector2d> x2, double sigma,
                                                const RansacOptions& options);

/// The four motions (R1, t), (R1, -t), (R2, t), (R2, -t) of an essential matrix, |t| = 1.
std::array<SE3d, 4> decompose_essential(const Eigen::Matrix3d& E);

/// Faugeras' decomposition of a homography between normalized points into its eight motions
/// (|t| = 1, normal with positive z); empty when two singular values coincide (pure rotation or a
/// degenerate H), where the decomposition is not unique.
std::vector<HomographyMotion> decompose_homography(const Eigen::Matrix3d& H);

/// Monocular initialisation from matched normalized points: H and F by RANSAC, model selection, motion
/// recovery and triangulation. Throws InputError when the point lists differ in size or sigma <= 0.
TwoViewResult reconstruct_two_view(std::span<const Eigen::Vector2d> x1, std::span<const Eigen::Vector2d> x2,
                                   const TwoViewOptions& options);

}  // namespace maskslam
