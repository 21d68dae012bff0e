#include "maskslam/geometry/two_view.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <sstream>

namespace maskslam {

const char* to_string(TwoViewStatus status) {
  switch (status) {
    case TwoViewStatus::Ok: return "ok";
    case TwoViewStatus::TooFewMatches: return "too few matches";
    case TwoViewStatus::NoModel: return "no homography or fundamental matrix fits the matches";
    case TwoViewStatus::NoMotion: return "the camera does not move (most matches stayed in place): no parallax";
    case TwoViewStatus::TooFewInliers:
      return "too few matches agree with one motion (neither a homography nor a fundamental matrix has enough "
             "inliers)";
    case TwoViewStatus::Rotation: return "the camera only rotates: no parallax to triangulate from";
    case TwoViewStatus::TooFewTriangulated: return "too few points triangulate in front of both cameras";
    case TwoViewStatus::AmbiguousMotion: return "several motions explain the matches equally well";
    case TwoViewStatus::LowParallax: return "too little parallax";
  }
  return "unknown";
}

namespace detail {

std::optional<Eigen::Matrix3d> hartley_normalization(std::span<const Eigen::Vector2d> x,
                                                     std::span<const int> indices) {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (int i : indices) centroid += x[static_cast<std::size_t>(i)];
  centroid /= double(indices.size());
  double mean_distance = 0.0;
  for (int i : indices) mean_distance += (x[static_cast<std::size_t>(i)] - centroid).norm();
  mean_distance /= double(indices.size());
  if (!(mean_distance > 0) || !std::isfinite(mean_distance)) return std::nullopt;
  const double s = std::sqrt(2.0) / mean_distance;
  Eigen::Matrix3d T;
  T << s, 0, -s * centroid.x(), 0, s, -s * centroid.y(), 0, 0, 1;
  return T;
}

std::optional<Eigen::Matrix3d> dlt_null_vector(Eigen::Matrix<double, Eigen::Dynamic, 9>& A) {
  if (A.rows() < 9) {
    // A zero row leaves the null space unchanged and makes V square for the SVD.
    const Eigen::Index rows = A.rows();
    A.conservativeResize(9, Eigen::NoChange);
    A.bottomRows(9 - rows).setZero();
  }
  const Eigen::JacobiSVD<Eigen::Matrix<double, Eigen::Dynamic, 9>> svd(A, Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  if (!(sv[7] > 1e-10 * sv[0])) return std::nullopt;
  const Eigen::Matrix<double, 9, 1> v = svd.matrixV().col(8);
  Eigen::Matrix3d M;
  M << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
  return M;
}

std::optional<Eigen::Matrix3d> fundamental_dlt(std::span<const Eigen::Vector2d> x1,
                                               std::span<const Eigen::Vector2d> x2,
                                               std::span<const int> indices) {
  if (indices.size() < 8) return std::nullopt;
  const auto T1 = hartley_normalization(x1, indices);
  const auto T2 = hartley_normalization(x2, indices);
  if (!T1 || !T2) return std::nullopt;
  Eigen::Matrix<double, Eigen::Dynamic, 9> A(static_cast<Eigen::Index>(indices.size()), 9);
  for (std::size_t r = 0; r < indices.size(); ++r) {
    const auto i = static_cast<std::size_t>(indices[r]);
    const Eigen::Vector3d a = *T1 * x1[i].homogeneous();
    const Eigen::Vector3d b = *T2 * x2[i].homogeneous();
    A.row(static_cast<Eigen::Index>(r)) << b.x() * a.x(), b.x() * a.y(), b.x(), b.y() * a.x(), b.y() * a.y(), b.y(),
        a.x(), a.y(), 1.0;
  }
  const auto Fn = dlt_null_vector(A);
  if (!Fn) return std::nullopt;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(*Fn, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d sv = svd.singularValues();
  sv[2] = 0.0;
  const Eigen::Matrix3d F = T2->transpose() * svd.matrixU() * sv.asDiagonal() * svd.matrixV().transpose() * *T1;
  return F / F.norm();
}

std::optional<Eigen::Matrix3d> homography_dlt(std::span<const Eigen::Vector2d> x1,
                                              std::span<const Eigen::Vector2d> x2,
                                              std::span<const int> indices) {
  if (indices.size() < 4) return std::nullopt;
  const auto T1 = hartley_normalization(x1, indices);
  const auto T2 = hartley_normalization(x2, indices);
  if (!T1 || !T2) return std::nullopt;
  Eigen::Matrix<double, Eigen::Dynamic, 9> A(2 * static_cast<Eigen::Index>(indices.size()), 9);
  for (std::size_t r = 0; r < indices.size(); ++r) {
    const auto i = static_cast<std::size_t>(indices[r]);
    const Eigen::Vector3d a = *T1 * x1[i].homogeneous();
    const Eigen::Vector3d b = *T2 * x2[i].homogeneous();
    const auto row = static_cast<Eigen::Index>(2 * r);
    A.row(row) << 0, 0, 0, -a.x(), -a.y(), -1, b.y() * a.x(), b.y() * a.y(), b.y();
    A.row(row + 1) << a.x(), a.y(), 1, 0, 0, 0, -b.x() * a.x(), -b.x() * a.y(), -b.x();
  }
  const auto Hn = dlt_null_vector(A);
  if (!Hn) return std::nullopt;
  const Eigen::Matrix3d H = T2->inverse() * *Hn * *T1;
  return H / H.norm();
}

std::vector<int> all_indices(std::size_t n) {
  std::vector<int> indices(n);
  std::iota(indices.begin(), indices.end(), 0);
  return indices;
}

void require_same_size(std::span<const Eigen::Vector2d> x1, std::span<const Eigen::Vector2d> x2) {
  if (x1.size() != x2.size()) {
    std::ostringstream message;
    message << "two-view: " << x1.size() << " points in view 1 but " << x2.size() << " in view 2";
    throw InputError(message.str());
  }
}

// The RANSAC problems: a solver (any number of matches at or above the minimum) and a score.
template <auto Solve, auto Score, int kSampleSize>
struct TwoViewEstimator {
  using Model = Eigen::Matrix3d;
  std::span<const Eigen::Vector2d> x1, x2;
  double sigma;
  int sample_size() const { return kSampleSize; }
  int num_data() const { return static_cast<int>(x1.size()); }
  void minimal_solve(const std::vector<int>& sample, std::vector<Model>& models) const {
    if (const auto model = Solve(x1, x2, sample)) models.push_back(*model);
  }
  double score(const Model& model, std::vector<char>& inliers) const { return Score(model, x1, x2, sigma, inliers); }
};

// RANSAC, then refits on the inliers as long as that raises the score.
template <class Estimator>
RansacResult<Eigen::Matrix3d> ransac_and_refit(const Estimator& estimator, const RansacOptions& options) {
  RansacResult<Eigen::Matrix3d> result = ransac(estimator, options);
  constexpr int kRefits = 3;
  std::vector<char> inliers;
  std::vector<int> indices;
  for (int round = 0; result.success && round < kRefits; ++round) {
    indices.clear();
    for (std::size_t i = 0; i < result.inliers.size(); ++i) {
      if (result.inliers[i]) indices.push_back(static_cast<int>(i));
    }
    std::vector<Eigen::Matrix3d> refit;
    estimator.minimal_solve(indices, refit);
    if (refit.empty()) break;
    const double score = estimator.score(refit.front(), inliers);
    if (!(score > result.score)) break;
    result.model = refit.front();
    result.score = score;
    result.inliers = inliers;
    result.num_inliers = static_cast<int>(std::count(inliers.begin(), inliers.end(), char(1)));
  }
  return result;
}

MotionCheck check_motion(const SE3d& T_camera2_camera1, std::span<const Eigen::Vector2d> x1,
                         std::span<const Eigen::Vector2d> x2, const std::vector<char>& inliers, double sigma) {
  MotionCheck check;
  check.points.assign(x1.size(), Eigen::Vector3d::Zero());
  check.triangulated.assign(x1.size(), 0);
  const double max_error_sq = 4.0 * sigma * sigma;
  const SE3d identity;
  std::vector<double> cosines;
  for (std::size_t i = 0; i < x1.size(); ++i) {
    if (!inliers[i]) continue;
    const auto p = triangulate(identity, x1[i].homogeneous(), T_camera2_camera1, x2[i].homogeneous());
    if (!p) continue;
    const double cosine = parallax_cosine(*p, identity, T_camera2_camera1);
    const bool enough_parallax = cosine < kMinParallaxCosine;
    if (enough_parallax && (!(p->z() > 0) || !(depth_in(T_camera2_camera1, *p) > 0))) continue;
    // reprojection_error_sq is infinite behind a camera, which only low-parallax points can be here.
    const Eigen::Vector3d p2 = T_camera2_camera1 * *p;
    if ((p->hnormalized() - x1[i]).squaredNorm() > max_error_sq) continue;
    if ((p2.hnormalized() - x2[i]).squaredNorm() > max_error_sq) continue;
    cosines.push_back(cosine);
    ++check.num_good;
    if (enough_parallax) {
      check.points[i] = *p;
      check.triangulated[i] = 1;
    }
  }
  if (!cosines.empty()) {
    std::sort(cosines.begin(), cosines.end());
    const std::size_t k = std::min<std::size_t>(50, cosines.size() - 1);
    check.parallax_deg = std::acos(std::clamp(cosines[k], -1.0, 1.0)) * 180.0 / std::numbers::pi;
  }
  return check;
}

RotationFit fit_rotation(std::span<const Eigen::Vector2d> x1, std::span<const Eigen::Vector2d> x2,
                         const std::vector<char>& selected, double sigma) {
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  int n = 0;
  for (std::size_t i = 0; i < x1.size(); ++i) {
    if (!selected[i]) continue;
    covariance += x2[i].homogeneous().normalized() * x1[i].homogeneous().normalized().transpose();
    ++n;
  }
  if (n == 0) return {};
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d R = svd.matrixU() * D * svd.matrixV().transpose();
  const double bound_sq = kChiSquare2Dof * sigma * sigma;
  int explained = 0;
  for (std::size_t i = 0; i < x1.size(); ++i) {
    if (!selected[i]) continue;
    const Eigen::Vector3d forward = R * x1[i].homogeneous();
    const Eigen::Vector3d backward = R.transpose() * x2[i].homogeneous();
    if (!(forward.z() > 0) || !(backward.z() > 0)) continue;
    explained += (forward.hnormalized() - x2[i]).squaredNorm() <= bound_sq &&
                 (backward.hnormalized() - x1[i]).squaredNorm() <= bound_sq;
  }
  return {double(explained) / double(n), Eigen::AngleAxisd(R).angle()};
}

}  // namespace detail

std::optional<Eigen::Matrix3d> fundamental_8point(std::span<const Eigen::Vector2d> x1,
                                                  std::span<const Eigen::Vector2d> x2) {
  detail::require_same_size(x1, x2);
  return detail::fundamental_dlt(x1, x2, detail::all_indices(x1.size()));
}

Eigen::Matrix3d project_to_essential(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return svd.matrixU() * Eigen::Vector3d(1, 1, 0).asDiagonal() * svd.matrixV().transpose();
}

std::optional<Eigen::Matrix3d> essential_8point(std::span<const Eigen::Vector2d> x1,
                                                std::span<const Eigen::Vector2d> x2) {
  const auto F = fundamental_8point(x1, x2);
  if (!F) return std::nullopt;
  return project_to_essential(*F);
}

std::optional<Eigen::Matrix3d> homography_dlt(std::span<const Eigen::Vector2d> x1,
                                              std::span<const Eigen::Vector2d> x2) {
  detail::require_same_size(x1, x2);
  return detail::homography_dlt(x1, x2, detail::all_indices(x1.size()));
}

double fundamental_score(const Eigen::Matrix3d& F, std::span<const Eigen::Vector2d> x1,
                         std::span<const Eigen::Vector2d> x2, double sigma, std::vector<char>& inliers) {
  const double inv_sigma_sq = 1.0 / (sigma * sigma);
  inliers.assign(x1.size(), 0);
  double score = 0.0;
  for (std::size_t i = 0; i < x1.size(); ++i) {
    const Eigen::Vector3d a = x1[i].homogeneous();
    const Eigen::Vector3d b = x2[i].homogeneous();
    const Eigen::Vector3d line2 = F * a;
    const Eigen::Vector3d line1 = F.transpose() * b;
    const double residual = b.dot(line2);
    const double chi2 = residual * residual / line2.head<2>().squaredNorm() * inv_sigma_sq;
    const double chi1 = residual * residual / line1.head<2>().squaredNorm() * inv_sigma_sq;
    if (!(chi2 <= kChiSquare1Dof) || !(chi1 <= kChiSquare1Dof)) continue;
    score += (kChiSquare2Dof - chi2) + (kChiSquare2Dof - chi1);
    inliers[i] = 1;
  }
  return score;
}

double homography_score(const Eigen::Matrix3d& H, std::span<const Eigen::Vector2d> x1,
                        std::span<const Eigen::Vector2d> x2, double sigma, std::vector<char>& inliers) {
  inliers.assign(x1.size(), 0);
  Eigen::Matrix3d H_inv;
  bool invertible = false;
  H.computeInverseWithCheck(H_inv, invertible, 1e-12 * H.norm());
  if (!invertible) return 0.0;
  const double inv_sigma_sq = 1.0 / (sigma * sigma);
  double score = 0.0;
  for (std::size_t i = 0; i < x1.size(); ++i) {
    const Eigen::Vector3d b = H * x1[i].homogeneous();
    const Eigen::Vector3d a = H_inv * x2[i].homogeneous();
    const double chi2 = (b.hnormalized() - x2[i]).squaredNorm() * inv_sigma_sq;
    const double chi1 = (a.hnormalized() - x1[i]).squaredNorm() * inv_sigma_sq;
    if (!(chi2 <= kChiSquare2Dof) || !(chi1 <= kChiSquare2Dof)) continue;
    score += (kChiSquare2Dof - chi2) + (kChiSquare2Dof - chi1);
    inliers[i] = 1;
  }
  return score;
}

RansacResult<Eigen::Matrix3d> fundamental_ransac(std::span<const Eigen::Vector2d> x1,
                                                 std::span<const Eigen::Vector2d> x2, double sigma,
                                                 const RansacOptions& options) {
  detail::require_same_size(x1, x2);
  using Estimator = detail::TwoViewEstimator<detail::fundamental_dlt, fundamental_score, 8>;
  return detail::ransac_and_refit(Estimator{x1, x2, sigma}, options);
}

RansacResult<Eigen::Matrix3d> homography_ransac(std::span<const Eigen::Vector2d> x1,
                                                std::span<const Eigen::Vector2d> x2, double sigma,
                                                const RansacOptions& options) {
  detail::require_same_size(x1, x2);
  using Estimator = detail::TwoViewEstimator<detail::homography_dlt, homography_score, 4>;
  return detail::ransac_and_refit(Estimator{x1, x2, sigma}, options);
}

std::array<SE3d, 4> decompose_essential(const Eigen::Matrix3d& E) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  Eigen::Matrix3d V = svd.matrixV();
  // E is defined up to sign, so flipping U or V keeps it an SVD of +-E with proper rotations.
  if (U.determinant() < 0) U = -U;
  if (V.determinant() < 0) V = -V;
  Eigen::Matrix3d W;
  W << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Eigen::Matrix3d R1 = U * W * V.transpose();
  const Eigen::Matrix3d R2 = U * W.transpose() * V.transpose();
  const Eigen::Vector3d t = U.col(2);
  return {SE3d(R1, t), SE3d(R1, Eigen::Vector3d(-t)), SE3d(R2, t), SE3d(R2, Eigen::Vector3d(-t))};
}

std::vector<HomographyMotion> decompose_homography(const Eigen::Matrix3d& H) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU();
  const Eigen::Matrix3d V = svd.matrixV();
  const double s = U.determinant() * V.determinant();
  const double d1 = svd.singularValues()[0];
  const double d2 = svd.singularValues()[1];
  const double d3 = svd.singularValues()[2];
  std::vector<HomographyMotion> motions;
  if (!(d1 / d2 > 1.00001) || !(d2 / d3 > 1.00001)) return motions;

