#include <catch2/catch.hpp>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

#include "maskslam/geometry/camera.hpp"

using maskslam::PinholeCamera;

namespace {

// TUM fr1 (freiburg1) calibration: strong radial distortion with all five coefficients.
PinholeCamera tum_fr1() {
  PinholeCamera c;
  c.fx = 517.306408;
  c.fy = 516.469215;
  c.cx = 318.643040;
  c.cy = 255.313989;
  c.k1 = 0.262383;
  c.k2 = -0.953104;
  c.p1 = -0.005358;
  c.p2 = 0.002628;
  c.k3 = 1.163314;
  c.width = 640;
  c.height = 480;
  return c;
}

// EuRoC cam0: barrel distortion, no k3.
PinholeCamera euroc_cam0() {
  PinholeCamera c;
  c.fx = 458.654;
  c.fy = 457.296;
  c.cx = 367.215;
  c.cy = 248.375;
  c.k1 = -0.28340811;
  c.k2 = 0.07395907;
  c.p1 = 0.00019359;
  c.p2 = 1.76187114e-05;
  c.width = 752;
  c.height = 480;
  return c;
}

cv::Mat cv_K(const PinholeCamera& c) { return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1); }
cv::Mat cv_distortion(const PinholeCamera& c) { return (cv::Mat_<double>(1, 5) << c.k1, c.k2, c.p1, c.p2, c.k3); }

// Points whose distorted pixels fall inside the image: the domain where a calibration is valid.
std::vector<Eigen::Vector3d> points_in_view(const PinholeCamera& c, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, c.width), v(0.0, c.height), depth(0.5, 20.0);
  std::vector<Eigen::Vector3d> points;
  while (static_cast<int>(points.size()) < n) {
    // Sample the ideal pinhole pixel, keep it when its distorted pixel is in the image.
    const Eigen::Vector3d p = Eigen::Vector3d((u(rng) - c.cx) / c.fx, (v(rng) - c.cy) / c.fy, 1.0) * depth(rng);
    if (c.in_image(c.project(p))) points.push_back(p);
  }
  return points;
}

}  // namespace

TEST_CASE("PinholeCamera::project matches cv::projectPoints", "[camera]") {
  for (const PinholeCamera& camera : {tum_fr1(), euroc_cam0()}) {
    const std::vector<Eigen::Vector3d> points = points_in_view(camera, 500, 5);
    std::vector<cv::Point3d> object;
    for (const auto& p : points) object.emplace_back(p.x(), p.y(), p.z());
    std::vector<cv::Point2d> image;
    cv::projectPoints(object, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv_K(camera), cv_distortion(camera), image);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector2d uv = camera.project(points[i]);
      REQUIRE(std::abs(uv.x() - image[i].x) < 1e-9);
      REQUIRE(std::abs(uv.y() - image[i].y) < 1e-9);
    }
  }
}

TEST_CASE("PinholeCamera::undistort_pixel matches cv::undistortPoints", "[camera]") {
  for (const PinholeCamera& camera : {tum_fr1(), euroc_cam0()}) {
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> u(0.0, camera.width), v(0.0, camera.height);
    std::vector<cv::Point2d> distorted;
    for (int i = 0; i < 500; ++i) distorted.emplace_back(u(rng), v(rng));
    std::vector<cv::Point2d> ideal;
    // OpenCV's default stops after 5 fixed-point iterations; run it to convergence for a 1e-9 comparison.
    cv::undistortPoints(distorted, ideal, cv_K(camera), cv_distortion(camera), cv::noArray(), cv_K(camera),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 2000, 1e-30));
    for (std::size_t i = 0; i < distorted.size(); ++i) {
      const Eigen::Vector2d uv = camera.undistort_pixel({distorted[i].x, distorted[i].y});
      REQUIRE(std::abs(uv.x() - ideal[i].x) < 1e-9);
      REQUIRE(std::abs(uv.y() - ideal[i].y) < 1e-9);
    }
  }
}

