// CeresBackend::optimize_pose_graph: the 7-DoF pose graph of loop closing (backend/pose_graph_problem.hpp).

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "maskslam/backend/ceres_backend.hpp"
#include "solver_summary.hpp"
#include "sparse_cholesky.hpp"

namespace maskslam {
namespace {

// A node as Ceres moves it: unit quaternion (x, y, z, w) on its manifold, translation, and the log of the
// scale, so that the scale stays positive without a bound.
struct SimilarityBlock {
  std::array<double, 4> q{};
  std::array<double, 3> t{};
  std::array<double, 1> log_scale{};
};

SimilarityBlock to_block(const Sim3d& S) {
  const Eigen::Quaterniond& q = S.quaternion();
  return {{q.x(), q.y(), q.z(), q.w()}, {S.translation().x(), S.translation().y(), S.translation().z()},
          {std::log(S.scale())}};
}

Sim3d from_block(const SimilarityBlock& b) {
  return Sim3d(Eigen::Quaterniond(b.q[3], b.q[0], b.q[1], b.q[2]), Eigen::Vector3d(b.t[0], b.t[1], b.t[2]),
               std::exp(b.log_scale[0]));
}

// r = sqrt(w) log(S_ij S_jw S_iw^-1): zero when the nodes agree with the measured relative similarity.
// Automatic differentiation through Sim3::log is cheap next to what a loop closure costs otherwise, and the
// graph has one residual per edge, a few thousand at most.
struct RelativeSimilarityError {
  RelativeSimilarityError(const Sim3d& S_ij, double weight) : S_ij(S_ij), sqrt_weight(std::sqrt(weight)) {}

  template <class T>
  bool operator()(const T* q_i, const T* t_i, const T* log_s_i, const T* q_j, const T* t_j, const T* log_s_j,
                  T* residual) const {
    using std::exp;
    const Sim3<T> S_iw(Eigen::Quaternion<T>(q_i[3], q_i[0], q_i[1], q_i[2]),
                       Eigen::Matrix<T, 3, 1>(t_i[0], t_i[1], t_i[2]), exp(log_s_i[0]));
    const Sim3<T> S_jw(Eigen::Quaternion<T>(q_j[3], q_j[0], q_j[1], q_j[2]),
                       Eigen::Matrix<T, 3, 1>(t_j[0], t_j[1], t_j[2]), exp(log_s_j[0]));
    const Eigen::Matrix<T, 7, 1> error = (S_ij.cast<T>() * S_jw * S_iw.inverse()).log();
    for (int k = 0; k < 7; ++k) residual[k] = T(sqrt_weight) * error[k];
    return true;
  }

  Sim3d S_ij;
  double sqrt_weight;
};

}  // namespace

PoseGraphSummary CeresBackend::optimize_pose_graph(PoseGraphProblem& graph) const {
  validate_pose_graph_problem(graph);
  PoseGraphSummary summary;
  if (graph.edges.empty()) return summary;
  std::vector<SimilarityBlock> blocks;
  blocks.reserve(graph.nodes.size());
  for (const PoseGraphNode& node : graph.nodes) blocks.push_back(to_block(node.S_camera_world));

  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::EigenQuaternionManifold quaternion_manifold;
  std::vector<bool> added(blocks.size(), false);
  std::size_t moving = 0;
  const auto add_node = [&](std::size_t n) {
    if (added[n]) return;
    added[n] = true;
    SimilarityBlock& b = blocks[n];
    problem.AddParameterBlock(b.q.data(), 4, &quaternion_manifold);
    problem.AddParameterBlock(b.t.data(), 3);
    problem.AddParameterBlock(b.log_scale.data(), 1);
    if (graph.nodes[n].fixed) {
      problem.SetParameterBlockConstant(b.q.data());
      problem.SetParameterBlockConstant(b.t.data());
      problem.SetParameterBlockConstant(b.log_scale.data());
    } else {
      ++moving;
    }
  };
  for (const PoseGraphEdge& edge : graph.edges) {
    add_node(edge.i);
    add_node(edge.j);
    SimilarityBlock& a = blocks[edge.i];
    SimilarityBlock& b = blocks[edge.j];
    auto* cost = new ceres::AutoDiffCostFunction<RelativeSimilarityError, 7, 4, 3, 1, 4, 3, 1>(
        new RelativeSimilarityError(edge.S_ij, edge.weight));
    problem.AddResidualBlock(cost, nullptr, a.q.data(), a.t.data(), a.log_scale.data(), b.q.data(), b.t.data(),
                             b.log_scale.data());
  }
  if (moving == 0) return summary;

  ceres::Solver::Options options;
  options.max_num_iterations = options_.pose_graph_iterations;
  options.num_threads = std::max(1, options_.threads);
  options.logging_type = ceres::SILENT;
  options.linear_solver_type = detail::choose_sparse_cholesky(options, options_.threads)
                                   ? ceres::SPARSE_NORMAL_CHOLESKY
                                   : ceres::DENSE_NORMAL_CHOLESKY;
  ceres::Solver::Summary solved;
  ceres::Solve(options, &problem, &solved);
  detail::take_solver_summary(solved, summary);
  if (!summary.usable) return summary;
  for (std::size_t n = 0; n < blocks.size(); ++n) {
    if (!graph.nodes[n].fixed && added[n]) graph.nodes[n].S_camera_world = from_block(blocks[n]);
  }
  return summary;
}

}  // namespace maskslam
