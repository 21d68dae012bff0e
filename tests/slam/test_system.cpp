#include <algorithm>
#include <catch2/catch.hpp>
#include <limits>
#include <map>
#include <optional>
#include <vector>
#include <opencv2/imgproc.hpp>

#include "../support/small_worlds.hpp"
#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/error.hpp"
#include "maskslam/eval/ate.hpp"
#include "maskslam/reject/mask_rejector.hpp"
#include "maskslam/reject/no_rejector.hpp"
#include "maskslam/segment/ground_truth.hpp"
#include "maskslam/segment/no_segmenter.hpp"
#include "maskslam/sim/synthetic_sequence.hpp"
#include "maskslam/slam/system.hpp"

using namespace maskslam;

namespace {

struct RunSummary {
  Trajectory trajectory;
  Trajectory ground_truth;
  std::size_t frames = 0;
  std::size_t tracked_after_init = 0;
  std::size_t frames_after_init = 0;
  double path_length = 0.0;
};

using test_support::deterministic_config;
using test_support::small_world;

// With `masks_from`, the images are `options`' world's and the masks that world's: run on a static world
// with a dynamic world's masks, that is the dynamic world's twin (the same scene with nothing moving).
template <class R>
RunSummary run(const std::string& kind, const WorldOptions& options, int n_features = 600,
               std::size_t max_frames = std::numeric_limits<std::size_t>::max(), const SystemOptions& preset = {},
               const std::optional<WorldOptions>& masks_from = std::nullopt) {
  const World world = make_world(kind, options);
  System<GroundTruthMasks, R, CeresBackend> slam(world.camera(), deterministic_config(world, n_features, preset));
  SyntheticSequence sequence(world);
  std::optional<SyntheticSequence> masks;
  if (masks_from) masks.emplace(make_world(kind, *masks_from));
  RunSummary summary;
  bool initialised = false;
  while (summary.frames < max_frames) {
    auto frame = sequence.next();
    if (!frame) break;
    if (masks) frame->mask = masks->next().value().mask;
    const TrackResult result = slam.track(*frame);
    ++summary.frames;
    initialised = initialised || result.state == TrackingState::Ok;
    if (initialised) {
      ++summary.frames_after_init;
      summary.tracked_after_init += result.state == TrackingState::Ok;
    }
  }
  slam.finish();
  summary.trajectory = slam.trajectory();
  summary.ground_truth = world.trajectory();
  summary.ground_truth.resize(std::min(summary.ground_truth.size(), summary.frames));
  for (std::size_t i = 1; i < summary.ground_truth.size(); ++i) {
    summary.path_length += (summary.ground_truth[i].T_world_camera.translation() -
                            summary.ground_truth[i - 1].T_world_camera.translation())
                               .norm();
  }
  return summary;
}

double ate_rmse(const RunSummary& run) { return compute_ate(run.ground_truth, run.trajectory).error.rmse; }

}  // namespace

TEST_CASE("Static endoscope world: every frame tracked after initialisation, ATE under 1% of the path", "[system][accuracy]") {
  const RunSummary summary = run<MaskRejector>("endoscope", small_world(90, false));
  INFO("tracked " << summary.tracked_after_init << " of " << summary.frames_after_init);
  CHECK(summary.frames_after_init >= 80);
  CHECK(summary.tracked_after_init == summary.frames_after_init);
  const double rmse = ate_rmse(summary);
  INFO("ATE " << rmse << " over a path of " << summary.path_length);
  CHECK(rmse < 0.01 * summary.path_length);
}

TEST_CASE("Dynamic endoscope world: masking the instruments lowers the ATE by 60% at least", "[system][accuracy]") {
  const WorldOptions options = small_world(90, true);
  const RunSummary masked = run<MaskRejector>("endoscope", options);
  const RunSummary unmasked = run<NoRejector>("endoscope", options);
  const double masked_rmse = ate_rmse(masked);
  const double unmasked_rmse = ate_rmse(unmasked);
  INFO("ATE masked " << masked_rmse << ", unmasked " << unmasked_rmse << ", path " << masked.path_length);
  CHECK(masked.tracked_after_init == masked.frames_after_init);
  CHECK(masked_rmse < 0.01 * masked.path_length);
  // Measured: masked 0.00017, unmasked 0.00198 (91 % lower), path 0.0355.
  CHECK(masked_rmse <= 0.4 * unmasked_rmse);
}