  const double aux1 = std::sqrt((d1 * d1 - d2 * d2) / (d1 * d1 - d3 * d3));
  const double aux3 = std::sqrt((d2 * d2 - d3 * d3) / (d1 * d1 - d3 * d3));
  const double x1[4] = {aux1, aux1, -aux1, -aux1};
  const double x3[4] = {aux3, -aux3, aux3, -aux3};
  const double root = std::sqrt((d1 * d1 - d2 * d2) * (d2 * d2 - d3 * d3));

  const auto add = [&](const Eigen::Matrix3d& Rp, const Eigen::Vector3d& tp, const Eigen::Vector3d& np) {
    const Eigen::Matrix3d R = s * U * Rp * V.transpose();
    Eigen::Vector3d n = V * np;
    if (n.z() < 0) n = -n;
    motions.push_back({SE3d(R, Eigen::Vector3d((U * tp).normalized())), n});
  };
  // d' = d2.
  const double sin_theta = root / ((d1 + d3) * d2);
  const double cos_theta = (d2 * d2 + d1 * d3) / ((d1 + d3) * d2);
  const double sign_theta[4] = {1, -1, -1, 1};
  for (int i = 0; i < 4; ++i) {
    const double st = sin_theta * sign_theta[i];
    Eigen::Matrix3d Rp;
    Rp << cos_theta, 0, -st, 0, 1, 0, st, 0, cos_theta;
    add(Rp, Eigen::Vector3d(x1[i], 0, -x3[i]) * (d1 - d3), Eigen::Vector3d(x1[i], 0, x3[i]));
  }
  // d' = -d2.
  const double sin_phi = root / ((d1 - d3) * d2);
  const double cos_phi = (d1 * d3 - d2 * d2) / ((d1 - d3) * d2);
  const double sign_phi[4] = {1, -1, -1, 1};
  for (int i = 0; i < 4; ++i) {
    const double sp = sin_phi * sign_phi[i];
    Eigen::Matrix3d Rp;
    Rp << cos_phi, 0, sp, 0, -1, 0, sp, 0, -cos_phi;
    add(Rp, Eigen::Vector3d(x1[i], 0, x3[i]) * (d1 + d3), Eigen::Vector3d(x1[i], 0, x3[i]));
  }
  return motions;
}

TwoViewResult reconstruct_two_view(std::span<const Eigen::Vector2d> x1, std::span<const Eigen::Vector2d> x2,
                                   const TwoViewOptions& options) {
  detail::require_same_size(x1, x2);
  if (!(options.sigma > 0) || !std::isfinite(options.sigma)) {
    std::ostringstream message;
    message << "TwoViewOptions::sigma = " << options.sigma << " must be positive and finite";
    throw InputError(message.str());
  }
  TwoViewResult result;
  if (x1.size() < 8) return result;

  const double still_bound_sq = options.still_sigmas * options.still_sigmas * options.sigma * options.sigma;
  std::size_t still = 0;
  for (std::size_t i = 0; i < x1.size(); ++i) still += (x2[i] - x1[i]).squaredNorm() <= still_bound_sq;
  result.still_share = double(still) / double(x1.size());
  if (result.still_share >= options.still_share) {
    result.status = TwoViewStatus::NoMotion;
    return result;
  }

  const auto H = homography_ransac(x1, x2, options.sigma, options.ransac);
  const auto F = fundamental_ransac(x1, x2, options.sigma, options.ransac);
  result.score_homography = H.success ? H.score : 0.0;
  result.score_fundamental = F.success ? F.score : 0.0;
  result.inliers_homography = H.success ? H.num_inliers : 0;
  result.inliers_fundamental = F.success ? F.num_inliers : 0;
  const double total = result.score_homography + result.score_fundamental;
  if (!(total > 0)) {
    result.status = TwoViewStatus::NoModel;
    return result;
  }
  result.homography_ratio = result.score_homography / total;
  if (std::max(result.inliers_homography, result.inliers_fundamental) < options.min_triangulated) {
    result.status = TwoViewStatus::TooFewInliers;
    return result;
  }
  // A failure that a rotation alone explains has one cause the user can fix: the camera must translate.
  const auto judge_cause = [&] {
    if (result.status == TwoViewStatus::Ok) return;
    // Over the inliers of either model: a rotation must explain the matches that moved with parallax too,
    // not only the far or still ones a homography fits.
    std::vector<char> either(x1.size(), 0);
    for (std::size_t i = 0; i < x1.size(); ++i) {
      either[i] = (H.success && H.inliers[i]) || (F.success && F.inliers[i]);
    }
    const detail::RotationFit rotation = detail::fit_rotation(x1, x2, either, options.sigma);
    if (rotation.share < options.rotation_share) return;
    // Turning by less than a still match may move is not turning: the still part of the view decided.
    const bool turned = rotation.angle > options.still_sigmas * options.sigma;
    result.status = turned ? TwoViewStatus::Rotation : TwoViewStatus::NoMotion;
  };

  const auto accept = [&](const SE3d& motion, detail::MotionCheck& check) {
    result.status = TwoViewStatus::Ok;
    result.T_camera2_camera1 = motion;
    result.points_camera1 = std::move(check.points);
    result.triangulated = std::move(check.triangulated);
    result.num_triangulated = static_cast<int>(std::count(result.triangulated.begin(), result.triangulated.end(), 1));
    result.parallax_deg = check.parallax_deg;
  };

  if (result.homography_ratio > options.homography_ratio_threshold) {
    result.model = TwoViewModel::Homography;
    result.inliers = H.inliers;
    const std::vector<HomographyMotion> motions = decompose_homography(H.model);
    if (motions.empty()) {
      result.status = TwoViewStatus::AmbiguousMotion;
      judge_cause();
      return result;
    }
    // Solutions are ranked by points triangulated with parallax rather than by ORB-SLAM's count, which also
    // admits near-zero-parallax points behind the cameras: the mirror solution of a plane pushes most
    // points to low parallax and would otherwise tie with the true one, leaving tilted planes ambiguous.
    int best = -1, best_rank = 0, second_rank = 0;
    std::vector<detail::MotionCheck> checks;
    for (std::size_t i = 0; i < motions.size(); ++i) {
      checks.push_back(detail::check_motion(motions[i].T_camera2_camera1, x1, x2, H.inliers, options.sigma));
      const int rank = static_cast<int>(std::count(checks.back().triangulated.begin(), checks.back().triangulated.end(), 1));
      if (rank > best_rank) {
        second_rank = best_rank;
        best_rank = rank;
        best = static_cast<int>(i);
      } else if (rank > second_rank) {
        second_rank = rank;
      }
    }
    const int best_good = best < 0 ? 0 : checks[static_cast<std::size_t>(best)].num_good;
    if (best < 0 || best_good <= options.min_triangulated || best_good <= 0.9 * H.num_inliers) {
      result.status = TwoViewStatus::TooFewTriangulated;
    } else if (!(second_rank < 0.75 * best_rank)) {
      result.status = TwoViewStatus::AmbiguousMotion;
    } else if (!(checks[static_cast<std::size_t>(best)].parallax_deg >= options.min_parallax_deg)) {
      result.status = TwoViewStatus::LowParallax;
      result.parallax_deg = checks[static_cast<std::size_t>(best)].parallax_deg;
    } else {
      accept(motions[static_cast<std::size_t>(best)].T_camera2_camera1, checks[static_cast<std::size_t>(best)]);
    }
    judge_cause();
    return result;
  }

  result.model = TwoViewModel::Fundamental;
  result.inliers = F.inliers;
  const std::array<SE3d, 4> motions = decompose_essential(F.model);
  std::array<detail::MotionCheck, 4> checks;
  int best = 0;
  for (int i = 0; i < 4; ++i) {
    checks[static_cast<std::size_t>(i)] =
        detail::check_motion(motions[static_cast<std::size_t>(i)], x1, x2, F.inliers, options.sigma);
    if (checks[static_cast<std::size_t>(i)].num_good > checks[static_cast<std::size_t>(best)].num_good) best = i;
  }
  const int best_good = checks[static_cast<std::size_t>(best)].num_good;
  const int min_good = std::max(static_cast<int>(0.9 * F.num_inliers), options.min_triangulated);
  const auto similar = std::count_if(checks.begin(), checks.end(),
                                     [&](const detail::MotionCheck& c) { return c.num_good > 0.7 * best_good; });
  if (best_good < min_good) {
    result.status = TwoViewStatus::TooFewTriangulated;
  } else if (similar > 1) {
    result.status = TwoViewStatus::AmbiguousMotion;
  } else if (!(checks[static_cast<std::size_t>(best)].parallax_deg > options.min_parallax_deg)) {
    result.status = TwoViewStatus::LowParallax;
    result.parallax_deg = checks[static_cast<std::size_t>(best)].parallax_deg;
  } else {
    accept(motions[static_cast<std::size_t>(best)], checks[static_cast<std::size_t>(best)]);
  }
  judge_cause();
  return result;
}

}  // namespace maskslam
