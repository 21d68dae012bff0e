#include "maskslam/geometry/sim3_solver.hpp"

#include <algorithm>
#include <cmath>

namespace maskslam {

namespace detail {

std::optional<Eigen::Vector4d> sim3_match_error(const Sim3d& S_12, const Sim3d& S_21, const Sim3Match& m,
                                                const Sim3Intrinsics& k) {
  const Eigen::Vector3d in1 = S_12 * m.x2;
  const Eigen::Vector3d in2 = S_21 * m.x1;
  if (!(in1.z() > 0.0) || !(in2.z() > 0.0)) return std::nullopt;
  Eigen::Vector4d e;
  e << (k.fx * in1.x() / in1.z() + k.cx - m.pixel1.x()) / m.sigma1,
      (k.fy * in1.y() / in1.z() + k.cy - m.pixel1.y()) / m.sigma1,
      (k.fx * in2.x() / in2.z() + k.cx - m.pixel2.x()) / m.sigma2,
      (k.fy * in2.y() / in2.z() + k.cy - m.pixel2.y()) / m.sigma2;
  return e;
}

int classify_sim3_matches(const Sim3d& S_12, std::span<const Sim3Match> matches, const Sim3Intrinsics& k,
                          double chi2, std::vector<char>& inliers) {
  const Sim3d S_21 = S_12.inverse();
  inliers.assign(matches.size(), 0);
  int count = 0;
  for (std::size_t i = 0; i < matches.size(); ++i) {
    const std::optional<Eigen::Vector4d> e = sim3_match_error(S_12, S_21, matches[i], k);
    if (!e || e->head<2>().squaredNorm() > chi2 || e->tail<2>().squaredNorm() > chi2) continue;
    inliers[i] = 1;
    ++count;
  }
  return count;
}

class Sim3RansacEstimator {
 public:
  using Model = Sim3d;

  Sim3RansacEstimator(std::span<const Sim3Match> matches, const Sim3Intrinsics& k, double chi2)
      : matches_(matches), k_(k), chi2_(chi2) {}

  int sample_size() const { return 3; }
  int num_data() const { return int(matches_.size()); }

  void minimal_solve(const std::vector<int>& sample, std::vector<Sim3d>& models) const {
    Eigen::Matrix3Xd source(3, 3);
    Eigen::Matrix3Xd target(3, 3);
    for (int c = 0; c < 3; ++c) {
      source.col(c) = matches_[std::size_t(sample[std::size_t(c)])].x2;
      target.col(c) = matches_[std::size_t(sample[std::size_t(c)])].x1;
    }
    // Three points on a line fix no rotation about it; the SVD would return an arbitrary one.
    const Eigen::Vector3d a = source.col(1) - source.col(0);
    const Eigen::Vector3d b = source.col(2) - source.col(0);
    if (!(a.cross(b).squaredNorm() > 1e-12 * a.squaredNorm() * b.squaredNorm())) return;
    try {
      models.push_back(umeyama_alignment(source, target, AlignmentModel::kSim3));
    } catch (const InputError&) {
      // A degenerate sample (coincident points) gives no model; RANSAC draws another.
    }
  }

  double score(const Sim3d& model, std::vector<char>& inliers) const {
    return classify_sim3_matches(model, matches_, k_, chi2_, inliers);
  }