TEST_CASE("Underwater world with masked fish: the map keeps its geometry", "[system][accuracy]") {
  // The fish swim in a band across the middle of the image, so the mask leaves mostly the near seabed.
  // Points triangulated there at low parallax once drove a runaway: the camera pitched about 0.5 degrees
  // a frame and the trajectory shrank (ATE 0.138 on this path with ORB-SLAM's initialiser parallax).
  // The first 150 frames of docs/slam.md's 600-frame world, at ORB-SLAM's own resolution and feature
  // budget: at 600 features the runaway still wins.
  WorldOptions options;
  options.seed = 11;
  const RunSummary masked = run<MaskRejector>("underwater", options, 1000, 150);
  const double rmse = ate_rmse(masked);
  INFO("ATE " << rmse << " over a path of " << masked.path_length);
  CHECK(masked.tracked_after_init == masked.frames_after_init);
  // Measured: 0.0110 over 2.48.
  CHECK(rmse < 0.01 * masked.path_length);
}

TEST_CASE("Driving world: masking the traffic keeps the road's geometry, the traffic alone drags it away", "[system][accuracy]") {
  const WorldOptions options = small_world(150, true);
  const std::size_t all_frames = std::numeric_limits<std::size_t>::max();
  const RunSummary masked = run<MaskRejector>("driving", options, 600, all_frames, driving_options());
  const RunSummary unmasked = run<NoRejector>("driving", options, 600, all_frames, driving_options());
  const double masked_rmse = ate_rmse(masked);
  const double unmasked_rmse = ate_rmse(unmasked);
  INFO("ATE masked " << masked_rmse << ", unmasked " << unmasked_rmse << ", path " << masked.path_length);
  INFO("masked: tracked " << masked.tracked_after_init << " of " << masked.frames_after_init);
  CHECK(masked.frames_after_init >= 140);
  CHECK(masked.tracked_after_init == masked.frames_after_init);
  // Measured: masked 0.698 (94 % lower), unmasked 11.3, path 44.7 (0.604 and 11.0 before driving_options()'s
  // keyframe rule went from 0.5 to 0.8, which halved the masked ATE summed over six seeds at 640x480). At
  // 320x240 even the static world ends at 0.38 % of its path (driving-slam, 1000 features), so the bound is
  // 2 %, not the 1 % of 640x480.
  CHECK(masked_rmse < 0.02 * masked.path_length);
  CHECK(masked_rmse <= 0.2 * unmasked_rmse);
}

TEST_CASE("Filling the mask closes the leak: the masked instruments cost no more than the view they hide",
          "[system][accuracy]") {
  // The twin is the static world under the dynamic world's masks: the view the mask leaves, nothing moving.
  // Without the fill, orientation and descriptors near an instrument read its pixels, and the masked run
  // lost against its twin; with it, what lies under the mask reaches no feature. Seed 68 was not among the
  // seeds the default was chosen on (61-66).
  WorldOptions dynamic = small_world(150, true);
  dynamic.seed = 68;
  WorldOptions still = dynamic;
  still.moving_objects = false;
  const auto all = std::numeric_limits<std::size_t>::max();
  SystemOptions filled;
  filled.extractor.mask_fill = true;
  const double twin = ate_rmse(run<MaskRejector>("endoscope", still, 600, all, filled, dynamic));
  const double masked = ate_rmse(run<MaskRejector>("endoscope", dynamic, 600, all, filled));
  const double twin_unfilled = ate_rmse(run<MaskRejector>("endoscope", still, 600, all, {}, dynamic));
  const double masked_unfilled = ate_rmse(run<MaskRejector>("endoscope", dynamic, 600, all, {}));
  INFO("ATE filled: twin " << twin << ", masked " << masked << "; unfilled: twin " << twin_unfilled << ", masked "
                           << masked_unfilled);
  // Measured: filled 0.000119 and 0.000107 (0.90x); unfilled 0.000135 and 0.000256 (1.89x).
  CHECK(masked_unfilled >= 1.6 * twin_unfilled);
  CHECK(masked <= 1.25 * twin);
  CHECK(masked <= 0.6 * masked_unfilled);
}

