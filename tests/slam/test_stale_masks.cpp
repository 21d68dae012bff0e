#include <catch2/catch.hpp>
#include <vector>

#include "../support/small_worlds.hpp"
#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/reject/mask_rejector.hpp"
#include "maskslam/segment/ground_truth.hpp"
#include "maskslam/segment/with_fallback.hpp"
#include "maskslam/sim/synthetic_sequence.hpp"
#include "maskslam/sim/world.hpp"
#include "maskslam/slam/system.hpp"

using namespace maskslam;

namespace {

// The ground-truth masks, noting the frames they are asked for.
struct NotingSegmenter {
  GroundTruthMasks masks;
  std::vector<double>* asked = nullptr;
  cv::Mat segment(const SegmentationInput& input) {
    asked->push_back(input.timestamp);
    return masks.segment(input);
  }
};

struct StaleOutcome {
  std::vector<TrackResult> results;
  std::vector<double> primary;   // timestamps the primary segmenter saw
  std::vector<double> fallback;  // and the fallback
};

// Masks every 30th frame at 30 fps: the carried masks reach 29 frames (0.97 s), past the 0.5 s bound.
constexpr int kEvery = 30;

SystemOptions config_for(const World& world, double max_age) {
  SystemOptions config = test_support::deterministic_config(world);
  config.segment_every = kEvery;
  config.max_mask_age_s = max_age;
  return config;
}

template <class Slam>
void drive(Slam& slam, const World& world, StaleOutcome& outcome) {
  SyntheticSequence sequence(world);
  while (auto frame = sequence.next()) outcome.results.push_back(slam.track(*frame));
  slam.finish();
}

StaleOutcome run_without_fallback(const World& world, double max_age) {
  StaleOutcome outcome;
  System<NotingSegmenter, MaskRejector, CeresBackend> slam(world.camera(), config_for(world, max_age),
                                                           NotingSegmenter{{}, &outcome.primary});
  drive(slam, world, outcome);
  return outcome;
}

StaleOutcome run_with_fallback(const World& world, double max_age) {
  StaleOutcome outcome;
  using Segmenter = WithFallback<NotingSegmenter, NotingSegmenter>;
  System<Segmenter, MaskRejector, CeresBackend> slam(
      world.camera(), config_for(world, max_age),
      Segmenter(NotingSegmenter{{}, &outcome.primary}, NotingSegmenter{{}, &outcome.fallback}));
  drive(slam, world, outcome);
  return outcome;
}

}  // namespace

TEST_CASE("A carried mask older than max_mask_age_s is grown, or replaced by the fallback's, and says so",
          "[system][carrier]") {
  const World world = make_world("endoscope", test_support::small_world(75, true, 5));
  // Independent of the System: the frame's age since its segmented frame, in frame time against the bound.
  const auto expected_age = [&](std::size_t i) { return int(i % kEvery); };
  const auto stale = [&](std::size_t i) {
    return world.timestamp(int(i)) - world.timestamp(int(i) - expected_age(i)) > 0.5;
  };

  SECTION("without a fallback the stale mask grows, and the frames say so") {
    const StaleOutcome grown = run_without_fallback(world, 0.5);
    REQUIRE(grown.results.size() == 75);
    CHECK(grown.primary.size() == 3);
    int stale_frames = 0;
    for (std::size_t i = 0; i < grown.results.size(); ++i) {
      const TrackResult& r = grown.results[i];
      INFO("frame " << i << ": age " << r.mask_age_frames << ", " << to_string(r.mask_source));
      CHECK(r.mask_age_frames == expected_age(i));
      const MaskSource expected = expected_age(i) == 0 ? MaskSource::Segmented
                                  : stale(i)           ? MaskSource::StaleGrown
                                                       : MaskSource::Carried;
      CHECK(r.mask_source == expected);
      stale_frames += r.mask_source == MaskSource::StaleGrown;
    }
    // Ages 16..29 of the first two cycles; the third (frames 60..74) ends at age 14.
    CHECK(stale_frames == 28);
    // The grown mask rejects more: more corners masked in extraction than on the same frames with the bound off.
    const StaleOutcome unbounded = run_without_fallback(world, 0.0);
    long grown_masked = 0, unbounded_masked = 0;
    for (std::size_t i = 0; i < grown.results.size(); ++i) {
      CHECK(unbounded.results[i].mask_source != MaskSource::StaleGrown);
      if (!stale(i)) continue;
      grown_masked += grown.results[i].corners_masked;
      unbounded_masked += unbounded.results[i].corners_masked;
    }
    INFO("corners masked on the stale frames: " << grown_masked << " grown, " << unbounded_masked
                                                    << " carried as they were");
    CHECK(grown_masked > unbounded_masked);
  }
  SECTION("with a fallback, the fallback masks exactly the stale frames, and the run repeats") {
    const StaleOutcome fallback = run_with_fallback(world, 0.5);
    const StaleOutcome again = run_with_fallback(world, 0.5);
    REQUIRE(fallback.results.size() == 75);
    CHECK(fallback.primary.size() == 3);
    std::vector<double> stale_times;
    for (std::size_t i = 0; i < fallback.results.size(); ++i) {
      const TrackResult& r = fallback.results[i];
      if (stale(i)) {
        stale_times.push_back(world.timestamp(int(i)));
        CHECK(r.mask_source == MaskSource::Fallback);
        CHECK(r.mask_age_frames == 0);
        CHECK(r.mask_age_s == 0.0);
      } else {
        CHECK(r.mask_source != MaskSource::Fallback);
      }
      REQUIRE(again.results[i].T_world_camera.has_value() == r.T_world_camera.has_value());
      if (r.T_world_camera) CHECK(again.results[i].T_world_camera->translation() == r.T_world_camera->translation());
    }
    CHECK(fallback.fallback == stale_times);
  }
}
