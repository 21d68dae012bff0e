#include <catch2/catch.hpp>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "../support/small_worlds.hpp"
#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/eval/ate.hpp"
#include "maskslam/reject/mask_rejector.hpp"
#include "maskslam/segment/delayed_segmenter.hpp"
#include "maskslam/segment/ground_truth.hpp"
#include "maskslam/sim/world.hpp"
#include "maskslam/slam/system.hpp"

using namespace maskslam;
using namespace std::chrono_literals;

namespace {

using SlowMasks = DelayedSegmenter<GroundTruthMasks>;

SystemOptions asynchronous(const World& world) {
  SystemOptions config = test_support::deterministic_config(world);
  config.deterministic = false;
  config.asynchronous_segmentation = true;
  return config;
}

// Fails on its third call, as a network whose runtime gives out might.
struct FailingSegmenter {
  GroundTruthMasks masks;
  int calls = 0;
  cv::Mat segment(const SegmentationInput& input) {
    if (++calls == 3) throw std::runtime_error("the network's runtime failed");
    return masks.segment(input);
  }
};

}  // namespace

TEST_CASE("Asynchronous segmentation: a slow segmenter never holds a frame up, and every frame gets a mask",
          "[system][async][threaded]") {
  // A segmenter of 150 ms (five frame intervals) against frames handed over at the camera's 30 Hz: only the
  // first frame waits for its mask, the others take the newest mask there is, carried to them.
  const World world = make_world("endoscope", test_support::small_world(60, true));
  System<SlowMasks, MaskRejector, CeresBackend> slam(world.camera(), asynchronous(world),
                                                     SlowMasks(GroundTruthMasks{}, 150ms));
  const auto start = std::chrono::steady_clock::now();
  int fresh = 0;
  int oldest = 0;
  int tracked = 0;
  Trajectory truth;
  for (int i = 0; i < 60; ++i) {
    const RenderedFrame frame = world.render(i);
    std::this_thread::sleep_until(start + std::chrono::duration<double>(world.timestamp(i)));
    truth.push_back({world.timestamp(i), frame.T_world_camera});
    const TrackResult result = slam.track(frame.image, world.timestamp(i), &frame.mask);
    REQUIRE(result.mask_age_frames >= 0);
    CHECK(result.mask_age_s == Approx(result.mask_age_frames / world.options().fps).margin(1e-9));
    fresh += result.mask_age_frames == 0;
    oldest = std::max(oldest, result.mask_age_frames);
    tracked += result.state == TrackingState::Ok;
  }
  slam.finish();
  const double rmse = compute_ate(truth, slam.trajectory()).error.rmse;
  // The same frames with every frame's own mask, inline.
  System<GroundTruthMasks, MaskRejector, CeresBackend> inline_masks(world.camera(),
                                                                     test_support::deterministic_config(world));
  int inline_tracked = 0;
  for (int i = 0; i < 60; ++i) {
    const RenderedFrame frame = world.render(i);
    inline_tracked += inline_masks.track(frame.image, world.timestamp(i), &frame.mask).state == TrackingState::Ok;
  }
  INFO(fresh << " of 60 frames had a mask of their own, the oldest was " << oldest << " frames old; " << tracked
             << " tracked (" << inline_tracked << " with every frame's own mask), ATE " << rmse << " over a path of "
             << path_length(truth));
  // Only a frame whose own mask was done before it was tracked had it: the first one, which waits. How old the
  // others' masks are depends on the machine's speed, but none is the frame's own.
  CHECK(fresh < 30);
  CHECK(oldest >= 1);
  CHECK(tracked >= inline_tracked - 10);
  // A threaded run, whose mapper gets what CPU the machine leaves it: measured 0.55 % of the path in Release
  // and 1.25 % under ASan beside another test, against the static world's 1 % bound for inline runs.
  CHECK(rmse < 0.02 * path_length(truth));
}

TEST_CASE("Asynchronous segmentation: stopping with a mask in flight, and a segmenter that throws on its thread",
          "[system][async][threaded]") {
  const World world = make_world("endoscope", test_support::small_world(10, true));
  {
    System<SlowMasks, MaskRejector, CeresBackend> slam(world.camera(), asynchronous(world),
                                                       SlowMasks(GroundTruthMasks{}, 300ms));
    for (int i = 0; i < 3; ++i) {
      const RenderedFrame frame = world.render(i);
      slam.track(frame.image, world.timestamp(i), &frame.mask);
    }
  }  // the destructor waits for the segmentation in flight instead of hanging or leaving it running

  System<FailingSegmenter, MaskRejector, CeresBackend> slam(world.camera(), asynchronous(world));
  bool thrown = false;
  for (int i = 0; i < 10 && !thrown; ++i) {
    const RenderedFrame frame = world.render(i);
    try {
      slam.track(frame.image, world.timestamp(i), &frame.mask);
    } catch (const std::runtime_error& error) {
      CHECK_THAT(error.what(), Catch::Contains("the network's runtime failed"));
      thrown = true;
    }
  }
  CHECK(thrown);
  // Every later call says so again; the trajectory stays readable.
  const RenderedFrame last = world.render(9);
  CHECK_THROWS_WITH(slam.track(last.image, 100.0, &last.mask), Catch::Contains("the network's runtime failed"));
  CHECK_NOTHROW(slam.trajectory());
}
