#include <catch2/catch.hpp>
#include <vector>

#include "../support/small_worlds.hpp"
#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/error.hpp"
#include "maskslam/reject/mask_rejector.hpp"
#include "maskslam/segment/ground_truth.hpp"
#include "maskslam/slam/system.hpp"

using namespace maskslam;
using test_support::deterministic_config;
using test_support::small_world;

TEST_CASE("A keyframe's frame waits for the mapper's new points unless it tracked new_points_wait_below points",
          "[system]") {
  const World world = make_world("endoscope", small_world(60, true));
  std::vector<RenderedFrame> frames;
  for (int i = 0; i < world.frame_count(); ++i) frames.push_back(world.render(i));
  const auto run = [&](int wait_below) {
    SystemOptions config = deterministic_config(world);
    config.deterministic = false;
    config.new_points_wait_below = wait_below;
    System<GroundTruthMasks, MaskRejector, CeresBackend> slam(world.camera(), config);
    std::vector<TrackResult> results;
    for (const RenderedFrame& frame : frames) results.push_back(slam.track(frame.image, frame.timestamp, &frame.mask));
    slam.finish();
    return results;
  };
  const auto check_tracked = [](const std::vector<TrackResult>& results) {
    std::size_t first = 0;
    while (first < results.size() && results[first].state != TrackingState::Ok) ++first;
    std::size_t tracked = 0;
    for (std::size_t i = first; i < results.size(); ++i) tracked += results[i].state == TrackingState::Ok;
    INFO(tracked << " of " << results.size() - first << " frames tracked from initialisation on");
    CHECK(results.size() - first >= 30);
    CHECK(tracked == results.size() - first);
  };
  // The default waits at every keyframe, and only there.
  const std::vector<TrackResult> always = run(SystemOptions{}.new_points_wait_below);
  int keyframes = 0;
  for (const TrackResult& result : always) {
    keyframes += result.new_keyframe;
    CHECK(result.new_keyframe == (result.mapper_wait_ms > 0.0));
    CHECK(result.mapper_wait_ms <= result.total_ms);
  }
  CHECK(keyframes >= 5);
  check_tracked(always);
  // 0: no frame waits.
  const std::vector<TrackResult> never = run(0);
  for (const TrackResult& result : never) CHECK(result.mapper_wait_ms == 0.0);
  check_tracked(never);
  // A bound: a keyframe's frame that tracked fewer points waits, the others return at once.
  const int below = 150;
  const std::vector<TrackResult> bounded = run(below);
  for (const TrackResult& result : bounded) {
    INFO("tracked " << result.tracked_points << ", keyframe " << result.new_keyframe);
    CHECK((result.mapper_wait_ms > 0.0) == (result.new_keyframe && result.tracked_points < below));
  }
  check_tracked(bounded);
}

TEST_CASE("SystemOptions rejects a negative new_points_wait_below", "[system]") {
  SystemOptions config;
  config.new_points_wait_below = -1;
  CHECK_THROWS_AS(config.validate(), InputError);
}
