#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <future>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "../support/process_threads.hpp"
#include "../support/small_worlds.hpp"
#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/eval/ate.hpp"
#include "maskslam/reject/mask_rejector.hpp"
#include "maskslam/segment/ground_truth.hpp"
#include "maskslam/slam/system.hpp"

using namespace maskslam;

namespace {

using test_support::deterministic_config;
using test_support::small_world;

// CeresBackend that checks, before each pose-graph solve, whether another thread can take the map: the
// loop closer must release it while the essential graph solves, so the tracker goes on meanwhile.
struct MapFreeDuringSolveBackend : CeresBackend {
  struct Probe {
    std::mutex* map_mutex = nullptr;
    std::atomic<int> solves{0};
    std::atomic<int> solves_with_map_free{0};
  };
  std::shared_ptr<Probe> probe = std::make_shared<Probe>();

  PoseGraphSummary optimize_pose_graph(PoseGraphProblem& graph) {
    ++probe->solves;
    // Tried for up to 5 s: the tracker holds the map for one frame at a time, never for seconds.
    const bool free = std::async(std::launch::async, [mutex = probe->map_mutex] {
                        for (int attempt = 0; attempt < 5000; ++attempt) {
                          if (mutex->try_lock()) {
                            mutex->unlock();
                            return true;
                          }
                          std::this_thread::sleep_for(std::chrono::milliseconds(1));
                        }
                        return false;
                      }).get();
    probe->solves_with_map_free += free;
    return CeresBackend::optimize_pose_graph(graph);
  }
};

struct LoopRun {
  Trajectory trajectory;
  Trajectory keyframes;
  Trajectory ground_truth;
  std::size_t tracked_after_init = 0;
  std::size_t frames_after_init = 0;
  int second_lap_tracked = 0;
  std::vector<LoopClosure> loops;
  int graph_solves = 0;
  int graph_solves_with_map_free = 0;
  double longest_track_ms = 0.0;
  /// The map's keyframes when each lap of drive_laps() began, and at the end.
  std::vector<std::size_t> keyframes_at_lap;
  /// Of the map points that the last lap's keyframes observe, the share that earlier laps' keyframes observe too.
  double last_lap_old_points = 0.0;
};

struct Shot {
  cv::Mat image;
  cv::Mat mask;
  SE3d T_world_camera;
};

// The endoscope world's closed circuit with instruments, masked, then the start of a second lap: the camera
// sees the first frames' tissue again, which only a loop closure ties to the drifted map. No image is shown
// twice: the second lap is rendered afresh, the camera 1.5 mm beside its first pass, the instruments moving
// at another pace, other sensor noise; only the tissue is the same.
class Circuit {
 public:
  static constexpr int kLap = 300;
  static constexpr int kSecondLap = 40;

  Circuit() : world_(make_world("endoscope", lap_options(false))), lap_(kLap) {
    const World second = make_world("endoscope", lap_options(true));
    for (int i = 0; i < kLap; ++i) shots_.push_back(shot(world_.render(i)));
    for (int i = 0; i < kSecondLap; ++i) shots_.push_back(shot(second.render(i)));
    measure_lap();
  }
  // One lap of the given endoscope circuit and nothing more, for drive_laps().
  explicit Circuit(const WorldOptions& lap) : world_(make_world("endoscope", lap)), lap_(lap.frames) {
    for (int i = 0; i < lap_; ++i) shots_.push_back(shot(world_.render(i)));
    measure_lap();
  }

  double lap_length() const { return lap_length_; }
  // The last second of the first lap: the start comes back into view.
  double start_in_view() const { return world_.timestamp(lap_ - 30); }

  LoopRun drive(bool loop_closing, bool deterministic, const SystemOptions& preset = {}) const {
    return run(loop_closing, deterministic, preset, kLap + kSecondLap, [&](int k) { return shots_[std::size_t(k)]; });
  }

  // The first lap driven `laps` times over, deterministically.
  LoopRun drive_laps(int laps, const SystemOptions& preset) const {
    return run(true, true, preset, laps * lap_, [&](int k) { return shots_[std::size_t(k % lap_)]; });
  }

