#include <catch2/catch.hpp>

#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/backend/no_backend.hpp"
#include "maskslam/concepts/backend.hpp"
#include "maskslam/slam/backend_ref.hpp"

namespace {

struct MissingPose {
  struct Options {};
  maskslam::BundleSummary optimize_local(maskslam::BundleProblem&) { return {}; }
  maskslam::BundleSummary optimize_global(maskslam::BundleProblem&) { return {}; }
};

struct WrongReturn {
  struct Options {};
  bool optimize_local(maskslam::BundleProblem&) { return true; }
  maskslam::BundleSummary optimize_global(maskslam::BundleProblem&) { return {}; }
  maskslam::PoseSummary optimize_pose(maskslam::PoseProblem&) { return {}; }
};

struct NoOptions {
  maskslam::BundleSummary optimize_local(maskslam::BundleProblem&) { return {}; }
  maskslam::BundleSummary optimize_global(maskslam::BundleProblem&) { return {}; }
  maskslam::PoseSummary optimize_pose(maskslam::PoseProblem&) { return {}; }
};

struct Immovable {
  struct Options {};
  Immovable() = default;
  Immovable(Immovable&&) = delete;
  maskslam::BundleSummary optimize_local(maskslam::BundleProblem&) { return {}; }
  maskslam::BundleSummary optimize_global(maskslam::BundleProblem&) { return {}; }
  maskslam::PoseSummary optimize_pose(maskslam::PoseProblem&) { return {}; }
};

}  // namespace

static_assert(maskslam::check_backend<maskslam::CeresBackend>());
static_assert(maskslam::check_backend<maskslam::NoBackend>());
static_assert(maskslam::OptimizesPoseGraph<maskslam::CeresBackend>);
static_assert(!maskslam::OptimizesPoseGraph<maskslam::NoBackend>);

TEST_CASE("the Backend concept accepts the shipped backends and rejects broken types", "[backend][concept]") {
  CHECK(maskslam::Backend<maskslam::CeresBackend>);
  CHECK(maskslam::Backend<maskslam::NoBackend>);
  CHECK_FALSE(maskslam::Backend<MissingPose>);
  CHECK_FALSE(maskslam::Backend<WrongReturn>);
  CHECK_FALSE(maskslam::Backend<NoOptions>);
  CHECK_FALSE(maskslam::Backend<Immovable>);
  CHECK_FALSE(maskslam::Backend<int>);
}

TEST_CASE("BackendRef tells whether its backend closes loops", "[backend][concept]") {
  maskslam::CeresBackend ceres;
  maskslam::NoBackend none;
  CHECK(maskslam::BackendRef(ceres).optimizes_pose_graph());
  CHECK_FALSE(maskslam::BackendRef(none).optimizes_pose_graph());
  // Without the capability the call reports an unusable result instead of failing.
  maskslam::PoseGraphProblem graph;
  graph.nodes.push_back({maskslam::Sim3d(), true});
  CHECK_FALSE(maskslam::BackendRef(none).optimize_pose_graph(graph).usable);
}