TEST_CASE("A deterministic run is bit-for-bit repeatable, whatever OpenCV's thread count", "[system]") {
  // OpenCV's worker pool is the process's setting, which SystemOptions::deterministic leaves to the caller.
  const WorldOptions options = small_world(40, true);
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const RunSummary a = run<MaskRejector>("endoscope", options);
  cv::setNumThreads(2);
  const RunSummary b = run<MaskRejector>("endoscope", options);
  cv::setNumThreads(threads);
  REQUIRE(a.trajectory.size() == b.trajectory.size());
  REQUIRE(!a.trajectory.empty());
  for (std::size_t i = 0; i < a.trajectory.size(); ++i) {
    REQUIRE(a.trajectory[i].timestamp == b.trajectory[i].timestamp);
    REQUIRE(a.trajectory[i].T_world_camera.matrix() == b.trajectory[i].T_world_camera.matrix());
  }
}

TEST_CASE("System rejects malformed images, and frames after finish(), with InputError", "[system]") {
  const World world = make_world("endoscope", small_world(3, false));
  System<NoSegmenter, NoRejector, CeresBackend> slam(world.camera(), deterministic_config(world));
  const cv::Mat good = world.render(0).image;
  CHECK_THROWS_AS(slam.track(cv::Mat(), 0.0), InputError);
  CHECK_THROWS_AS(slam.track(cv::Mat(240, 320, CV_32FC1, cv::Scalar(0.5)), 0.0), InputError);
  CHECK_THROWS_AS(slam.track(cv::Mat(100, 100, CV_8UC3, cv::Scalar(0)), 0.0), InputError);
  CHECK_THROWS_AS(slam.track(good, std::nan("")), InputError);
  CHECK_NOTHROW(slam.track(good, 1.0));
  CHECK_THROWS_AS(slam.track(good, 1.0), InputError);
  slam.finish();
  CHECK_THROWS_WITH(slam.track(good, 2.0), Catch::Contains("finish() was called"));
  PinholeCamera broken = world.camera();
  broken.fx = -1;
  CHECK_THROWS_AS((System<NoSegmenter, NoRejector, CeresBackend>(broken, deterministic_config(world))), InputError);
}

