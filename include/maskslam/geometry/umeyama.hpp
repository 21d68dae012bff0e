#pragma once

// Least-squares alignment of two corresponding point sets, after S. Umeyama, "Least-squares estimation of
// transformation parameters between two point patterns", IEEE PAMI 13(4), 1991. Given source points x_i
// and target points y_i it finds the (s, R, t) minimising sum_i |y_i - (s R x_i + t)|^2:
//   mu_x, mu_y        the centroids,
//   sigma_x^2         = 1/n sum |x_i - mu_x|^2,
//   Sigma = U D V^T   = 1/n sum (y_i - mu_y)(x_i - mu_x)^T,
//   S                 = diag(1, 1, det(U) det(V)),   so that R is a rotation, never a reflection,
//   R = U S V^T,  s = tr(D S) / sigma_x^2  (s = 1 for a rigid fit),  t = mu_y - s R mu_x.

#include <Eigen/Core>

#include "maskslam/error.hpp"
#include "maskslam/geometry/sim3.hpp"

namespace maskslam {

/// Which transform group an alignment searches.
enum class AlignmentModel {
  kSE3,  ///< rotation + translation (stereo, RGB-D, or a known metric scale)
  kSim3  ///< rotation + translation + scale (monocular)
};

/// The similarity x -> s R x + t that maps `source` onto `target` (columns correspond) in the least-squares
/// sense; its scale is exactly 1 for AlignmentModel::kSE3.
/// Throws InputError when the column counts differ, there are fewer than 3 points, a value is not
/// finite, or (for Sim3) the source points all coincide so that no scale is defined.
Sim3d umeyama_alignment(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, AlignmentModel model);

}  // namespace maskslam
