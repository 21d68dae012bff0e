#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "../support/gaussian_noise.hpp"
#include "../support/poses.hpp"
#include "maskslam/geometry/two_view.hpp"

using maskslam::SE3d;
using maskslam::TwoViewModel;
using maskslam::TwoViewStatus;
using maskslam::test_support::kFocal;
using maskslam::test_support::pose;
using maskslam::test_support::rotation_error_deg;

namespace {

constexpr double kSigma = 1.0 / kFocal;  // one pixel

// The plane n.p = d of the planar scenes, in camera-1 coordinates.
const Eigen::Vector3d kPlaneNormal = Eigen::Vector3d(-0.3, 0.2, 1.0).normalized();
constexpr double kPlaneDistance = 5.0;

struct Scene {
  SE3d T_2_1;
  std::vector<Eigen::Vector3d> points;  // camera-1 frame
  std::vector<Eigen::Vector2d> x1, x2;
  std::vector<char> is_outlier;
};

// Points in front of both cameras inside a 640x480 field of view at f = 500; planar puts them on a tilted
// plane. noise_px is Gaussian pixel noise; a fraction of matches is replaced by random points in view 2.
Scene make_scene(const SE3d& T_2_1, int n, bool planar, double noise_px, double outlier_fraction, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.6, 0.6), v(-0.45, 0.45), depth(3.0, 8.0), unit(0.0, 1.0);
  maskslam::test_support::GaussianNoise noise(noise_px / kFocal);
  const Eigen::Vector3d normal = kPlaneNormal;
  Scene scene;
  scene.T_2_1 = T_2_1;
  while (static_cast<int>(scene.points.size()) < n) {
    const Eigen::Vector3d ray(u(rng), v(rng), 1.0);
    const double d = planar ? kPlaneDistance / normal.dot(ray) : depth(rng);
    const Eigen::Vector3d p = ray * d;
    const Eigen::Vector3d p2 = T_2_1 * p;
    if (p2.z() <= 0.5 || std::abs(p2.x() / p2.z()) > 0.64 || std::abs(p2.y() / p2.z()) > 0.48) continue;
    scene.points.push_back(p);
    scene.x1.push_back(p.hnormalized() + Eigen::Vector2d(noise(rng), noise(rng)));
    const bool outlier = unit(rng) < outlier_fraction;
    scene.is_outlier.push_back(outlier);
    scene.x2.push_back(outlier ? Eigen::Vector2d(u(rng), v(rng)) : Eigen::Vector2d(p2.hnormalized() + Eigen::Vector2d(noise(rng), noise(rng))));
  }
  return scene;
}

Eigen::Matrix3d essential(const SE3d& T_2_1) {
  return maskslam::hat(Eigen::Vector3d(T_2_1.translation())) * T_2_1.rotation();
}

// Distance between matrices defined up to scale and sign.
double projective_distance(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Matrix3d an = a / a.norm(), bn = b / b.norm();
  return std::min((an - bn).norm(), (an + bn).norm());
}

double direction_error_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

const SE3d kMotion = pose(0.03, -0.12, 0.02, -0.6, 0.1, 0.15);

}  // namespace

TEST_CASE("8-point fundamental and essential matrices are exact without noise", "[two_view]") {
  const Scene scene = make_scene(kMotion, 60, false, 0.0, 0.0, 1);
  const auto F8 = maskslam::fundamental_8point(std::span(scene.x1).first(8), std::span(scene.x2).first(8));
  REQUIRE(F8);
  REQUIRE(projective_distance(*F8, essential(kMotion)) < 1e-9);
  const auto F = maskslam::fundamental_8point(scene.x1, scene.x2);
  REQUIRE(F);
  REQUIRE(projective_distance(*F, essential(kMotion)) < 1e-9);
  const auto E = maskslam::essential_8point(scene.x1, scene.x2);
  REQUIRE(E);
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3d>(*E).singularValues();
  REQUIRE((sv - Eigen::Vector3d(1, 1, 0)).norm() < 1e-12);
  REQUIRE(projective_distance(*E, essential(kMotion)) < 1e-9);
}

