#include <catch2/catch.hpp>

#include "../support/small_worlds.hpp"
#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/eval/ate.hpp"
#include "maskslam/reject/mask_rejector.hpp"
#include "maskslam/segment/ground_truth.hpp"
#include "maskslam/sim/world.hpp"
#include "maskslam/slam/system.hpp"

using namespace maskslam;

namespace {

struct SetAsideOutcome {
  std::vector<SetAsideMap> set_aside;
  Trajectory current;
  int tracked_in_second = 0;
  int new_map_frames = 0;
};

// 60 frames of one endoscope world, then 90 of another (other tissue, other path) on the same clock: the
// first map can never be found again, as when a real camera is carried to a place it never saw.
SetAsideOutcome carried_away(double new_map_after_lost_seconds, Trajectory& first_truth, Trajectory& second_truth) {
  const World first = make_world("endoscope", test_support::small_world(60, false, 1));
  const World second = make_world("endoscope", test_support::small_world(90, false, 2));
  SystemOptions config = test_support::deterministic_config(first);
  config.tracker.new_map_after_lost_seconds = new_map_after_lost_seconds;
  System<GroundTruthMasks, MaskRejector, CeresBackend> slam(first.camera(), config);
  SetAsideOutcome outcome;
  first_truth.clear();
  second_truth.clear();
  for (int i = 0; i < 60; ++i) {
    const RenderedFrame frame = first.render(i);
    first_truth.push_back({first.timestamp(i), frame.T_world_camera});
    slam.track(frame.image, first.timestamp(i), &frame.mask);
  }
  for (int i = 0; i < 90; ++i) {
    const RenderedFrame frame = second.render(i);
    const double timestamp = first.timestamp(60) + second.timestamp(i);
    second_truth.push_back({timestamp, frame.T_world_camera});
    const TrackResult result = slam.track(frame.image, timestamp, &frame.mask);
    outcome.tracked_in_second += result.state == TrackingState::Ok;
    if (result.new_map) {
      ++outcome.new_map_frames;
      CHECK_THAT(result.reason, Catch::Contains("the map is set aside and a new one starts"));
    }
  }
  slam.finish();
  outcome.set_aside = slam.set_aside_maps();
  outcome.current = slam.trajectory();
  return outcome;
}

}  // namespace

TEST_CASE("Without setting maps aside, a camera carried to an unseen place stays lost", "[system][maps][accuracy]") {
  Trajectory first_truth, second_truth;
  const SetAsideOutcome stuck = carried_away(0.0, first_truth, second_truth);
  INFO("never set aside: " << stuck.tracked_in_second << " of 90 frames of the second place tracked");
  CHECK(stuck.set_aside.empty());
  CHECK(stuck.tracked_in_second == 0);
}

TEST_CASE("A map that relocalisation cannot find is set aside with its trajectory, and a new map tracks on",
          "[system][maps]") {
  Trajectory first_truth, second_truth;
  const SetAsideOutcome atlas = carried_away(0.5, first_truth, second_truth);
  INFO("set aside after 0.5 s: " << atlas.set_aside.size() << " maps set aside, " << atlas.tracked_in_second
                                 << " of 90 frames of the second place tracked");
  REQUIRE(atlas.set_aside.size() == 1);
  CHECK(atlas.new_map_frames == 1);
  const SetAsideMap& old = atlas.set_aside.front();
  // Each map in its own frame: the first place's frames against its ground truth, the new map's against
  // the second's, each after its own Sim3 (and each under 1 % of its path, the static world's bound).
  const AteResult old_ate = compute_ate(first_truth, old.trajectory);
  const AteResult new_ate = compute_ate(second_truth, atlas.current);
  INFO("first map: " << old.trajectory.size() << " frames, " << old.keyframes << " keyframes, ATE " << old_ate.error.rmse
                     << " over a path of " << path_length(first_truth) << "; new map: " << atlas.current.size()
                     << " frames, ATE " << new_ate.error.rmse << " over " << path_length(second_truth));
  CHECK(old.trajectory.size() >= 55);
  CHECK(old.keyframes >= 5);
  CHECK(old.keyframe_trajectory.size() == old.keyframes);
  CHECK(old_ate.error.rmse < 0.01 * path_length(first_truth));
  // 15 frames lost before the map is set aside, a few more to initialise: the rest must track.
  CHECK(atlas.tracked_in_second >= 60);
  CHECK(new_ate.error.rmse < 0.01 * path_length(second_truth));
  CHECK(atlas.current.front().timestamp > first_truth.back().timestamp);
}
