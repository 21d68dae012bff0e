#include <catch2/catch.hpp>

#include "../support/small_worlds.hpp"
#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/eval/ate.hpp"
#include "maskslam/reject/mask_rejector.hpp"
#include "maskslam/segment/ground_truth.hpp"
#include "maskslam/sim/synthetic_sequence.hpp"
#include "maskslam/sim/world.hpp"
#include "maskslam/slam/system.hpp"

using namespace maskslam;

namespace {

// The ground-truth masks, counting how often they are asked for.
struct CountingSegmenter {
  GroundTruthMasks masks;
  int* calls = nullptr;
  cv::Mat segment(const SegmentationInput& input) {
    ++*calls;
    return masks.segment(input);
  }
};

struct Outcome {
  Trajectory trajectory;
  std::vector<int> ages;
  int calls = 0;
  int tracked = 0;
};

Outcome run(const World& world, int segment_every) {
  SystemOptions config = test_support::deterministic_config(world);
  config.segment_every = segment_every;
  Outcome outcome;
  System<CountingSegmenter, MaskRejector, CeresBackend> slam(world.camera(), config,
                                                             CountingSegmenter{{}, &outcome.calls});
  SyntheticSequence sequence(world);
  while (auto frame = sequence.next()) {
    const TrackResult result = slam.track(*frame);
    outcome.ages.push_back(result.mask_age_frames);
    outcome.tracked += result.state == TrackingState::Ok;
  }
  slam.finish();
  outcome.trajectory = slam.trajectory();
  return outcome;
}

}  // namespace

TEST_CASE("A segmenter run on every third frame: the masks between are carried, their age reported, and the run "
          "repeats bit for bit",
          "[system][carrier]") {
  const World world = make_world("endoscope", test_support::small_world(45, true, 5));
  const Outcome third = run(world, 3);
  const Outcome again = run(world, 3);
  CHECK(third.calls == 15);
  for (std::size_t i = 0; i < third.ages.size(); ++i) CHECK(third.ages[i] == int(i % 3));
  REQUIRE(third.trajectory.size() == again.trajectory.size());
  REQUIRE(third.trajectory.size() >= 30);
  for (std::size_t i = 0; i < third.trajectory.size(); ++i) {
    CHECK(third.trajectory[i].T_world_camera.translation() == again.trajectory[i].T_world_camera.translation());
  }
}

TEST_CASE("Masks on every third frame, carried between, track as far and as well as a mask on every frame",
          "[system][carrier][accuracy]") {
  const World world = make_world("endoscope", test_support::small_world(120, true, 5));
  const Outcome every = run(world, 1);
  const Outcome third = run(world, 3);
  CHECK(every.calls == 120);
  for (int age : every.ages) CHECK(age == 0);
  const double every_rmse = compute_ate(world.trajectory(), every.trajectory).error.rmse;
  const double third_rmse = compute_ate(world.trajectory(), third.trajectory).error.rmse;
  INFO("every frame: " << every.tracked << " tracked, ATE " << every_rmse << "; every third: " << third.tracked
                       << " tracked, ATE " << third_rmse);
  CHECK(third.tracked >= every.tracked - 2);
  CHECK(third_rmse < 1.5 * every_rmse);
}