TEST_CASE("4-point homography is exact on a plane without noise", "[two_view]") {
  const Scene scene = make_scene(kMotion, 40, true, 0.0, 0.0, 2);
  const auto H4 = maskslam::homography_dlt(std::span(scene.x1).first(4), std::span(scene.x2).first(4));
  REQUIRE(H4);
  const auto H = maskslam::homography_dlt(scene.x1, scene.x2);
  REQUIRE(H);
  // p2 = R p + t (n.p) / d for points on the plane, so H = R + t n^T / d.
  const Eigen::Matrix3d expected = kMotion.rotation() + kMotion.translation() * kPlaneNormal.transpose() / kPlaneDistance;
  REQUIRE(projective_distance(*H, expected) < 1e-9);
  REQUIRE(projective_distance(*H4, expected) < 1e-9);
  for (std::size_t i = 0; i < scene.x1.size(); ++i) {
    REQUIRE(((*H * scene.x1[i].homogeneous()).hnormalized() - scene.x2[i]).norm() < 1e-12);
  }
}

TEST_CASE("Essential decomposition contains the true motion", "[two_view]") {
  const auto motions = maskslam::decompose_essential(essential(kMotion));
  int found = 0;
  for (const SE3d& m : motions) {
    if (rotation_error_deg(m, kMotion) < 1e-8 && direction_error_deg(m.translation(), kMotion.translation()) < 1e-8) {
      ++found;
    }
    REQUIRE(m.translation().norm() == Approx(1.0));
    REQUIRE(m.rotation().determinant() == Approx(1.0));
  }
  REQUIRE(found == 1);
}

TEST_CASE("Homography decomposition contains the true motion and plane normal", "[two_view]") {
  const Eigen::Matrix3d H = kMotion.rotation() + kMotion.translation() * kPlaneNormal.transpose() / kPlaneDistance;
  const auto motions = maskslam::decompose_homography(H * -2.5);
  REQUIRE(motions.size() == 8);
  int found = 0;
  for (const auto& m : motions) {
    const bool same_motion = rotation_error_deg(m.T_camera2_camera1, kMotion) < 1e-7 &&
                             direction_error_deg(m.T_camera2_camera1.translation(), kMotion.translation()) < 1e-7;
    if (same_motion && direction_error_deg(m.normal_camera1, kPlaneNormal) < 1e-7) ++found;
  }
  REQUIRE(found >= 1);
  // A pure rotation has three equal singular values: no unique decomposition.
  REQUIRE(maskslam::decompose_homography(kMotion.rotation()).empty());
}

TEST_CASE("ORB-SLAM scores match hand-computed chi-square terms", "[two_view]") {
  // F = [t]x with t = (1, 0, 0): epipolar lines are horizontal, the distance is the row difference.
  const Eigen::Matrix3d F = maskslam::hat(Eigen::Vector3d(1, 0, 0));
  const std::vector<Eigen::Vector2d> x1 = {{0.0, 0.0}, {0.1, 0.2}};
  const std::vector<Eigen::Vector2d> x2 = {{0.5, 1.5 * kSigma}, {0.3, 0.2 + 3.0 * kSigma}};
  std::vector<char> inliers;
  const double score = maskslam::fundamental_score(F, x1, x2, kSigma, inliers);
  REQUIRE(inliers == std::vector<char>{1, 0});  // 1.5^2 = 2.25 < 3.841 < 9
  REQUIRE(score == Approx(2 * (5.991 - 2.25)).epsilon(1e-9));

  const Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  const std::vector<Eigen::Vector2d> y2 = {{0.0, 2.0 * kSigma}, {0.1 + 2.5 * kSigma, 0.2}};
  const double h_score = maskslam::homography_score(H, x1, y2, kSigma, inliers);
  REQUIRE(inliers == std::vector<char>{1, 0});  // 4 < 5.991 < 6.25
  REQUIRE(h_score == Approx(2 * (5.991 - 4.0)).epsilon(1e-9));
}

