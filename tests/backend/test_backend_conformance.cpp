#include <catch2/catch.hpp>

#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/backend/no_backend.hpp"
#include "maskslam/testing/backend_conformance.hpp"

using maskslam::CeresBackend;
using maskslam::NoBackend;

static_assert(maskslam::testing::BackendOptimizesStructure<CeresBackend>::value);
static_assert(!maskslam::testing::BackendOptimizesStructure<NoBackend>::value);

TEST_CASE("CeresBackend passes the backend conformance suite", "[backend][conformance]") {
  maskslam::testing::check_backend_conformance(CeresBackend{});
}

TEST_CASE("NoBackend passes the pose and bundle rules of the backend conformance suite", "[backend][conformance]") {
  maskslam::testing::check_backend_pose_conformance(NoBackend{});
  maskslam::testing::check_backend_bundle_conformance(NoBackend{});
}

// concepts/backend.hpp: an observation indexing a missing keyframe or point throws InputError. NoBackend's
// optimize_local and optimize_global return without looking at the indices.
TEST_CASE("NoBackend rejects malformed bundle problems", "[backend][conformance]") {
  maskslam::testing::check_backend_rejects_malformed_problems(NoBackend{});
}
