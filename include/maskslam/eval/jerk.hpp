#pragma once

// Trajectory jerk, the third time derivative of the camera centre (m/s^3), as the underwater seed
// measures smoothness (its eq. 21-23): at each keyframe k with two neighbours on either side,
//   r'''(t_k) = (-1/2 r(t_{k-2}) + r(t_{k-1}) - r(t_{k+1}) + 1/2 r(t_{k+2})) / h_t^3,
// and the reported figure is the mean of the norms |r'''(t_k)|.
//
// Keyframe timestamps are not evenly spaced, so h_t has to be chosen. JerkStencil::kEquation23 takes h_t
// as the mean spacing of the five-point window, (t_{k+2} - t_{k-2}) / 4, i.e. eq. 23 as the seed applies
// it. JerkStencil::kInterpolating differentiates instead the quartic through the five samples at their
// true times (Newton divided differences); on uniform spacing the two agree exactly, and on any spacing
// the interpolating form is exact for polynomials up to degree 4.

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <string>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/trajectory.hpp"

namespace maskslam {

/// How compute_jerk treats uneven keyframe spacing; see the comment at the top of eval/jerk.hpp.
enum class JerkStencil { kEquation23, kInterpolating };

/// Jerk along a keyframe trajectory.
struct JerkResult {
  double mean_norm = 0.0;             ///< mean of |jerk| over the evaluated keyframes, m/s^3
  std::vector<double> timestamps;     ///< the keyframes where jerk was evaluated (all but two at each end)
  std::vector<Eigen::Vector3d> jerk;  ///< r'''(t) in world axes, m/s^3
};

namespace detail {

// Third derivative at window[2]'s time of the quartic through five (time, position) samples.
inline Eigen::Vector3d interpolating_third_derivative(const std::array<double, 5>& times,
                                                      const std::array<Eigen::Vector3d, 5>& positions) {
  // Times relative to the centre keep the divided differences well conditioned.
  std::array<double, 5> x{};
  for (std::size_t k = 0; k < 5; ++k) x[k] = times[k] - times[2];
  std::array<Eigen::Vector3d, 5> table = positions;
  for (std::size_t order = 1; order < 5; ++order) {
    for (std::size_t k = 4; k >= order; --k) table[k] = (table[k] - table[k - 1]) / (x[k] - x[k - order]);
  }
  // p(t) = ... + f[x0..x3] prod_{m<3}(t - x_m) + f[x0..x4] prod_{m<4}(t - x_m); at t = 0 the third
  // derivative of the last product is 24 t - 6 (x0 + x1 + x2 + x3) = -6 (x0 + x1 + x2 + x3).
  return 6.0 * table[3] - 6.0 * (x[0] + x[1] + x[2] + x[3]) * table[4];
}

}  // namespace detail

/// Jerk of the camera centres of `keyframes` (T_world_camera, timestamps in seconds). Throws InputError
/// when there are fewer than 5 poses or the timestamps are not finite and strictly increasing.
inline JerkResult compute_jerk(const Trajectory& keyframes, JerkStencil stencil = JerkStencil::kEquation23) {
  if (keyframes.size() < 5) {
    throw InputError("jerk: needs at least 5 keyframes, got " + std::to_string(keyframes.size()));
  }
  for (std::size_t k = 0; k < keyframes.size(); ++k) {
    const double t = keyframes[k].timestamp;
    if (!std::isfinite(t) || (k > 0 && !(t > keyframes[k - 1].timestamp))) {
      std::ostringstream message;
      message.precision(17);
      message << "jerk: keyframe #" << k << " has timestamp " << t
              << (std::isfinite(t) ? ", not after the previous one" : ", not finite");
      throw InputError(message.str());
    }
  }

  JerkResult result;
  double norm_sum = 0.0;
  for (std::size_t k = 2; k + 2 < keyframes.size(); ++k) {
    std::array<double, 5> times{};
    std::array<Eigen::Vector3d, 5> positions;
    for (std::size_t m = 0; m < 5; ++m) {
      times[m] = keyframes[k - 2 + m].timestamp;
      positions[m] = keyframes[k - 2 + m].T_world_camera.translation();
    }
    Eigen::Vector3d jerk;
    if (stencil == JerkStencil::kEquation23) {
      const double h = (times[4] - times[0]) / 4.0;
      jerk = (-0.5 * positions[0] + positions[1] - positions[3] + 0.5 * positions[4]) / (h * h * h);
    } else {
      jerk = detail::interpolating_third_derivative(times, positions);
    }
    result.timestamps.push_back(times[2]);
    result.jerk.push_back(jerk);
    norm_sum += jerk.norm();
  }
  result.mean_norm = norm_sum / static_cast<double>(result.jerk.size());
  return result;
}

}  // namespace maskslam