TEST_CASE("System rejects an out-of-range configuration or a missing vocabulary with InputError naming it", "[system]") {
  const World world = make_world("endoscope", small_world(3, false));
  using Slam = System<NoSegmenter, NoRejector, CeresBackend>;
  const auto message_for = [&](auto&& change) {
    SystemOptions config = deterministic_config(world);
    change(config);
    try {
      Slam slam(world.camera(), config);
    } catch (const InputError& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  using Catch::Matchers::Contains;
  // The initialisation's doubled budget is capped at the extractor's maximum instead of refused.
  CHECK(message_for([](SystemOptions& c) { c.extractor.n_features = kMaxOrbFeatures; }) == "no error");
  CHECK_THAT(message_for([](SystemOptions& c) { c.mapper.max_parallax_cosine = std::nan(""); }),
             Contains("mapper.max_parallax_cosine must be in (0, 1], got nan"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.mapper.max_parallax_cosine = 1.5; }),
             Contains("mapper.max_parallax_cosine"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.tracker.min_pose_inliers = 3; }),
             Contains("tracker.min_pose_inliers must be >= 4, got 3"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.tracker.keyframe_tracked_ratio = 0; }),
             Contains("tracker.keyframe_tracked_ratio"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.tracker.falling_keyframe_ratio = 1.5; }),
             Contains("tracker.falling_keyframe_ratio must be in [0, 1], got 1.5"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.tracker.scarce_keyframe_tracked = -1; }),
             Contains("tracker.scarce_keyframe_tracked must be >= 0, got -1"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.tracker.redundant_keyframe_skip_ratio = 1.5; }),
             Contains("tracker.redundant_keyframe_skip_ratio must be in [0, 1], got 1.5"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.tracker.new_map_after_lost_seconds = -1; }),
             Contains("tracker.new_map_after_lost_seconds must be >= 0 and finite, got -1"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.tracker.local_map_match_ratio = 0; }),
             Contains("tracker.local_map_match_ratio must be in (0, 1], got 0"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.tracker.init_match_ratio = 1.5f; }),
             Contains("tracker.init_match_ratio must be in (0, 1], got 1.5"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.tracker.relocalisation_match_ratio = std::nanf(""); }),
             Contains("tracker.relocalisation_match_ratio"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.max_mask_age_s = -0.1; }), Contains("max_mask_age_s"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.max_mask_age_s = std::nan(""); }), Contains("max_mask_age_s"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.max_mask_age_s = std::numeric_limits<double>::infinity(); }),
             Contains("max_mask_age_s"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.stale_mask_grow = 65; }), Contains("stale_mask_grow"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.stale_mask_grow = -1; }), Contains("stale_mask_grow"));
  CHECK(message_for([](SystemOptions& c) { c.max_mask_age_s = 0.0; }) == "no error");
  CHECK_THAT(message_for([](SystemOptions& c) { c.mapper.local_window = 0; }), Contains("mapper.local_window"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.loop.min_sim3_inliers = 2; }),
             Contains("loop.min_sim3_inliers must be >= 3, got 2"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.loop.max_candidates = 0; }),
             Contains("loop.max_candidates must be >= 1, got 0"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.loop.max_correction_ratio = std::nan(""); }),
             Contains("loop.max_correction_ratio"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.fps = std::numeric_limits<double>::infinity(); }),
             Contains("fps must be finite and > 0"));
  CHECK_THAT(message_for([](SystemOptions& c) { c.vocabulary_path = "/nonexistent/orb_vocabulary.bin"; }),
             Contains("cannot open the vocabulary file") && Contains("/nonexistent/orb_vocabulary.bin"));
  CHECK(message_for([](SystemOptions&) {}) == "no error");
  CHECK(message_for([](SystemOptions& c) { c = driving_options(); }) == "no error");
}

TEST_CASE("A frame tracking fewer points than scarce_keyframe_tracked gets a keyframe inside the spacing", "[system]") {
  const World world = make_world("endoscope", small_world(60, false));
  // The frames after initialisation that made a keyframe, with a ten-frame spacing and the relative urgent
  // rule off, so that only the scarce rule can shorten the spacing.
  const auto keyframe_frames = [&](int scarce) {
    SystemOptions config = deterministic_config(world);
    config.tracker.min_frames_between_keyframes = 10;
    config.tracker.urgent_keyframe_ratio = 0.0;
    config.tracker.scarce_keyframe_tracked = scarce;
    System<NoSegmenter, NoRejector, CeresBackend> slam(world.camera(), config);
    SyntheticSequence sequence(world);
    std::vector<int> made;
    int tracked = 0;
    int tracked_with_enough = 0;
    for (int index = 0; auto frame = sequence.next(); ++index) {
      const TrackResult result = slam.track(*frame);
      if (result.state != TrackingState::Ok) continue;
      // The first tracked frame is the initialisation's second keyframe.
      if (tracked++ == 0) continue;
      tracked_with_enough += result.tracked_points > config.tracker.min_keyframe_tracked;
      if (result.new_keyframe) made.push_back(index);
    }
    CHECK(tracked >= 50);
    return std::pair{made, tracked_with_enough};
  };
  const auto [spaced, spaced_tracked] = keyframe_frames(0);
  INFO("keyframes at frames " << Catch::Detail::stringify(spaced));
  REQUIRE(spaced.size() >= 2);
  for (std::size_t i = 1; i < spaced.size(); ++i) CHECK(spaced[i] - spaced[i - 1] >= 10);
  // Every frame tracks fewer than a million points, so each one that tracks more than min_keyframe_tracked
  // makes a keyframe, spacing or not. (No keyframe is made soon after a relocalisation, but the static world
  // never loses track; a frame whose reference keyframe was culled makes one whatever it tracks.)
  const auto [every, every_tracked] = keyframe_frames(1'000'000);
  CHECK(every.size() == std::size_t(every_tracked));
  CHECK(every.size() > 4 * spaced.size());
}

