#pragma once

// The data of a 7-DoF pose graph, the problem loop closing solves to spread a loop's correction along the
// trajectory (ORB-SLAM2's essential graph). Poses are similarities because a monocular map drifts in scale
// as well as in position and attitude:
// - a node is a keyframe's S_camera_world (world point -> camera frame, x -> s R x + t);
// - an edge between nodes i and j carries the measured relative similarity S_ij = S_iw S_wj, and its
//   residual is r = log(S_ij S_jw S_iw^-1) in Sim3's tangent order [rho; phi; log s] (geometry/sim3.hpp),
//   scaled by sqrt(weight);
// - nodes marked `fixed` are used but never moved (the gauge: at least one node must be fixed).

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/geometry/sim3.hpp"

namespace maskslam {

struct PoseGraphNode {
  Sim3d S_camera_world;
  bool fixed = false;
};

struct PoseGraphEdge {
  std::size_t i = 0;
  std::size_t j = 0;
  /// Measured S_i_world S_world_j.
  Sim3d S_ij;
  double weight = 1.0;
};

struct PoseGraphProblem {
  std::vector<PoseGraphNode> nodes;
  std::vector<PoseGraphEdge> edges;
};

struct PoseGraphSummary {
  bool usable = false;  ///< the solver ran and the nodes hold its solution
  int iterations = 0;
  /// 1/2 sum of squared weighted residuals at the start and at the end.
  double initial_cost = 0.0;
  double final_cost = 0.0;
};

/// Throws InputError for an edge that refers to a missing node or joins a node to itself, a non-finite
/// or non-positive weight, a non-positive or non-finite scale, or a problem without a fixed node.
inline void validate_pose_graph_problem(const PoseGraphProblem& problem) {
  const auto finite = [](const Sim3d& S) {
    return S.translation().allFinite() && S.quaternion().coeffs().allFinite() && std::isfinite(S.scale()) &&
           S.scale() > 0.0;
  };
  bool any_fixed = false;
  for (std::size_t n = 0; n < problem.nodes.size(); ++n) {
    if (!finite(problem.nodes[n].S_camera_world)) {
      throw InputError("pose graph: node #" + std::to_string(n) + " has a non-finite pose or a non-positive scale");
    }
    any_fixed = any_fixed || problem.nodes[n].fixed;
  }
  if (!problem.nodes.empty() && !any_fixed) throw InputError("pose graph: no node is fixed, so the gauge is free");
  for (std::size_t k = 0; k < problem.edges.size(); ++k) {
    const PoseGraphEdge& edge = problem.edges[k];
    const std::string which = "pose graph: edge #" + std::to_string(k);
    if (edge.i >= problem.nodes.size() || edge.j >= problem.nodes.size()) {
      throw InputError(which + " refers to node " + std::to_string(edge.i) + " or " + std::to_string(edge.j) +
                       " of " + std::to_string(problem.nodes.size()));
    }
    if (edge.i == edge.j) throw InputError(which + " joins node " + std::to_string(edge.i) + " to itself");
    if (!(edge.weight > 0.0) || !std::isfinite(edge.weight)) throw InputError(which + " has a non-positive weight");
    if (!finite(edge.S_ij)) throw InputError(which + " has a non-finite measurement or a non-positive scale");
  }
}

}  // namespace maskslam