TEST_CASE("F and H RANSAC find the inliers among 40% outliers", "[two_view]") {
  const maskslam::RansacOptions options{500, 0, 0.999, 3};
  const Scene general = make_scene(kMotion, 400, false, 0.5, 0.4, 3);
  const auto F = maskslam::fundamental_ransac(general.x1, general.x2, kSigma, options);
  REQUIRE(F.success);
  int wrong = 0, missed = 0, truly_in = 0;
  for (std::size_t i = 0; i < general.x1.size(); ++i) {
    if (!general.is_outlier[i]) ++truly_in;
    if (F.inliers[i] && general.is_outlier[i]) ++wrong;
    if (!F.inliers[i] && !general.is_outlier[i]) ++missed;
  }
  // A random outlier lands within 2 px of its epipolar line by chance now and then.
  CHECK(wrong < 0.1 * truly_in);
  CHECK(missed < 0.05 * truly_in);
  REQUIRE(projective_distance(F.model, essential(kMotion)) < 0.02);

  const Scene plane = make_scene(kMotion, 400, true, 0.5, 0.4, 4);
  const auto H = maskslam::homography_ransac(plane.x1, plane.x2, kSigma, options);
  REQUIRE(H.success);
  int h_wrong = 0, h_missed = 0;
  for (std::size_t i = 0; i < plane.x1.size(); ++i) {
    if (H.inliers[i] && plane.is_outlier[i]) ++h_wrong;
    if (!H.inliers[i] && !plane.is_outlier[i]) ++h_missed;
  }
  CHECK(h_wrong <= 2);
  CHECK(h_missed < 10);
  // Repeatable: the same seed gives the same result.
  const auto H_again = maskslam::homography_ransac(plane.x1, plane.x2, kSigma, options);
  REQUIRE(H_again.model == H.model);
  REQUIRE(H_again.iterations == H.iterations);
}

TEST_CASE("reconstruct_two_view recovers a general scene through F", "[two_view]") {
  maskslam::TwoViewOptions options;
  options.sigma = kSigma;
  SECTION("exact without noise") {
    const Scene scene = make_scene(kMotion, 300, false, 0.0, 0.0, 5);
    const auto result = maskslam::reconstruct_two_view(scene.x1, scene.x2, options);
    REQUIRE(result.success());
    REQUIRE(result.model == TwoViewModel::Fundamental);
    REQUIRE(result.homography_ratio < 0.45);
    REQUIRE(rotation_error_deg(result.T_camera2_camera1, kMotion) < 1e-7);
    REQUIRE(direction_error_deg(result.T_camera2_camera1.translation(), kMotion.translation()) < 1e-7);
    const double scale = kMotion.translation().norm();
    REQUIRE(result.num_triangulated == 300);
    for (std::size_t i = 0; i < scene.points.size(); ++i) {
      REQUIRE((result.points_camera1[i] * scale - scene.points[i]).norm() < 1e-7);
    }
    REQUIRE(result.parallax_deg > 1.0);
  }
  SECTION("within tolerance with 1 px noise and 30% outliers") {
    // ORB-SLAM's 200 samples rarely hold 8 inliers at this outlier rate, and its chi-square band keeps only
    // ~83% of the inliers (the epipolar distance carries the noise of both images).
    options.ransac.max_iterations = 1000;
    const Scene scene = make_scene(kMotion, 400, false, 1.0, 0.3, 6);
    const auto result = maskslam::reconstruct_two_view(scene.x1, scene.x2, options);
    INFO(maskslam::to_string(result.status));
    REQUIRE(result.success());
    REQUIRE(result.model == TwoViewModel::Fundamental);
    // A linear fit with a mostly sideways baseline trades rotation about y against translation direction
    // (the bas-relief ambiguity); bundle adjustment after initialisation removes the rest.
    REQUIRE(rotation_error_deg(result.T_camera2_camera1, kMotion) < 1.0);
    REQUIRE(direction_error_deg(result.T_camera2_camera1.translation(), kMotion.translation()) < 8.0);
    int outliers_triangulated = 0;
    for (std::size_t i = 0; i < scene.x1.size(); ++i) outliers_triangulated += result.triangulated[i] && scene.is_outlier[i];
    REQUIRE(outliers_triangulated < 10);
    REQUIRE(result.num_triangulated > 200);
  }
}