 private:
  template <typename ShotOf>
  LoopRun run(bool loop_closing, bool deterministic, const SystemOptions& preset, int frames, ShotOf shot_of) const {
    SystemOptions config = deterministic_config(world_, 1000, preset);
    config.loop.enabled = loop_closing;
    config.deterministic = deterministic;
    System<GroundTruthMasks, MaskRejector, MapFreeDuringSolveBackend> slam(world_.camera(), config);
    const auto probe = slam.backend().probe;
    probe->map_mutex = &slam.map().mutex();
    LoopRun run;
    for (int k = 0; k < frames; ++k) {
      if (k % lap_ == 0) run.keyframes_at_lap.push_back(keyframe_count(slam));
      const Shot frame = shot_of(k);
      const double timestamp = world_.timestamp(k);
      run.ground_truth.push_back({timestamp, frame.T_world_camera});
      const auto start = std::chrono::steady_clock::now();
      const TrackResult result = slam.track(frame.image, timestamp, &frame.mask);
      const std::chrono::duration<double, std::milli> took = std::chrono::steady_clock::now() - start;
      run.longest_track_ms = std::max(run.longest_track_ms, took.count());
      run.tracked_after_init += result.state == TrackingState::Ok;
      run.frames_after_init += run.tracked_after_init > 0;
      run.second_lap_tracked += k >= lap_ && result.state == TrackingState::Ok;
    }
    slam.finish();
    run.keyframes_at_lap.push_back(keyframe_count(slam));
    run.last_lap_old_points = old_point_share(slam.map(), world_.timestamp((frames - 1) / lap_ * lap_));
    run.loops = slam.loop_closer().closures();
    run.trajectory = slam.trajectory();
    run.keyframes = slam.keyframe_trajectory();
    run.graph_solves = probe->solves;
    run.graph_solves_with_map_free = probe->solves_with_map_free;
    return run;
  }

  template <typename Slam>
  static std::size_t keyframe_count(const Slam& slam) {
    std::lock_guard lock(slam.map().mutex());
    return slam.map().keyframe_count();
  }

  // Of the points the keyframes from `since` on observe, the share that a keyframe from before also observes.
  static double old_point_share(const Map& map, double since) {
    std::size_t points = 0, old = 0;
    for (const auto& [id, keyframe] : map.keyframes()) {
      if (keyframe.timestamp < since) continue;
      for (MapPointId point : keyframe.map_points) {
        if (point == kNoMapPoint || !map.has_point(point)) continue;
        ++points;
        const auto& seen_by = map.point(point).observations;
        old += std::any_of(seen_by.begin(), seen_by.end(),
                           [&](const auto& observation) { return map.keyframe(observation.first).timestamp < since; });
      }
    }
    return points == 0 ? 0.0 : double(old) / double(points);
  }

  static WorldOptions lap_options(bool second) {
    WorldOptions options = small_world(kLap, true);
    options.width = 640;
    options.height = 480;
    options.path = CameraPath::Loop;
    options.noise_sigma = 1.0;
    if (second) {
      options.camera_offset = Eigen::Vector3d(0.0015, 0.0, 0.0);
      options.object_speed = 1.4;
      options.noise_seed = 2;
    }
    return options;
  }

  static Shot shot(const RenderedFrame& frame) { return {frame.image, frame.mask, frame.T_world_camera}; }

  void measure_lap() {
    for (int i = 1; i < lap_; ++i) {
      lap_length_ += (world_.T_world_camera(i).translation() - world_.T_world_camera(i - 1).translation()).norm();
    }
  }

  World world_;
  int lap_ = 0;
  std::vector<Shot> shots_;
  double lap_length_ = 0.0;
};

double ate_rmse(const LoopRun& run) { return compute_ate(run.ground_truth, run.trajectory).error.rmse; }

// Rendered once per process (ctest runs each case in its own): rendering costs as much as tracking here.
const Circuit& circuit() {
  static const Circuit instance;
  return instance;
}

}  // namespace

