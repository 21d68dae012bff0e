#pragma once

// The geometry tests' synthetic cameras: poses from small rotation and translation vectors, the angle
// between two poses, the focal length of their pinhole views.

#include <cmath>
#include <numbers>

#include "maskslam/geometry/se3.hpp"

namespace maskslam::test_support {

inline constexpr double kFocal = 500.0;

inline SE3d pose(double rx, double ry, double rz, double tx, double ty, double tz) {
  SE3d::Tangent xi;
  xi << tx, ty, tz, rx, ry, rz;
  return SE3d::exp(xi);
}

inline double rotation_error_deg(const SE3d& a, const SE3d& b) {
  return (a.inverse() * b).angle() * 180.0 / std::numbers::pi;
}

}  // namespace maskslam::test_support
