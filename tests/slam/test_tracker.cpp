#include <catch2/catch.hpp>
#include <future>
#include <vector>

#include "../support/small_worlds.hpp"
#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/place/vocabulary.hpp"
#include "maskslam/sim/world.hpp"
#include "maskslam/slam/local_mapper.hpp"
#include "maskslam/slam/system.hpp"
#include "maskslam/slam/tracker.hpp"

using namespace maskslam;

TEST_CASE("A frame becomes a keyframe under the lock it was tracked with, so no correction lands in between",
          "[tracker]") {
  // The mapper thread's loop correction takes the map lock; were it free between tracking a frame and
  // inserting its keyframe, the keyframe would keep the pose from before the correction.
  const WorldOptions options = test_support::small_world(40, false);
  const World world = make_world("endoscope", options);
  const SystemOptions config = test_support::deterministic_config(world);
  const Vocabulary vocabulary = Vocabulary::load(default_vocabulary_path());
  Map map(config.extractor.scale_factor, config.extractor.n_levels, &vocabulary);
  CeresBackend backend;
  Tracker tracker(map, world.camera(), config, BackendRef(backend));
  LocalMapper mapper(map, world.camera(), config.mapper, BackendRef(backend));
  OrbExtractor extractor(config.extractor);

  std::vector<bool> locked_at_insertion;
  const auto insert = [&](const Frame& frame) {
    // Another thread must find the map taken (try_lock on the owning thread would be undefined).
    locked_at_insertion.push_back(!std::async(std::launch::async, [&] {
                                     const bool free = map.mutex().try_lock();
                                     if (free) map.mutex().unlock();
                                     return free;
                                   }).get());
    return mapper.insert_keyframe(frame);
  };
  for (int i = 0; i < options.frames; ++i) {
    const RenderedFrame rendered = world.render(i);
    const OrbFeatures features = extractor.extract(rendered.image, cv::Mat());
    Frame frame = detail::build_frame(rendered.image, features, std::vector<bool>(features.keypoints.size(), true),
                                      world.camera(), std::uint64_t(i), world.timestamp(i));
    const TrackResult result = tracker.track(frame, true, insert);
    REQUIRE(result.new_keyframe == result.keyframe.has_value());
    if (result.keyframe) {
      {
        std::lock_guard lock(map.mutex());
        CHECK(map.keyframe(*result.keyframe).T_camera_world.translation() == frame.T_camera_world.translation());
      }
      mapper.map_keyframe(*result.keyframe);
    }
  }
  INFO(locked_at_insertion.size() << " keyframes inserted while tracking, beside the two of initialisation");
  REQUIRE(locked_at_insertion.size() >= 3);
  for (bool locked : locked_at_insertion) CHECK(locked);
}