TEST_CASE("Redundant keyframes are skipped on revisits only: along an open path the run is bit for bit the same",
          "[system]") {
  // Slow exploration looks redundant too: on the underwater open path most frames that would make a keyframe
  // track points each seen by three keyframes, and skipping them doubled the ATE (docs/slam.md). A skip ratio
  // of 0.01 skips every such frame the revisit test lets through, so any frame it took for a revisit would show.
  const World world = make_world("underwater", small_world(150, true));
  std::vector<RenderedFrame> frames;
  for (int i = 0; i < world.options().frames; ++i) frames.push_back(world.render(i));
  const auto run = [&](double skip_ratio) {
    SystemOptions config = deterministic_config(world);
    config.tracker.redundant_keyframe_skip_ratio = skip_ratio;
    System<GroundTruthMasks, MaskRejector, CeresBackend> slam(world.camera(), config);
    std::size_t keyframes = 0;
    for (const RenderedFrame& frame : frames) {
      keyframes += slam.track(frame.image, frame.timestamp, &frame.mask).new_keyframe;
    }
    slam.finish();
    return std::pair{slam.trajectory(), keyframes};
  };
  const auto [off, off_keyframes] = run(0.0);
  const auto [eager, eager_keyframes] = run(0.01);
  INFO(off_keyframes << " keyframes without the rule, " << eager_keyframes << " with it");
  CHECK(off_keyframes > 10);
  CHECK(eager_keyframes == off_keyframes);
  REQUIRE(eager.size() == off.size());
  for (std::size_t i = 0; i < off.size(); ++i) CHECK(eager[i].T_world_camera.matrix() == off[i].T_world_camera.matrix());
}

TEST_CASE("TrackResult reports the local map a frame was tracked against", "[system]") {
  const World world = make_world("endoscope", small_world(60, false));
  System<NoSegmenter, NoRejector, CeresBackend> slam(world.camera(), deterministic_config(world));
  SyntheticSequence sequence(world);
  std::vector<TrackResult> results;
  std::vector<std::size_t> keyframes_before, points_before;
  while (auto frame = sequence.next()) {
    keyframes_before.push_back(slam.map().keyframe_count());
    points_before.push_back(slam.map().point_count());
    results.push_back(slam.track(*frame));
  }
  const auto first = std::find_if(results.begin(), results.end(),
                                  [](const TrackResult& r) { return r.state == TrackingState::Ok; });
  REQUIRE(first != results.end());
  // The frame that completes initialisation is tracked by the two-view reconstruction, not against a local map.
  CHECK(first->local_keyframes == 0);
  const std::size_t next = std::size_t(first - results.begin()) + 1;
  REQUIRE(next < results.size());
  REQUIRE(results[next].state == TrackingState::Ok);
  // The next frame sees a map of the two initial keyframes, both observing every point: both are local.
  REQUIRE(keyframes_before[next] == 2);
  CHECK(results[next].local_keyframes == 2);
  int searched = 0;
  for (std::size_t i = next; i < results.size(); ++i) {
    if (results[i].state != TrackingState::Ok) continue;
    INFO("frame " << i);
    CHECK(results[i].local_keyframes >= 1);
    CHECK(std::size_t(results[i].local_keyframes) <= std::min(Tracker::kMaxLocalKeyframes, keyframes_before[i]));
    CHECK(std::size_t(results[i].local_points_in_view) <= points_before[i]);
    searched += results[i].local_points_in_view > 0;
  }
  CHECK(searched >= 40);
}