TEST_CASE("Loop closing: driving the circuit again, the camera finds its start and the drift is taken out",
          "[system][loop]") {
  // A deterministic run stays on this thread, its loop's pose graph and global BA included (the sparse
  // solves that SuiteSparse's CHOLMOD would give an OpenMP team); OpenCV's pool is held at one thread as
  // the SLAM programs' --deterministic holds it.
  const Circuit& lap = circuit();
  const int opencv_threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const std::size_t threads_before = maskslam::test_support::process_threads().value_or(0);
  const LoopRun closed = lap.drive(true, true);
  // At most as many: OpenCV's pool may retire the worker rendering started, but nothing may start one.
  CHECK(maskslam::test_support::process_threads().value_or(0) <= threads_before);
  cv::setNumThreads(opencv_threads);
  const double closed_rmse = ate_rmse(closed);
  const double keyframe_rmse = compute_ate(closed.ground_truth, closed.keyframes).error.rmse;
  INFO("ATE " << closed_rmse << " (keyframes " << keyframe_rmse << "), one lap " << lap.lap_length());
  REQUIRE(closed.loops.size() == 1);
  const LoopClosure& loop = closed.loops[0];
  INFO("loop: keyframe " << loop.current << " at " << loop.current_timestamp << " s with " << loop.loop << ", "
                         << loop.sim3_inliers << " Sim3 inliers, scale " << loop.S_current_loop.scale()
                         << ", map locked " << loop.locked_ms << " ms, graph solved in " << loop.graph_ms << " ms");
  // The old place is the start (a keyframe of the first lap's first 40 frames, about 4 frames a keyframe),
  // found once the camera comes round to it, in images that never were before.
  CHECK(loop.loop <= 10);
  CHECK(loop.current_timestamp >= lap.start_in_view());
  CHECK(loop.sim3_inliers >= 20);
  CHECK(loop.global_ba);
  CHECK(loop.graph_final_cost < loop.graph_initial_cost);
  CHECK(closed.graph_solves == 1);
  CHECK(closed.graph_solves_with_map_free == 1);
  CHECK(closed.tracked_after_init == closed.frames_after_init);
  CHECK(closed_rmse < 0.01 * lap.lap_length());
  // Frames are stored as offsets from their reference keyframes, so they must take the change of scale
  // around those keyframes with them, and a frame that became a keyframe must follow that keyframe. Frames
  // measured 1.05-1.08x the keyframes on this circuit; frames that kept the old scale had 1.68x.
  CHECK(closed_rmse < 1.10 * keyframe_rmse);
}

// A case of its own, so that the ThreadSanitizer pass (scripts/test --thread) runs it and the ASan pass the
// deterministic run above alone, at the price of rendering the circuit in a second process.
TEST_CASE("Loop closing, threaded: the loop closes while tracking goes on, and its global BA is merged",
          "[system][loop][threaded]") {
  // The default: the mapper and the loop closer on their own thread, the essential graph solved with the
  // map released and the global bundle adjustment in the background, merged by finish() at the latest.
  // Runs do not repeat, so the checks are what holds however the threads are scheduled.
  const Circuit& lap = circuit();
  const LoopRun threaded = lap.drive(true, false);
  INFO("threaded ATE " << ate_rmse(threaded) << " with " << threaded.loops.size() << " loops, "
                       << threaded.tracked_after_init << " of " << threaded.frames_after_init << " frames tracked, "
                       << threaded.second_lap_tracked << " of the second lap's " << Circuit::kSecondLap
                       << ", longest track() " << threaded.longest_track_ms << " ms");
  for (const LoopClosure& loop : threaded.loops) {
    INFO("loop " << loop.current << " at " << loop.current_timestamp << " s with " << loop.loop
                 << ": map locked " << loop.locked_ms << " ms, graph solved in " << loop.graph_ms << " ms");
    CHECK(loop.global_ba);
  }
  REQUIRE(threaded.loops.size() >= 1);
  CHECK(threaded.loops[0].loop <= 10);
  CHECK(threaded.loops[0].current_timestamp >= lap.start_in_view());
  CHECK(threaded.graph_solves_with_map_free == threaded.graph_solves);
  // Release tracked 40 of 40; a CI-like ASan run lost one frame of the fresh lap (longest track() 313 ms).
  CHECK(threaded.second_lap_tracked >= Circuit::kSecondLap - 4);
  CHECK(ate_rmse(threaded) < 0.01 * lap.lap_length());
}