TEST_CASE("PinholeCamera undistortion inverts distortion to 1e-12", "[camera]") {
  for (const PinholeCamera& camera : {tum_fr1(), euroc_cam0()}) {
    for (const Eigen::Vector3d& p : points_in_view(camera, 300, 23)) {
      const Eigen::Vector2d xy = p.hnormalized();
      REQUIRE((camera.undistort_normalized(camera.distort_normalized(xy)) - xy).norm() < 1e-12);
      const Eigen::Vector2d uv = camera.project(p);
      const Eigen::Vector3d bearing = camera.unproject(uv);
      REQUIRE(bearing.norm() == Approx(1.0).margin(1e-15));
      REQUIRE((bearing - p.normalized()).norm() < 1e-12);
      REQUIRE((camera.project(Eigen::Vector3d(bearing * 3.0)) - uv).norm() < 1e-9);
    }
  }
}

TEST_CASE("PinholeCamera without distortion is the plain pinhole", "[camera]") {
  PinholeCamera camera = tum_fr1();
  camera.k1 = camera.k2 = camera.p1 = camera.p2 = camera.k3 = 0;
  REQUIRE_FALSE(camera.has_distortion());
  REQUIRE(tum_fr1().has_distortion());
  const Eigen::Vector3d p(0.4, -0.3, 2.0);
  const Eigen::Vector3d uvw = camera.K() * p;
  REQUIRE((camera.project(p) - uvw.hnormalized()).norm() < 1e-12);
  REQUIRE((camera.undistort_pixel(Eigen::Vector2d(100.25, 30.5)) - Eigen::Vector2d(100.25, 30.5)).norm() == 0.0);
  REQUIRE(camera.K()(0, 2) == camera.cx);
  REQUIRE(camera.K()(1, 1) == camera.fy);
}

TEST_CASE("PinholeCamera::project_jacobian matches central differences", "[camera]") {
  for (const PinholeCamera& camera : {tum_fr1(), euroc_cam0()}) {
    for (const Eigen::Vector3d& p : points_in_view(camera, 100, 31)) {
      const Eigen::Matrix<double, 2, 3> J = camera.project_jacobian(p);
      const double h = 1e-6 * p.z();
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d step = Eigen::Vector3d::Zero();
        step[k] = h;
        const Eigen::Vector2d numeric =
            (camera.project(Eigen::Vector3d(p + step)) - camera.project(Eigen::Vector3d(p - step))) / (2 * h);
        REQUIRE((J.col(k) - numeric).norm() < 1e-5 * (1.0 + numeric.norm()));
      }
    }
  }
}

TEST_CASE("PinholeCamera::project is generic over the scalar", "[camera]") {
  const PinholeCamera camera = tum_fr1();
  const Eigen::Vector3d p(0.3, 0.2, 1.7);
  const Eigen::Matrix<long double, 2, 1> uv_long = camera.project(p.cast<long double>().eval());
  const Eigen::Vector2f uv_float = camera.project(p.cast<float>().eval());
  const Eigen::Vector2d uv = camera.project(p);
  REQUIRE((uv_long.cast<double>() - uv).norm() < 1e-10);
  REQUIRE((uv_float.cast<double>() - uv).norm() < 1e-3);
}

TEST_CASE("PinholeCamera::in_image honours the border", "[camera]") {
  const PinholeCamera camera = tum_fr1();
  REQUIRE(camera.in_image({0.0, 0.0}));
  REQUIRE(camera.in_image({639.9, 479.9}));
  REQUIRE_FALSE(camera.in_image({640.0, 10.0}));
  REQUIRE_FALSE(camera.in_image({10.0, -0.1}));
  REQUIRE_FALSE(camera.in_image({5.0, 100.0}, 8.0));
  REQUIRE(camera.in_image({8.0, 471.9}, 8.0));
  REQUIRE_FALSE(camera.in_image({8.0, 472.0}, 8.0));
}

