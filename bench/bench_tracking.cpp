// What one frame of tracking costs, stage by stage, at 640x480 on one core (cv::setNumThreads(1), a
// deterministic System, Ceres on one thread), on the rendered endoscope and driving worlds with their moving
// objects masked by the ground truth (GroundTruthMasks + MaskRejector, so segmentation costs nothing).
// The target is tracking at 60 frames/s or more. items_per_second is frames (or problems) per second.
//
// The stages are timed on the state a System reaches after kWarmupFrames frames: the extraction of the next
// frame, its window search against the previous frame (the initialisation's matching), the search of the
// map points by projection from the constant-velocity prediction, PnP-RANSAC on the matches of
// relocalisation (descriptors against the newest keyframe), motion-only pose optimisation with each
// backend, and the local bundle adjustment over the covisibility window of the newest keyframe.
// BM_TrackFrame times whole System::track() calls; BM_CostGrowth tracks a 3,000-frame sequence to measure
// whether the per-frame cost grows with the map. It takes tens of minutes: leave it out with
// --benchmark_filter=-CostGrowth, or run it alone with --benchmark_filter=CostGrowth.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <ctime>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/backend/no_backend.hpp"
#include "maskslam/testing/synthetic_bundle.hpp"
#include "maskslam/features/matcher.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/geometry/pnp.hpp"
#include "maskslam/presets.hpp"
#include "maskslam/sim/world.hpp"
#include "maskslam/slam/map_bundle.hpp"
#include "maskslam/slam/projection.hpp"

namespace {

using maskslam::SE3d;
using Slam = maskslam::GroundTruthMaskSlam;

constexpr int kWarmupFrames = 60;
constexpr int kTimedFrames = 120;
constexpr int kCostGrowthFrames = 3000;
constexpr int kCostGrowthWindow = 100;

void use_one_core() { cv::setNumThreads(1); }

maskslam::World make_benchmark_world(const std::string& kind, int frames) {
  maskslam::WorldOptions options;  // 640x480, 30 fps, 30 % of the image on moving objects
  options.frames = frames;
  return maskslam::make_world(kind, options);
}

// The configuration driving-slam and endoscope-slam use (2000 and 1000 ORB features, 8 levels, scale 1.2), on
// one core.
maskslam::SystemOptions one_core_config(const maskslam::World& world) {
  maskslam::SystemOptions config = world.name() == "driving" ? maskslam::driving_options() : maskslam::endoscope_options();
  config.deterministic = true;
  config.fps = world.options().fps;
  return config;
}

maskslam::TrackResult track_rendered(Slam& slam, const maskslam::RenderedFrame& rendered) {
  return slam.track(rendered.image, rendered.timestamp, &rendered.mask);
}

// A System after kWarmupFrames frames of a world and the next frame as the tracker would see it.
struct StageScene {
  explicit StageScene(maskslam::World w) : world(std::move(w)) {}

