#include "maskslam/geometry/umeyama.hpp"

#include <Eigen/SVD>
#include <sstream>

namespace maskslam {

Sim3d umeyama_alignment(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, AlignmentModel model) {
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