TEST_CASE("PinholeCamera::validate names the bad value", "[camera]") {
  REQUIRE_NOTHROW(tum_fr1().validate());
  PinholeCamera camera = tum_fr1();
  camera.fx = 0;
  REQUIRE_THROWS_WITH(camera.validate(), Catch::Contains("fx = 0"));
  camera = tum_fr1();
  camera.fy = -3;
  REQUIRE_THROWS_WITH(camera.validate(), Catch::Contains("fy = -3"));
  camera = tum_fr1();
  camera.k2 = std::numeric_limits<double>::quiet_NaN();
  REQUIRE_THROWS_WITH(camera.validate(), Catch::Contains("k2") && Catch::Contains("finite"));
  camera = tum_fr1();
  camera.cx = std::numeric_limits<double>::infinity();
  REQUIRE_THROWS_AS(camera.validate(), maskslam::InputError);
  camera = tum_fr1();
  camera.height = 0;
  REQUIRE_THROWS_WITH(camera.validate(), Catch::Contains("height = 0"));
}

TEST_CASE("intrinsics_warnings flags calibrations that make no sense for the image size", "[camera]") {
  // TUM fr1 at 640x480 (62 degrees across) and a 1280x720 camera with fx 900 (71 degrees) are plausible.
  CHECK(maskslam::intrinsics_warnings(tum_fr1()).empty());
  PinholeCamera pool;
  pool.fx = pool.fy = 900;
  pool.cx = 640;
  pool.cy = 360;
  pool.width = 1280;
  pool.height = 720;
  CHECK(maskslam::intrinsics_warnings(pool).empty());

  // fx 12572 for 1280 pixels is 5.8 degrees across: a focal length for another resolution or unit.
  PinholeCamera narrow = pool;
  narrow.fx = narrow.fy = 12572;
  std::vector<std::string> warnings = maskslam::intrinsics_warnings(narrow);
  REQUIRE(warnings.size() == 1);
  CHECK_THAT(warnings[0], Catch::Contains("fx = 12572") && Catch::Contains("field of view of 5.82846 degrees") &&
                              Catch::Contains("(fx 55.9927-7315.23)"));
  for (const double fx : {1e-300, 1e300}) {
    PinholeCamera absurd = pool;
    absurd.fx = absurd.fy = fx;
    warnings = maskslam::intrinsics_warnings(absurd);
    REQUIRE(warnings.size() == 1);
    CHECK_THAT(warnings[0], Catch::Contains(fx < 1 ? "view of 180 degrees" : "view of 7.33386e-296 degrees"));
  }
  // Near the plausible range's ends: fx 57 and 7300 for 1280 pixels (169.8 and 10.02 degrees) pass, 55 and
  // 7400 (170.2 and 9.89 degrees) do not.
  for (const double fx : {57.0, 7300.0}) {
    narrow.fx = narrow.fy = fx;
    CHECK(maskslam::intrinsics_warnings(narrow).empty());
  }
  for (const double fx : {55.0, 7400.0}) {
    narrow.fx = narrow.fy = fx;
    CHECK(maskslam::intrinsics_warnings(narrow).size() == 1);
  }

  PinholeCamera stretched = pool;
  stretched.fy = 400;  // fx / fy = 2.25
  warnings = maskslam::intrinsics_warnings(stretched);
  REQUIRE(warnings.size() == 1);
  CHECK_THAT(warnings[0], Catch::Contains("fx / fy = 2.25"));
  stretched.fy = 460;  // 1.96: plausible
  CHECK(maskslam::intrinsics_warnings(stretched).empty());

  // A principal point past the image's edge, as a calibration of a larger image gives; the edge itself passes.
  PinholeCamera off_centre = pool;
  off_centre.cx = 1280.5;
  off_centre.cy = 720;
  warnings = maskslam::intrinsics_warnings(off_centre);
  REQUIRE(warnings.size() == 1);
  CHECK_THAT(warnings[0], Catch::Contains("(1280.5, 720) lies outside the 1280x720 image"));
  off_centre.cx = 1280;
  CHECK(maskslam::intrinsics_warnings(off_centre).empty());
  off_centre.cy = -0.5;
  CHECK(maskslam::intrinsics_warnings(off_centre).size() == 1);

  // Every problem at once is one sentence each; an invalid camera is an error, not a warning.
  PinholeCamera everything = pool;
  everything.fx = 1e6;
  everything.cx = -10;
  CHECK(maskslam::intrinsics_warnings(everything).size() == 3);
  everything.fx = 0;
  CHECK_THROWS_AS(maskslam::intrinsics_warnings(everything), maskslam::InputError);
}