  maskslam::World world;
  std::unique_ptr<Slam> slam;
  maskslam::OrbExtractor extractor;
  maskslam::MaskRejector rejector;
  maskslam::RenderedFrame previous_rendered;
  maskslam::RenderedFrame current_rendered;
  maskslam::OrbFeatures previous_features;
  maskslam::OrbFeatures current_features;
  maskslam::Frame current;
  SE3d predicted_T_camera_world;
  std::string error;  // why the scene is unusable, if it is
};

maskslam::OrbFeatures extract(const StageScene& scene, const maskslam::RenderedFrame& rendered) {
  return scene.extractor.extract(rendered.image, scene.rejector.extraction_mask(rendered.mask));
}

maskslam::Frame frame_of(const StageScene& scene, const maskslam::RenderedFrame& rendered,
                         const maskslam::OrbFeatures& features, const maskslam::OrbFeatures& previous) {
  maskslam::RejectionContext context;
  context.image_size = rendered.image.size();
  context.mask = rendered.mask;
  context.descriptors = features.descriptors;
  context.previous_keypoints = previous.keypoints;
  context.previous_descriptors = previous.descriptors;
  const std::vector<bool> keep = scene.rejector.keep(features.keypoints, context);
  return maskslam::detail::build_frame(rendered.image, features, keep, scene.world.camera(),
                                       static_cast<std::uint64_t>(rendered.index), rendered.timestamp);
}

std::unique_ptr<StageScene> build_stage_scene(const std::string& kind) {
  use_one_core();
  auto scene = std::make_unique<StageScene>(make_benchmark_world(kind, kWarmupFrames + 1));
  scene->slam = std::make_unique<Slam>(scene->world.camera(), one_core_config(scene->world));
  for (int i = 0; i < kWarmupFrames; ++i) track_rendered(*scene->slam, scene->world.render(i));
  const maskslam::Trajectory trajectory = scene->slam->trajectory();
  if (scene->slam->state() != maskslam::TrackingState::Ok || trajectory.size() < 2) {
    scene->error = kind + ": the system is not tracking after the warm-up frames";
    return scene;
  }
  // Constant velocity, as the tracker predicts the next pose.
  const SE3d T_last = trajectory[trajectory.size() - 1].T_world_camera.inverse();
  const SE3d T_before = trajectory[trajectory.size() - 2].T_world_camera.inverse();
  scene->predicted_T_camera_world = T_last * T_before.inverse() * T_last;
  scene->previous_rendered = scene->world.render(kWarmupFrames - 1);
  scene->current_rendered = scene->world.render(kWarmupFrames);
  scene->previous_features = extract(*scene, scene->previous_rendered);
  scene->current_features = extract(*scene, scene->current_rendered);
  scene->current = frame_of(*scene, scene->current_rendered, scene->current_features, scene->previous_features);
  return scene;
}

const StageScene& stage_scene(const std::string& kind) {
  static std::map<std::string, std::unique_ptr<StageScene>> scenes;
  std::unique_ptr<StageScene>& scene = scenes[kind];
  if (!scene) scene = build_stage_scene(kind);
  return *scene;
}

// The map points the projection search looks for (after kWarmupFrames frames the whole map is local) and
// where the predicted pose puts them.
struct ProjectionSearch {
  std::vector<maskslam::MapPointId> points;
  std::vector<maskslam::ProjectedPoint> projected;
  cv::Mat descriptors;
};

ProjectionSearch project_map(const StageScene& scene) {
  const maskslam::Map& map = scene.slam->map();
  const float radius_factor = scene.slam->options().tracker.local_map_radius;
  ProjectionSearch search;
  for (const auto& [id, point] : map.points()) {
    const auto projected = maskslam::detail::project_for_search(map, point, scene.predicted_T_camera_world,
                                                                scene.world.camera(), radius_factor);
    if (!projected) continue;
    search.points.push_back(id);
    search.projected.push_back(*projected);
  }
  search.descriptors = maskslam::detail::stack_descriptors(map, search.points);
  return search;
}

maskslam::MatcherOptions local_map_match_options() {
  maskslam::MatcherOptions options;
  options.max_distance = maskslam::detail::kGuidedDistance;
  options.ratio = 0.8f;
  options.check_orientation = false;
  return options;
}

std::vector<cv::DMatch> match_map(const StageScene& scene, const ProjectionSearch& search) {
  return maskslam::match_by_projection(search.projected, search.descriptors, scene.current.features(),
                                       scene.current.grid, local_map_match_options());
}

bool usable(benchmark::State& state, const StageScene& scene) {
  if (scene.error.empty()) return true;
  state.SkipWithError(scene.error.c_str());
  return false;
}

void BM_OrbExtraction(benchmark::State& state, const std::string& kind) {
  const StageScene& scene = stage_scene(kind);
  if (!usable(state, scene)) return;
  const cv::Mat mask = scene.rejector.extraction_mask(scene.current_rendered.mask);
  std::size_t keypoints = 0;
  for (auto _ : state) {
    const maskslam::OrbFeatures features = scene.extractor.extract(scene.current_rendered.image, mask);
    keypoints = features.keypoints.size();
    benchmark::DoNotOptimize(features.descriptors.data);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["keypoints"] = double(keypoints);
  state.counters["masked_share"] = double(cv::countNonZero(mask)) / double(mask.total());
}

void BM_MatchInWindow(benchmark::State& state, const std::string& kind) {
  const StageScene& scene = stage_scene(kind);
  if (!usable(state, scene)) return;
  std::vector<cv::Point2f> expected;
  for (const cv::KeyPoint& k : scene.previous_features.keypoints) expected.push_back(k.pt);
  maskslam::MatcherOptions options;
  options.max_distance = maskslam::detail::kStrictDistance;
  options.ratio = 0.9f;
  const float radius = scene.slam->options().tracker.init_search_radius;
  std::size_t matches = 0;
  for (auto _ : state) {
    const maskslam::KeypointGrid grid(scene.current_features.keypoints, scene.current_rendered.image.size());
    const std::vector<cv::DMatch> found =
        maskslam::match_in_window(scene.previous_features, expected, scene.current_features, grid, radius, options);
    matches = found.size();
    benchmark::DoNotOptimize(matches);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["matches"] = double(matches);
}

// The local-map search of one frame: projection of every candidate point, then the guided match.
void BM_MatchByProjection(benchmark::State& state, const std::string& kind) {
  const StageScene& scene = stage_scene(kind);
  if (!usable(state, scene)) return;
  std::size_t points = 0, matches = 0;
  for (auto _ : state) {
    const ProjectionSearch search = project_map(scene);
    points = search.points.size();
    matches = match_map(scene, search).size();
    benchmark::DoNotOptimize(matches);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["map_points"] = double(scene.slam->map().point_count());
  state.counters["in_view"] = double(points);
  state.counters["matches"] = double(matches);
}

void BM_PnpRansac(benchmark::State& state, const std::string& kind) {
  const StageScene& scene = stage_scene(kind);
  if (!usable(state, scene)) return;
  const maskslam::Map& map = scene.slam->map();
  const maskslam::KeyFrame& keyframe = map.keyframes().rbegin()->second;
  maskslam::MatcherOptions options;
  options.max_distance = maskslam::detail::kStrictDistance;
  options.ratio = maskslam::TrackerOptions{}.relocalisation_match_ratio;
  std::vector<Eigen::Vector3d> points_world;
  std::vector<Eigen::Vector2d> observed;
  for (const cv::DMatch& m :
       maskslam::match_brute_force(maskslam::FeatureView(keyframe.keypoints, keyframe.descriptors),
                                   scene.current.features(), options)) {
    const maskslam::MapPointId point = keyframe.map_points[std::size_t(m.queryIdx)];
    if (point == maskslam::kNoMapPoint || !map.has_point(point)) continue;
    points_world.push_back(map.point(point).position_world);
    observed.push_back(scene.current.normalized[std::size_t(m.trainIdx)]);
  }
  const maskslam::PnpOptions pnp = maskslam::PnpOptions::for_camera(scene.world.camera());
  maskslam::PnpResult result;
  for (auto _ : state) {
    result = maskslam::solve_pnp_ransac(points_world, observed, pnp);
    benchmark::DoNotOptimize(result.num_inliers);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["correspondences"] = double(points_world.size());
  state.counters["inliers"] = result.num_inliers;
  state.counters["ransac_iterations"] = result.iterations;
}

// Motion-only BA of the frame against its local-map matches, from the constant-velocity prediction.
template <class Backend>
void time_pose_optimization(benchmark::State& state, const std::string& kind) {
  const StageScene& scene = stage_scene(kind);
  if (!usable(state, scene)) return;
  const ProjectionSearch search = project_map(scene);
  maskslam::PoseProblem pose;
  pose.camera = scene.world.camera();
  pose.T_camera_world = scene.predicted_T_camera_world;
  const double scale_factor = scene.extractor.options().scale_factor;
  for (const cv::DMatch& m : match_map(scene, search)) {
    const cv::KeyPoint& k = scene.current.keypoints[std::size_t(m.trainIdx)];
    pose.observations.push_back({scene.slam->map().point(search.points[std::size_t(m.queryIdx)]).position_world,
                                 Eigen::Vector2d(k.pt.x, k.pt.y), std::pow(scale_factor, k.octave)});
  }
  const Backend backend;
  std::size_t inliers = 0;
  for (auto _ : state) {
    maskslam::PoseProblem problem = pose;
    inliers = backend.optimize_pose(problem).inliers;
    benchmark::DoNotOptimize(inliers);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["observations"] = double(pose.observations.size());
  state.counters["inliers"] = double(inliers);
}

void BM_PoseOptimizationCeres(benchmark::State& state, const std::string& kind) {
  time_pose_optimization<maskslam::CeresBackend>(state, kind);
}

void BM_PoseOptimizationNoBackend(benchmark::State& state, const std::string& kind) {
  time_pose_optimization<maskslam::NoBackend>(state, kind);
}

// The mapper's local BA of the newest keyframe: it and its best covisible keyframes free, every other
// keyframe that sees their points fixed, the oldest fixed for the gauge. As built, the map has already been
// through this adjustment, so the solver mostly confirms it; perturbed, every free pose and point starts off
// by about the drift of one keyframe interval, the upper end of what the mapper meets.
void BM_LocalBundleAdjustment(benchmark::State& state, const std::string& kind) {
  const StageScene& scene = stage_scene(kind);
  if (!usable(state, scene)) return;
  const maskslam::Map& map = scene.slam->map();
  const maskslam::KeyFrameId newest = map.keyframes().rbegin()->first;
  std::vector<maskslam::KeyFrameId> window{newest};
  const int window_size = scene.slam->options().mapper.local_window;
  for (maskslam::KeyFrameId id : map.best_covisible(newest, std::size_t(std::max(0, window_size - 1)))) {
    window.push_back(id);
  }
  maskslam::BundleProblem problem =
      maskslam::detail::build_bundle(map, scene.world.camera(), window, {map.keyframes().begin()->first}).problem;
  if (state.range(0) != 0) {
    // The map's unit is the median depth of the first keyframe (1), so these are fractions of it.
    maskslam::perturb_bundle(problem, 0.002, 0.005, 0.01, 11);
  }
  const maskslam::CeresBackend backend;
  int iterations = 0;
  for (auto _ : state) {
    maskslam::BundleProblem copy = problem;
    const maskslam::BundleSummary summary = backend.optimize_local(copy);
    iterations = summary.iterations;
    benchmark::DoNotOptimize(summary.final_cost);
  }
  std::size_t fixed = 0;
  for (const maskslam::BundleKeyframe& k : problem.keyframes) fixed += k.fixed;
  state.SetItemsProcessed(state.iterations());
  state.counters["keyframes"] = double(problem.keyframes.size());
  state.counters["fixed_keyframes"] = double(fixed);
  state.counters["points"] = double(problem.points.size());
  state.counters["observations"] = double(problem.observations.size());
  state.counters["solver_iterations"] = iterations;
}

// Per-frame figures of a run. Wall times exclude segmentation (the ground-truth masks cost a copy); the
// CPU time of the calling thread, which does all the work of a deterministic System on one core, is what
// the frame costs whatever else the machine is doing.
struct FrameCost {
  double frame_ms = 0.0;     // wall time of the whole track() call, segmentation excluded
  double tracking_ms = 0.0;  // TrackResult::tracking_ms: pose and keyframe decision, inline mapping excluded
  double cpu_ms = 0.0;       // thread CPU time of the whole track() call
  bool keyframe = false;
  bool tracked = false;
};

double thread_cpu_ms() {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return 1e3 * double(now.tv_sec) + 1e-6 * double(now.tv_nsec);
}

FrameCost track_and_cost(Slam& slam, const maskslam::RenderedFrame& rendered) {
  const double cpu_start = thread_cpu_ms();
  const maskslam::TrackResult result = track_rendered(slam, rendered);
  return {result.total_ms - result.segmentation_ms, result.tracking_ms, thread_cpu_ms() - cpu_start,
          result.new_keyframe, result.state == maskslam::TrackingState::Ok};
}

enum class Measure { Frame, Tracking, Cpu };

double mean_ms(const std::vector<FrameCost>& costs, std::size_t begin, std::size_t end, Measure measure) {
  end = std::min(end, costs.size());
  if (begin >= end) return 0.0;
  double sum = 0.0;
  for (std::size_t i = begin; i < end; ++i) {
    sum += measure == Measure::Frame ? costs[i].frame_ms : measure == Measure::Tracking ? costs[i].tracking_ms
                                                                                        : costs[i].cpu_ms;
  }
  return sum / double(end - begin);
}

// Mean CPU ms of the frames in [begin, end) that did not become keyframes: tracking without mapping.
double cpu_ms_without_keyframes(const std::vector<FrameCost>& costs, std::size_t begin, std::size_t end) {
  end = std::min(end, costs.size());
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = begin; i < end; ++i) {
    if (costs[i].keyframe) continue;
    sum += costs[i].cpu_ms;
    ++n;
  }
  return n > 0 ? sum / double(n) : 0.0;
}

double keyframes_in(const std::vector<FrameCost>& costs, std::size_t begin, std::size_t end) {
  end = std::min(end, costs.size());
  if (begin >= end) return 0.0;
  const auto is_keyframe = [](const FrameCost& c) { return c.keyframe; };
  return double(std::count_if(costs.begin() + std::ptrdiff_t(begin), costs.begin() + std::ptrdiff_t(end), is_keyframe));
}

double tracked_share(const std::vector<FrameCost>& costs) {
  const auto tracked = std::count_if(costs.begin(), costs.end(), [](const FrameCost& c) { return c.tracked; });
  return costs.empty() ? 0.0 : double(tracked) / double(costs.size());
}

// Whole System::track() calls on frames kWarmupFrames .. kWarmupFrames + kTimedFrames - 1; rendering and
// the warm-up are outside the timed region (manual time = wall time of the track() calls, segmentation
// excluded; the CPU column and cpu_ms = CPU time of the track() calls).
void BM_TrackFrame(benchmark::State& state, const std::string& kind) {
  use_one_core();
  const maskslam::World world = make_benchmark_world(kind, kWarmupFrames + kTimedFrames);
  Slam slam(world.camera(), one_core_config(world));
  for (int i = 0; i < kWarmupFrames; ++i) track_rendered(slam, world.render(i));
  std::vector<FrameCost> costs;
  int frame = kWarmupFrames;
  for (auto _ : state) {
    if (frame >= world.frame_count()) {
      state.SkipWithError("more iterations than rendered frames");
      break;
    }
    state.PauseTiming();
    const maskslam::RenderedFrame rendered = world.render(frame++);
    state.ResumeTiming();
    const FrameCost cost = track_and_cost(slam, rendered);
    costs.push_back(cost);
    state.SetIterationTime(cost.frame_ms / 1000.0);
  }
  const double cpu = mean_ms(costs, 0, costs.size(), Measure::Cpu);
  state.SetItemsProcessed(state.iterations());
  state.counters["cpu_fps"] = cpu > 0 ? 1000.0 / cpu : 0.0;
  state.counters["cpu_ms"] = cpu;
  state.counters["frame_ms"] = mean_ms(costs, 0, costs.size(), Measure::Frame);
  state.counters["no_keyframe_cpu_ms"] = cpu_ms_without_keyframes(costs, 0, costs.size());
  state.counters["keyframes"] = keyframes_in(costs, 0, costs.size());
  state.counters["tracked"] = tracked_share(costs);
}

// A 3,000-frame run rendered on the fly. Reported: mean ms per frame (wall time of the whole track() call
// and of its tracking part, segmentation excluded, and thread CPU time) over the first 100 frames, the 100
// after initialisation and the last 100, CPU time per 500-frame block, the CPU time of the frames that add
// no keyframe (tracking without mapping) and the keyframes added, and the map at the end.
void BM_CostGrowth(benchmark::State& state, const std::string& kind) {
  use_one_core();
  const maskslam::World world = make_benchmark_world(kind, kCostGrowthFrames);
  std::vector<FrameCost> costs;
  std::optional<std::uint64_t> initialised;
  std::size_t keyframes = 0, map_points = 0;
  for (auto _ : state) {
    Slam slam(world.camera(), one_core_config(world));
    costs.clear();
    double seconds = 0.0;
    for (int i = 0; i < world.frame_count(); ++i) {
      costs.push_back(track_and_cost(slam, world.render(i)));
      seconds += costs.back().frame_ms / 1000.0;
    }
    state.SetIterationTime(seconds);
    initialised = slam.initialization_frame();
    keyframes = slam.map().keyframe_count();
    map_points = slam.map().point_count();
  }
  const std::size_t n = costs.size();
  const std::size_t window = kCostGrowthWindow;
  const std::size_t after_init = initialised ? std::size_t(*initialised) + 1 : n;
  state.SetItemsProcessed(std::int64_t(n));
  const std::size_t last = n - std::min(n, window);
  state.counters["first100_ms"] = mean_ms(costs, 0, window, Measure::Frame);
  state.counters["after_init100_ms"] = mean_ms(costs, after_init, after_init + window, Measure::Frame);
  state.counters["last100_ms"] = mean_ms(costs, last, n, Measure::Frame);
  state.counters["first100_tracking_ms"] = mean_ms(costs, 0, window, Measure::Tracking);
  state.counters["last100_tracking_ms"] = mean_ms(costs, last, n, Measure::Tracking);
  state.counters["first100_cpu_ms"] = mean_ms(costs, 0, window, Measure::Cpu);
  state.counters["after_init100_cpu_ms"] = mean_ms(costs, after_init, after_init + window, Measure::Cpu);
  state.counters["last100_cpu_ms"] = mean_ms(costs, last, n, Measure::Cpu);
  state.counters["after_init100_no_keyframe_cpu_ms"] =
      cpu_ms_without_keyframes(costs, after_init, after_init + window);
  state.counters["last100_no_keyframe_cpu_ms"] = cpu_ms_without_keyframes(costs, last, n);
  state.counters["after_init100_keyframes"] = keyframes_in(costs, after_init, after_init + window);
  state.counters["last100_keyframes"] = keyframes_in(costs, last, n);
  constexpr std::size_t kBlock = 500;
  for (std::size_t begin = 0; begin < n; begin += kBlock) {
    std::string name = "cpu_ms_";
    name += std::to_string(begin) + "-" + std::to_string(std::min(n, begin + kBlock) - 1);
    state.counters[name] = mean_ms(costs, begin, begin + kBlock, Measure::Cpu);
  }
  state.counters["init_frame"] = initialised ? double(*initialised) : -1.0;
  state.counters["tracked"] = tracked_share(costs);
  state.counters["keyframes"] = double(keyframes);
  state.counters["map_points"] = double(map_points);
}

}  // namespace

BENCHMARK_CAPTURE(BM_OrbExtraction, endoscope, std::string("endoscope"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OrbExtraction, driving, std::string("driving"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MatchInWindow, endoscope, std::string("endoscope"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MatchInWindow, driving, std::string("driving"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MatchByProjection, endoscope, std::string("endoscope"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_MatchByProjection, driving, std::string("driving"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PnpRansac, endoscope, std::string("endoscope"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PnpRansac, driving, std::string("driving"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PoseOptimizationCeres, endoscope, std::string("endoscope"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PoseOptimizationCeres, driving, std::string("driving"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PoseOptimizationNoBackend, endoscope, std::string("endoscope"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PoseOptimizationNoBackend, driving, std::string("driving"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LocalBundleAdjustment, endoscope, std::string("endoscope"))
    ->ArgName("perturbed")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LocalBundleAdjustment, driving, std::string("driving"))
    ->ArgName("perturbed")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TrackFrame, endoscope, std::string("endoscope"))
    ->Iterations(kTimedFrames)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_TrackFrame, driving, std::string("driving"))
    ->Iterations(kTimedFrames)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CostGrowth, endoscope, std::string("endoscope"))
    ->Iterations(1)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CostGrowth, driving, std::string("driving"))
    ->Iterations(1)->UseManualTime()->Unit(benchmark::kMillisecond);
