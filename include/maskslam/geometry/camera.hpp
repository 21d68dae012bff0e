#pragma once

// Pinhole camera with OpenCV's radial-tangential ("plumb bob") distortion. Coordinates:
// - p_camera: metres in the camera frame, z forward, x right, y down;
// - normalized (x, y) = (X / Z, Y / Z), ideal (undistorted) or distorted;
// - pixel (u, v) = (fx x_d + cx, fy y_d + cy), pixel centres at integers, as in OpenCV.
// The distortion of an ideal normalized point (x, y), r^2 = x^2 + y^2, is
//   x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
//   y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y
// exactly as cv::projectPoints applies it, so an OpenCV calibration is used unchanged.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <sstream>
#include <numbers>
#include <string>
#include <vector>

#include "maskslam/error.hpp"

namespace maskslam {

/// Pinhole camera with OpenCV's radial-tangential distortion (k1 k2 p1 p2 k3). Pixels, metres.
struct PinholeCamera {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  int width = 0, height = 0;

  /// Newton iterations of undistort_normalized stop once the residual is below this (normalized units).
  static constexpr double kUndistortTolerance = 1e-14;
  static constexpr int kUndistortMaxIterations = 30;

  /// Every parameter equal (a map file is refused for any other camera).
  bool operator==(const PinholeCamera&) const = default;

  /// Throws InputError naming the first bad value: fx, fy must be positive, every parameter finite,
  /// width and height positive.
  void validate() const {
    const auto fail = [](const char* name, double value, const char* requirement) {
      std::ostringstream message;
      message << "PinholeCamera: " << name << " = " << value << " must be " << requirement;
      throw InputError(message.str());
    };
    const struct {
      const char* name;
      double value;
    } parameters[] = {{"fx", fx}, {"fy", fy}, {"cx", cx}, {"cy", cy}, {"k1", k1},
                      {"k2", k2}, {"p1", p1}, {"p2", p2}, {"k3", k3}};
    for (const auto& parameter : parameters) {
      if (!std::isfinite(parameter.value)) fail(parameter.name, parameter.value, "finite");
    }
    if (!(fx > 0)) fail("fx", fx, "positive");
    if (!(fy > 0)) fail("fy", fy, "positive");
    if (width <= 0) fail("width", width, "positive");
    if (height <= 0) fail("height", height, "positive");
  }

  /// True when any distortion coefficient is non-zero.
  bool has_distortion() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }

  /// Applies the distortion to an ideal normalized point.
  template <class T>
  Eigen::Matrix<T, 2, 1> distort_normalized(const Eigen::Matrix<T, 2, 1>& xy) const {
    const T x = xy.x();
    const T y = xy.y();
    const T r2 = x * x + y * y;
    const T radial = T(1) + r2 * (T(k1) + r2 * (T(k2) + r2 * T(k3)));
    return {x * radial + T(2 * p1) * x * y + T(p2) * (r2 + T(2) * x * x),
            y * radial + T(p1) * (r2 + T(2) * y * y) + T(2 * p2) * x * y};
  }

  /// d distort_normalized / d xy at an ideal normalized point.
  Eigen::Matrix2d distort_jacobian(const Eigen::Vector2d& xy) const {
    const double x = xy.x();
    const double y = xy.y();
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double d_radial = k1 + r2 * (2 * k2 + 3 * k3 * r2);
    Eigen::Matrix2d J;
    J(0, 0) = radial + 2 * x * x * d_radial + 2 * p1 * y + 6 * p2 * x;
    J(0, 1) = 2 * x * y * d_radial + 2 * p1 * x + 2 * p2 * y;
    J(1, 0) = 2 * x * y * d_radial + 2 * p1 * x + 2 * p2 * y;
    J(1, 1) = radial + 2 * y * y * d_radial + 6 * p1 * y + 2 * p2 * x;
    return J;
  }

  /// Distorted pixel of a camera-frame point; the caller checks z > 0.
  template <class T>
  Eigen::Matrix<T, 2, 1> project(const Eigen::Matrix<T, 3, 1>& p_camera) const {
    const Eigen::Matrix<T, 2, 1> xy(p_camera.x() / p_camera.z(), p_camera.y() / p_camera.z());
    const Eigen::Matrix<T, 2, 1> xy_d = distort_normalized(xy);
    return {T(fx) * xy_d.x() + T(cx), T(fy) * xy_d.y() + T(cy)};
  }

  /// Inverse of distort_normalized by Newton's method, converged to ~1e-14 wherever the distortion is
  /// invertible (inside the calibrated field of view). Where it is not, the best iterate is returned.
  Eigen::Vector2d undistort_normalized(const Eigen::Vector2d& xy_distorted) const {
    if (!has_distortion()) return xy_distorted;
    Eigen::Vector2d xy = xy_distorted;
    Eigen::Vector2d best = xy;
    double best_error = (distort_normalized(xy) - xy_distorted).norm();
    for (int iteration = 0; iteration < kUndistortMaxIterations && best_error > kUndistortTolerance; ++iteration) {
      const Eigen::Vector2d residual = distort_normalized(xy) - xy_distorted;
      const Eigen::Matrix2d J = distort_jacobian(xy);
      const double det = J.determinant();
      if (!(std::abs(det) > 1e-12)) break;
      xy -= J.inverse() * residual;
      if (!xy.allFinite()) break;
      const double error = (distort_normalized(xy) - xy_distorted).norm();
      if (error < best_error) {
        best_error = error;
        best = xy;
      }
    }
    return best;
  }