TEST_CASE("Loop closing takes out the drift that the same run without it keeps", "[system][loop][accuracy]") {
  const Circuit& lap = circuit();
  const LoopRun open = lap.drive(false, true);
  const LoopRun closed = lap.drive(true, true);
  INFO("ATE without loop closing " << ate_rmse(open) << ", with " << ate_rmse(closed) << ", one lap "
                                   << lap.lap_length());
  CHECK(open.loops.empty());
  CHECK(closed.loops.size() == 1);
  CHECK(ate_rmse(closed) < 0.75 * ate_rmse(open));
}

TEST_CASE("Loop closing with endoscope_options() tracks the whole circuit and closes it", "[system][loop][accuracy]") {
  // The endoscope preset triangulates at lower parallax; where the circuit's stretch after frame 190 tracks
  // few points, only the keyframe for a frame under TrackerOptions::scarce_keyframe_tracked keeps it tracked.
  const Circuit& lap = circuit();
  const LoopRun preset = lap.drive(true, true, endoscope_options());
  INFO("endoscope_options(): " << preset.tracked_after_init << " of " << preset.frames_after_init
                              << " frames tracked, ATE " << ate_rmse(preset));
  CHECK(preset.tracked_after_init == preset.frames_after_init);
  CHECK(preset.loops.size() == 1);
  CHECK(ate_rmse(preset) < 0.01 * lap.lap_length());
}

TEST_CASE("Loop closing: lap after lap, the map is re-used and only true loops close", "[system][loop][accuracy]") {
  // The loop table's masked endoscope circuit (seed 11, 600 frames a lap), whose tissue texture repeats: in
  // the fourth lap keyframes 4 s apart on the path match with a consistent similarity. Bounded by the way
  // travelled since the loop keyframe (two laps), that correction was taken, and the run ended at an ATE of
  // 0.072; the map re-used on revisits ties the two places 4 s apart, too close for such a correction.
  constexpr int kLaps = 4;
  WorldOptions options;
  options.seed = 11;
  options.path = CameraPath::Loop;
  const Circuit lap(options);
  const LoopRun laps = lap.drive_laps(kLaps, endoscope_options());
  INFO("ATE " << ate_rmse(laps) << " with " << laps.loops.size() << " loops, one lap " << lap.lap_length()
              << "; " << laps.tracked_after_init << " of " << laps.frames_after_init << " frames tracked");
  for (std::size_t k = 0; k < laps.keyframes_at_lap.size(); ++k) {
    UNSCOPED_INFO("keyframes at the start of lap " << k << ": " << laps.keyframes_at_lap[k]);
  }
  const auto true_centre = [&](double timestamp) {
    const auto frame = std::min_element(laps.ground_truth.begin(), laps.ground_truth.end(), [&](const auto& a, const auto& b) {
      return std::abs(a.timestamp - timestamp) < std::abs(b.timestamp - timestamp);
    });
    return frame->T_world_camera.translation();
  };
  REQUIRE(!laps.loops.empty());
  for (const LoopClosure& loop : laps.loops) {
    const double apart = (true_centre(loop.current_timestamp) - true_centre(loop.loop_timestamp)).norm();
    INFO("loop " << loop.current << " at " << loop.current_timestamp << " s with " << loop.loop << " at "
                 << loop.loop_timestamp << " s: " << apart << " m apart, scale " << loop.S_current_loop.scale());
    CHECK(apart < 0.1 * lap.lap_length());
  }
  CHECK(laps.tracked_after_init >= laps.frames_after_init - 2);
  CHECK(ate_rmse(laps) < 0.01 * lap.lap_length());
  // The last lap observes the map the first laps made, and adds few keyframes of its own: 18 to the first
  // lap's 108 with the preset's redundant-keyframe rule, 31 without it (TrackerOptions::redundant_keyframe_skip_ratio).
  CHECK(laps.last_lap_old_points > 0.8);
  const std::size_t first_lap = laps.keyframes_at_lap[1];
  CHECK(laps.keyframes_at_lap[kLaps] - laps.keyframes_at_lap[kLaps - 1] < first_lap / 4);
}