TEST_CASE("reconstruct_two_view recovers a planar scene through H", "[two_view]") {
  maskslam::TwoViewOptions options;
  options.sigma = kSigma;
  const Scene scene = make_scene(kMotion, 300, true, 0.5, 0.3, 7);
  const auto result = maskslam::reconstruct_two_view(scene.x1, scene.x2, options);
  INFO(maskslam::to_string(result.status));
  REQUIRE(result.success());
  REQUIRE(result.model == TwoViewModel::Homography);
  REQUIRE(result.homography_ratio > 0.45);
  REQUIRE(rotation_error_deg(result.T_camera2_camera1, kMotion) < 0.3);
  REQUIRE(direction_error_deg(result.T_camera2_camera1.translation(), kMotion.translation()) < 3.0);
}

TEST_CASE("reconstruct_two_view reports why it fails", "[two_view]") {
  maskslam::TwoViewOptions options;
  options.sigma = kSigma;
  SECTION("too few matches") {
    const Scene scene = make_scene(kMotion, 7, false, 0.0, 0.0, 8);
    const auto result = maskslam::reconstruct_two_view(scene.x1, scene.x2, options);
    REQUIRE(result.status == TwoViewStatus::TooFewMatches);
    REQUIRE_FALSE(result.success());
  }
  SECTION("pure rotation has no parallax, and the status says the camera only rotates") {
    const Scene scene = make_scene(pose(0.02, -0.05, 0.01, 0, 0, 0), 200, false, 0.5, 0.0, 9);
    const auto result = maskslam::reconstruct_two_view(scene.x1, scene.x2, options);
    REQUIRE_FALSE(result.success());
    REQUIRE(result.status == TwoViewStatus::Rotation);
    REQUIRE(std::isfinite(result.parallax_deg));
    REQUIRE(result.parallax_deg < 1.0);
  }
  SECTION("a still camera is told apart from a lack of triangulated points") {
    // 0.05 rad of rotation with 1 cm of translation at 3-8 m: 25 px of motion, yet under 0.2 degrees of parallax.
    const Scene turning = make_scene(pose(0.0, 0.05, 0.0, 0.01, 0, 0), 200, false, 0.5, 0.0, 12);
    REQUIRE(maskslam::reconstruct_two_view(turning.x1, turning.x2, options).status == TwoViewStatus::Rotation);
    const Scene still = make_scene(SE3d(), 200, false, 0.7, 0.0, 13);
    const auto result = maskslam::reconstruct_two_view(still.x1, still.x2, options);
    REQUIRE(result.status == TwoViewStatus::NoMotion);
    REQUIRE(result.still_share > 0.95);
  }
  SECTION("a still camera watching a moving object builds nothing; far points do not stop a moving camera") {
    // Points of an object that moves by kMotion before a still camera: the still rest of the view either
    // decides (most of the view) or leaves no single motion that the matches agree on.
    const auto object_moves = [](int in_20, unsigned seed) {
      Scene scene = make_scene(SE3d(), 300, false, 0.5, 0.0, seed);
      maskslam::test_support::GaussianNoise noise(0.5 / kFocal);
      std::mt19937 rng(seed);
      for (std::size_t i = 0; i < scene.x2.size(); ++i) {
        const Eigen::Vector3d p2 = kMotion * scene.points[i];
        if (int(i % 20) >= in_20 || p2.z() <= 0.5 || std::abs(p2.x() / p2.z()) > 0.64 || std::abs(p2.y() / p2.z()) > 0.48) {
          continue;
        }
        scene.x2[i] = p2.hnormalized() + Eigen::Vector2d(noise(rng), noise(rng));
      }
      return scene;
    };
    const Scene small = object_moves(3, 15);
    const auto small_result = maskslam::reconstruct_two_view(small.x1, small.x2, options);
    CHECK(small_result.still_share >= options.still_share);
    CHECK(small_result.status == TwoViewStatus::NoMotion);
    for (int in_20 : {7, 11, 15}) {
      const Scene large = object_moves(in_20, 14);
      const auto large_result = maskslam::reconstruct_two_view(large.x1, large.x2, options);
      CAPTURE(in_20, large_result.still_share, to_string(large_result.status));
      CHECK(large_result.still_share > 0.3);
      CHECK_FALSE(large_result.success());
    }

    // Two thirds of the matches from points at infinity, the camera moving by kMotion's translation only:
    // they are far points of that motion, and the reconstruction stands.
    Scene far = make_scene(pose(0, 0, 0, -0.6, 0.1, 0.15), 300, false, 0.5, 0.0, 17);
    maskslam::test_support::GaussianNoise noise(0.5 / kFocal);
    std::mt19937 rng(18);
    for (std::size_t i = 0; i < far.x2.size(); i += 3) {
      far.x2[i] = far.x1[i] + Eigen::Vector2d(noise(rng), noise(rng));
      if (i + 1 < far.x2.size()) far.x2[i + 1] = far.x1[i + 1] + Eigen::Vector2d(noise(rng), noise(rng));
    }
    const auto moving = maskslam::reconstruct_two_view(far.x1, far.x2, options);
    CHECK(moving.still_share > 0.6);
    CHECK(moving.success());
  }
  SECTION("matches that fit no motion are too few inliers, not a triangulation failure") {
    const Scene scene = make_scene(kMotion, 200, false, 0.5, 1.0, 15);
    const auto result = maskslam::reconstruct_two_view(scene.x1, scene.x2, options);
    REQUIRE(result.status == TwoViewStatus::TooFewInliers);
    REQUIRE(std::max(result.inliers_homography, result.inliers_fundamental) < options.min_triangulated);
  }
  SECTION("collinear points") {
    std::vector<Eigen::Vector2d> x1, x2;
    for (int i = 0; i < 50; ++i) {
      x1.emplace_back(0.01 * i, 0.02 * i);
      x2.emplace_back(0.01 * i + 0.1, 0.02 * i);
    }
    REQUIRE_FALSE(maskslam::homography_dlt(std::span(x1).first(4), std::span(x2).first(4)));
    REQUIRE_FALSE(maskslam::fundamental_8point(x1, x2));
    const auto result = maskslam::reconstruct_two_view(x1, x2, options);
    REQUIRE_FALSE(result.success());
    REQUIRE(result.status == TwoViewStatus::NoModel);
  }
  SECTION("a plane defeats the 8-point algorithm") {
    const Scene scene = make_scene(kMotion, 30, true, 0.0, 0.0, 10);
    REQUIRE_FALSE(maskslam::fundamental_8point(scene.x1, scene.x2));
  }
  SECTION("bad input throws") {
    const std::vector<Eigen::Vector2d> a(10, Eigen::Vector2d::Zero()), b(9, Eigen::Vector2d::Zero());
    REQUIRE_THROWS_AS(maskslam::reconstruct_two_view(a, b, options), maskslam::InputError);
    maskslam::TwoViewOptions no_sigma;
    REQUIRE_THROWS_WITH(maskslam::reconstruct_two_view(a, a, no_sigma), Catch::Contains("sigma = 0"));
  }
}

TEST_CASE("TwoViewOptions::for_camera converts pixels to normalized units", "[two_view]") {
  maskslam::PinholeCamera camera;
  camera.fx = 400;
  camera.fy = 600;
  REQUIRE(maskslam::TwoViewOptions::for_camera(camera, 1.5).sigma == Approx(1.5 / 500.0));
}