  /// Ideal (undistorted) normalized coordinates (X/Z, Y/Z) of a distorted pixel.
  Eigen::Vector2d normalize_pixel(const Eigen::Vector2d& uv) const {
    return undistort_normalized(Eigen::Vector2d((uv.x() - cx) / fx, (uv.y() - cy) / fy));
  }

  /// Distorted pixel -> the pixel an ideal pinhole camera with the same K would see.
  Eigen::Vector2d undistort_pixel(const Eigen::Vector2d& uv) const {
    const Eigen::Vector2d xy = normalize_pixel(uv);
    return {fx * xy.x() + cx, fy * xy.y() + cy};
  }

  /// Unit-norm bearing in the camera frame of a distorted pixel.
  Eigen::Vector3d unproject(const Eigen::Vector2d& uv) const { return normalize_pixel(uv).homogeneous().normalized(); }

  /// d project / d p_camera (2x3), analytic, distortion included; the caller checks z > 0.
  Eigen::Matrix<double, 2, 3> project_jacobian(const Eigen::Vector3d& p_camera) const {
    const double inv_z = 1.0 / p_camera.z();
    const Eigen::Vector2d xy(p_camera.x() * inv_z, p_camera.y() * inv_z);
    Eigen::Matrix<double, 2, 3> d_xy;
    d_xy << inv_z, 0, -xy.x() * inv_z, 0, inv_z, -xy.y() * inv_z;
    Eigen::Matrix<double, 2, 3> J = distort_jacobian(xy) * d_xy;
    J.row(0) *= fx;
    J.row(1) *= fy;
    return J;
  }

  /// The 3x3 intrinsic matrix [fx 0 cx; 0 fy cy; 0 0 1].
  Eigen::Matrix3d K() const {
    Eigen::Matrix3d k;
    k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
    return k;
  }

  /// True when border <= u < width - border and border <= v < height - border.
  bool in_image(const Eigen::Vector2d& uv, double border = 0) const {
    return uv.x() >= border && uv.y() >= border && uv.x() < width - border && uv.y() < height - border;
  }
};

/// Plausible horizontal fields of view (degrees) and fx / fy ratios. A calibration outside them is legal
/// but almost surely a mistake (a focal length in the wrong unit, for the wrong resolution, swapped axes).
inline constexpr double kMinPlausibleFovDegrees = 10.0;
inline constexpr double kMaxPlausibleFovDegrees = 170.0;
inline constexpr double kMinPlausibleAspect = 0.5;
inline constexpr double kMaxPlausibleAspect = 2.0;

/// What makes no sense in a valid camera (PinholeCamera::validate passes) for its image size, one sentence
/// per problem: a horizontal field of view 2 atan(width / (2 fx)) outside [kMinPlausibleFovDegrees,
/// kMaxPlausibleFovDegrees], fx / fy outside [kMinPlausibleAspect, kMaxPlausibleAspect], a principal point
/// outside [0, width] x [0, height]. Empty for a plausible camera. Throws what validate() throws.
inline std::vector<std::string> intrinsics_warnings(const PinholeCamera& camera) {
  camera.validate();
  std::vector<std::string> warnings;
  const auto say = [&](auto... parts) {
    std::ostringstream message;
    message.precision(6);
    (message << ... << parts);
    warnings.push_back(message.str());
  };
  const double degrees = 180.0 / std::numbers::pi;
  const double fov = 2.0 * std::atan(camera.width / (2.0 * camera.fx)) * degrees;
  if (!(fov >= kMinPlausibleFovDegrees && fov <= kMaxPlausibleFovDegrees)) {
    const double fx_low = camera.width / (2.0 * std::tan(kMaxPlausibleFovDegrees / 2.0 / degrees));
    const double fx_high = camera.width / (2.0 * std::tan(kMinPlausibleFovDegrees / 2.0 / degrees));
    say("fx = ", camera.fx, " gives a horizontal field of view of ", fov, " degrees for an image ", camera.width,
        " pixels wide; plausible is ", kMinPlausibleFovDegrees, "-", kMaxPlausibleFovDegrees, " degrees (fx ",
        fx_low, "-", fx_high, "): is fx in pixels of this resolution?");
  }
  const double aspect = camera.fx / camera.fy;
  if (!(aspect >= kMinPlausibleAspect && aspect <= kMaxPlausibleAspect)) {
    say("fx / fy = ", aspect, " (fx = ", camera.fx, ", fy = ", camera.fy, "); plausible is ", kMinPlausibleAspect,
        "-", kMaxPlausibleAspect, " (pixels are nearly square)");
  }
  if (!(camera.cx >= 0 && camera.cx <= camera.width && camera.cy >= 0 && camera.cy <= camera.height)) {
    say("the principal point (", camera.cx, ", ", camera.cy, ") lies outside the ", camera.width, "x", camera.height,
        " image");
  }
  return warnings;
}

}  // namespace maskslam
