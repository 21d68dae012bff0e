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
#include <Eigen/SVD>
#include <sstream>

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
inline Sim3d umeyama_alignment(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, AlignmentModel model) {
  if (source.cols() != target.cols()) {
    std::ostringstream message;
    message << "umeyama_alignment: " << source.cols() << " source points but " << target.cols() << " target points";
    throw InputError(message.str());
  }
  if (source.cols() < 3) {
    throw InputError("umeyama_alignment: needs at least 3 point pairs, got " + std::to_string(source.cols()));
  }
  if (!source.allFinite() || !target.allFinite()) {
    throw InputError("umeyama_alignment: a point coordinate is not finite");
  }
  const double n = static_cast<double>(source.cols());
  const Eigen::Vector3d mu_source = source.rowwise().mean();
  const Eigen::Vector3d mu_target = target.rowwise().mean();
  const Eigen::Matrix3Xd source_centred = source.colwise() - mu_source;
  const Eigen::Matrix3Xd target_centred = target.colwise() - mu_target;
  const double source_variance = source_centred.squaredNorm() / n;
  if (model == AlignmentModel::kSim3 && !(source_variance > 0.0)) {
    throw InputError("umeyama_alignment: the source points all coincide, so the Sim3 scale is undefined");
  }

  const Eigen::Matrix3d covariance = target_centred * source_centred.transpose() / n;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d s_diagonal = Eigen::Vector3d::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s_diagonal.z() = -1.0;

  const Eigen::Matrix3d R = svd.matrixU() * s_diagonal.asDiagonal() * svd.matrixV().transpose();
  const double scale = model == AlignmentModel::kSim3 ? svd.singularValues().dot(s_diagonal) / source_variance : 1.0;
  return Sim3d(R, mu_target - scale * (R * mu_source), scale);
}

}  // namespace maskslam