TEST_CASE("Blank and fully masked frames report a state instead of throwing, and tracking recovers", "[system]") {
  const World world = make_world("endoscope", small_world(70, false));
  System<GroundTruthMasks, MaskRejector, CeresBackend> slam(world.camera(), deterministic_config(world));
  SyntheticSequence sequence(world);
  const cv::Mat everything(240, 320, CV_8UC1, cv::Scalar(255));
  std::map<int, TrackResult> results;
  int index = 0;
  while (auto frame = sequence.next()) {
    if (index == 0) {
      // Every keypoint rejected: initialisation cannot even start.
      results[index] = slam.track(frame->image, frame->timestamp, &everything);
    } else if (index >= 40 && index < 43) {
      results[index] = slam.track(cv::Mat(240, 320, CV_8UC3, cv::Scalar(0, 0, 0)), frame->timestamp, &everything);
    } else {
      results[index] = slam.track(*frame);
    }
    ++index;
  }
  CHECK(results[0].state == TrackingState::Initializing);
  CHECK(results[0].keypoints_extracted == 0);
  CHECK_FALSE(results[0].reason.empty());
  CHECK(results[39].state == TrackingState::Ok);
  for (int i = 40; i < 43; ++i) {
    CHECK(results[i].state == TrackingState::Lost);
    CHECK_FALSE(results[i].reason.empty());
    CHECK(results[i].local_keyframes == 0);
  }
  // Relocalisation against the map brings tracking back once images return.
  int recovered = 0;
  for (int i = 43; i < 70; ++i) recovered += results[i].state == TrackingState::Ok;
  CHECK(recovered >= 20);
  CHECK(results[69].state == TrackingState::Ok);
}

TEST_CASE("A kidnapped camera relocalises against the keyframes of a place it left long ago", "[system]") {
  // 70 frames along the path, a black frame, then the camera is back at frames 15..40: only relocalisation
  // through the keyframe database can find that place, the motion model points 30 to 55 frames ahead.
  const World world = make_world("endoscope", small_world(90, false));
  System<GroundTruthMasks, MaskRejector, CeresBackend> slam(world.camera(), deterministic_config(world));
  Trajectory ground_truth;
  const auto track = [&](int index, double timestamp) {
    const RenderedFrame frame = world.render(index);
    ground_truth.push_back({timestamp, frame.T_world_camera});
    return slam.track(frame.image, timestamp, &frame.mask).state;
  };
  for (int i = 0; i < 70; ++i) track(i, world.timestamp(i));
  const double black_time = world.timestamp(70);
  const cv::Mat black(240, 320, CV_8UC3, cv::Scalar(0, 0, 0));
  const cv::Mat nothing_masked(240, 320, CV_8UC1, cv::Scalar(0));
  const TrackResult lost = slam.track(black, black_time, &nothing_masked);
  INFO(lost.reason);
  REQUIRE(lost.state == TrackingState::Lost);
  std::vector<TrackingState> after;
  for (int i = 15; i <= 40; ++i) after.push_back(track(i, black_time + world.timestamp(i - 14)));
  slam.finish();
  CHECK(after[0] == TrackingState::Ok);
  const auto tracked = std::count(after.begin(), after.end(), TrackingState::Ok);
  CHECK(tracked == std::ptrdiff_t(after.size()));
  // The revisited poses must sit where the first pass put that stretch of path: one Sim3 for all frames.
  const AteResult ate = compute_ate(ground_truth, slam.trajectory());
  double path = 0.0;
  for (int i = 1; i < 70; ++i) {
    path += (world.T_world_camera(i).translation() - world.T_world_camera(i - 1).translation()).norm();
  }
  INFO("ATE " << ate.error.rmse << " over " << ate.n << " frames, path " << path);
  CHECK(ate.n >= 90);
  CHECK(ate.error.rmse < 0.01 * path);
}
