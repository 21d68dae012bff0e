#include <catch2/catch.hpp>
#include <stdexcept>
#include <string>

#include "../support/small_worlds.hpp"
#include "maskslam/backend/no_backend.hpp"
#include "maskslam/reject/no_rejector.hpp"
#include "maskslam/segment/no_segmenter.hpp"
#include "maskslam/sim/synthetic_sequence.hpp"
#include "maskslam/slam/system.hpp"

using namespace maskslam;
using test_support::deterministic_config;
using test_support::small_world;

namespace {

// Visual odometry whose local bundle adjustment fails from its second call on, as a solver's error would.
struct FailingLocalBackend {
  using Options = NoBackend::Options;
  NoBackend inner;
  int local_calls = 0;
  BundleSummary optimize_local(BundleProblem& problem) {
    if (++local_calls >= 2) throw std::runtime_error("injected local bundle adjustment failure");
    return inner.optimize_local(problem);
  }
  BundleSummary optimize_global(BundleProblem& problem) { return inner.optimize_global(problem); }
  PoseSummary optimize_pose(PoseProblem& problem) { return inner.optimize_pose(problem); }
};

}  // namespace

TEST_CASE("An error on the mapper thread reaches the caller's next call instead of terminating the process",
          "[system][threaded]") {
  const World world = make_world("endoscope", small_world(60, false));
  SystemOptions config = deterministic_config(world);
  config.deterministic = false;
  System<NoSegmenter, NoRejector, FailingLocalBackend> slam(world.camera(), config);
  SyntheticSequence sequence(world);
  std::string error;
  std::size_t tracked = 0;
  while (const auto frame = sequence.next()) {
    try {
      tracked += slam.track(*frame).state == TrackingState::Ok;
    } catch (const std::runtime_error& e) {
      error = e.what();
      break;
    }
  }
  REQUIRE(error == "injected local bundle adjustment failure");
  // Every later call says the same; what was tracked before stays readable, and the destructor returns.
  CHECK_THROWS_WITH(slam.track(world.render(59).image, 100.0), "injected local bundle adjustment failure");
  CHECK_THROWS_WITH(slam.finish(), "injected local bundle adjustment failure");
  CHECK(slam.trajectory().size() >= tracked);
  CHECK(slam.map().keyframe_count() >= 2);
}

