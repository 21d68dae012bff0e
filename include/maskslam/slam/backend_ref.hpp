#pragma once

#include "maskslam/backend/bundle_problem.hpp"
#include "maskslam/concepts/backend.hpp"

namespace maskslam {

/// A non-owning handle on any Backend, so the tracker and mapper compile once in src/ while System keeps
/// the backend a compile-time policy held by value. One indirect call per optimisation costs nothing
/// next to the optimisation itself.
class BackendRef {
 public:
  template <class B>
    requires Backend<B>
  explicit BackendRef(B& backend)
      : backend_(&backend),
        local_([](void* b, BundleProblem& p) { return static_cast<B*>(b)->optimize_local(p); }),
        global_([](void* b, BundleProblem& p) { return static_cast<B*>(b)->optimize_global(p); }),
        pose_([](void* b, PoseProblem& p) { return static_cast<B*>(b)->optimize_pose(p); }) {
    if constexpr (OptimizesPoseGraph<B>) {
      graph_ = [](void* b, PoseGraphProblem& p) { return static_cast<B*>(b)->optimize_pose_graph(p); };
    }
  }

  BundleSummary optimize_local(BundleProblem& problem) const { return local_(backend_, problem); }
  BundleSummary optimize_global(BundleProblem& problem) const { return global_(backend_, problem); }
  PoseSummary optimize_pose(PoseProblem& problem) const { return pose_(backend_, problem); }
  /// Whether the backend models OptimizesPoseGraph; without it optimize_pose_graph reports usable = false.
  bool optimizes_pose_graph() const { return graph_ != nullptr; }
  PoseGraphSummary optimize_pose_graph(PoseGraphProblem& problem) const {
    return graph_ ? graph_(backend_, problem) : PoseGraphSummary{};
  }

 private:
  void* backend_;
  BundleSummary (*local_)(void*, BundleProblem&);
  BundleSummary (*global_)(void*, BundleProblem&);
  PoseSummary (*pose_)(void*, PoseProblem&);
  PoseGraphSummary (*graph_)(void*, PoseGraphProblem&) = nullptr;
};

}  // namespace maskslam