 private:
  std::span<const Sim3Match> matches_;
  Sim3Intrinsics k_;
  double chi2_;
};

}  // namespace detail

Sim3Estimate refine_sim3(const Sim3d& initial, std::span<const Sim3Match> matches, const Sim3Intrinsics& k,
                         std::vector<char> use, const Sim3SolverOptions& options, Sim3Scale scale) {
  Sim3Estimate estimate;
  estimate.S_12 = initial;
  if (use.empty()) use.assign(matches.size(), 1);
  // Huber-weighted cost of one image's whitened error, and the weight that reweighted least squares gives it.
  const auto huber = [&](double squared) {
    const double norm = std::sqrt(squared);
    return norm <= options.huber_delta ? squared : 2.0 * options.huber_delta * norm - options.huber_delta * options.huber_delta;
  };
  const auto weight = [&](double squared) {
    const double norm = std::sqrt(squared);
    return norm <= options.huber_delta ? 1.0 : options.huber_delta / norm;
  };
  const auto cost_of = [&](const Sim3d& S) -> std::optional<double> {
    const Sim3d S_inv = S.inverse();
    double cost = 0.0;
    for (std::size_t i = 0; i < matches.size(); ++i) {
      if (!use[i]) continue;
      const std::optional<Eigen::Vector4d> e = detail::sim3_match_error(S, S_inv, matches[i], k);
      if (!e) return std::nullopt;
      cost += huber(e->head<2>().squaredNorm()) + huber(e->tail<2>().squaredNorm());
    }
    return cost;
  };

  Sim3d S = initial;
  for (int round = 0; round < 2; ++round) {
    if (std::count(use.begin(), use.end(), char(1)) < 3) return estimate;
    std::optional<double> cost = cost_of(S);
    if (!cost) return estimate;
    double lambda = 1e-3;
    for (int iteration = 0; iteration < options.refine_iterations; ++iteration) {
      // Normal equations of the left perturbation S <- exp(delta) S, Jacobians by central differences: seven
      // parameters, so this costs 14 evaluations of each match. A fixed scale keeps the last one's row and
      // column at the identity, so its step is zero.
      const int parameters = scale == Sim3Scale::Fixed ? 6 : 7;
      Eigen::Matrix<double, 7, 7> H = Eigen::Matrix<double, 7, 7>::Zero();
      Eigen::Matrix<double, 7, 1> g = Eigen::Matrix<double, 7, 1>::Zero();
      const Sim3d S_inv = S.inverse();
      constexpr double kStep = 1e-6;
      std::array<Sim3d, 7> plus;
      std::array<Sim3d, 7> minus;
      std::array<Sim3d, 7> plus_inverse;
      std::array<Sim3d, 7> minus_inverse;
      for (int d = 0; d < parameters; ++d) {
        Eigen::Matrix<double, 7, 1> delta = Eigen::Matrix<double, 7, 1>::Zero();
        delta[d] = kStep;
        plus[std::size_t(d)] = Sim3d::exp(delta) * S;
        minus[std::size_t(d)] = Sim3d::exp(-delta) * S;
        plus_inverse[std::size_t(d)] = plus[std::size_t(d)].inverse();
        minus_inverse[std::size_t(d)] = minus[std::size_t(d)].inverse();
      }
      bool finite = true;
      for (std::size_t i = 0; i < matches.size() && finite; ++i) {
        if (!use[i]) continue;
        const std::optional<Eigen::Vector4d> e = detail::sim3_match_error(S, S_inv, matches[i], k);
        if (!e) {
          finite = false;
          break;
        }
        Eigen::Matrix<double, 4, 7> J = Eigen::Matrix<double, 4, 7>::Zero();
        for (std::size_t d = 0; d < std::size_t(parameters) && finite; ++d) {
          const auto ep = detail::sim3_match_error(plus[d], plus_inverse[d], matches[i], k);
          const auto em = detail::sim3_match_error(minus[d], minus_inverse[d], matches[i], k);
          if (!ep || !em) {
            finite = false;
            break;
          }
          J.col(Eigen::Index(d)) = (*ep - *em) / (2.0 * kStep);
        }
        if (!finite) break;
        const double w1 = weight(e->head<2>().squaredNorm());
        const double w2 = weight(e->tail<2>().squaredNorm());
        const Eigen::Vector4d w(w1, w1, w2, w2);
        H += J.transpose() * w.asDiagonal() * J;
        g += J.transpose() * w.asDiagonal() * *e;
      }
      if (!finite) break;
      if (scale == Sim3Scale::Fixed) H(6, 6) = 1.0;
      const bool improved = detail::levenberg_marquardt_step(H, g, lambda, 1e-9, [&](const auto& step) {
        const Sim3d candidate = Sim3d::exp(step) * S;
        const std::optional<double> candidate_cost = cost_of(candidate);
        if (!candidate_cost || !(*candidate_cost < *cost)) return false;
        S = candidate;
        cost = candidate_cost;
        return true;
      });
      if (!improved) break;
    }
    detail::classify_sim3_matches(S, matches, k, options.chi2, use);
  }
  if (!S.translation().allFinite() || !std::isfinite(S.scale())) return estimate;
  estimate.S_12 = S;
  estimate.num_inliers = detail::classify_sim3_matches(S, matches, k, options.chi2, estimate.inliers);
  estimate.success = estimate.num_inliers >= 3;
  return estimate;
}

Sim3Estimate estimate_sim3(std::span<const Sim3Match> matches, const Sim3Intrinsics& k, int min_inliers,
                           const Sim3SolverOptions& options) {
  Sim3Estimate estimate;
  estimate.inliers.assign(matches.size(), 0);
  if (matches.size() < 3) return estimate;
  const detail::Sim3RansacEstimator estimator(matches, k, options.chi2);
  const RansacResult<Sim3d> sample = ransac(estimator, options.ransac);
  if (!sample.success || sample.num_inliers < min_inliers) return estimate;
  Sim3Estimate refined = refine_sim3(sample.model, matches, k, sample.inliers, options);
  if (refined.success &&
      std::abs(std::log(refined.S_12.scale() / sample.model.scale())) > std::log(options.max_refined_scale_change)) {
    refined = refine_sim3(sample.model, matches, k, sample.inliers, options, Sim3Scale::Fixed);
  }
  if (!refined.success || refined.num_inliers < min_inliers) return estimate;
  return refined;
}

}  // namespace maskslam
