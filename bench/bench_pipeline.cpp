// The whole pipeline in its default, threaded configuration (the mapper and loop closing on their own
// threads, extraction on both cores) with a segmenter of known cost: the rendered world's ground-truth masks
// returned 0, 100, 200 or 500 ms after the call (DelayedSegmenter), synchronous or on the segmenter's own
// thread with the newest mask carried to each frame. 300 frames of each world's dynamic world at 640x480,
// rendered before the clock starts and handed over as fast as the pipeline takes them, so the figures are the
// pipeline's own (the programs' `--realtime` paces frames as a camera would). Reported: frames/s over the run
// (wall time, finish() excluded), the median and 99th percentile of track(), the mean mask age in frames and
// the ATE (Sim3, metres) after finish(). Threaded runs do not repeat: one iteration each.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "maskslam/eval/ate.hpp"
#include "maskslam/preset_choices.hpp"
#include "maskslam/presets.hpp"
#include "maskslam/segment/delayed_segmenter.hpp"
#include "maskslam/sim/world.hpp"

namespace {

using Slam = maskslam::System<maskslam::DelayedSegmenter<maskslam::GroundTruthMasks>, maskslam::MaskRejector,
                              maskslam::CeresBackend>;

constexpr int kFrames = 300;

// A world and its frames, rendered once and shared by its cases.
struct Rendered {
  maskslam::World world;
  std::vector<maskslam::RenderedFrame> frames;
};

const Rendered& rendered(const std::string& kind) {
  static std::map<std::string, std::unique_ptr<Rendered>> cache;
  std::unique_ptr<Rendered>& entry = cache[kind];
  if (!entry) {
    maskslam::WorldOptions options;  // 640x480, 30 frames/s, 30 % of the image on moving objects
    options.frames = kFrames;
    entry = std::make_unique<Rendered>(Rendered{maskslam::make_world(kind, options), {}});
    for (int i = 0; i < kFrames; ++i) entry->frames.push_back(entry->world.render(i));
  }
  return *entry;
}

double percentile(std::vector<double> values, double share) {
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(share * double(values.size() - 1))];
}

// Arguments: the segmenter's delay in ms and whether it runs on its own thread.
void BM_Pipeline(benchmark::State& state, const std::string& kind) {
  const maskslam::World& world = rendered(kind).world;
  const std::vector<maskslam::RenderedFrame>& frames = rendered(kind).frames;
  maskslam::SystemOptions options = maskslam::find_preset(kind).options();
  options.fps = world.options().fps;
  options.asynchronous_segmentation = state.range(1) != 0;
  for (auto _ : state) {
    Slam slam(world.camera(), options,
              maskslam::DelayedSegmenter(maskslam::GroundTruthMasks{}, std::chrono::milliseconds(state.range(0))));
    std::vector<double> track_ms;
    double age_sum = 0.0;
    const auto start = std::chrono::steady_clock::now();
    for (const maskslam::RenderedFrame& frame : frames) {
      const maskslam::TrackResult result = slam.track(frame.image, frame.timestamp, &frame.mask);
      track_ms.push_back(result.total_ms);
      age_sum += result.mask_age_frames;
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    state.SetIterationTime(seconds);
    slam.finish();
    maskslam::Trajectory truth;
    for (const maskslam::RenderedFrame& frame : frames) truth.push_back({frame.timestamp, frame.T_world_camera});
    state.counters["fps"] = double(frames.size()) / seconds;
    state.counters["median_ms"] = percentile(track_ms, 0.5);
    state.counters["p99_ms"] = percentile(track_ms, 0.99);
    state.counters["mask_age"] = age_sum / double(frames.size());
    state.counters["tracked"] = double(slam.trajectory().size()) / double(frames.size());
    try {
      state.counters["ate_m"] = maskslam::compute_ate(truth, slam.trajectory()).error.rmse;
    } catch (const maskslam::InputError&) {
      state.counters["ate_m"] = -1.0;  // fewer than three tracked frames
    }
  }
}

void delays(benchmark::internal::Benchmark* benchmark) {
  benchmark->ArgNames({"delay_ms", "async"})->Iterations(1)->UseManualTime()->Unit(benchmark::kSecond);
  benchmark->Args({0, 0})->Args({200, 0});
  for (int delay : {100, 200, 500}) benchmark->Args({delay, 1});
}

}  // namespace

BENCHMARK_CAPTURE(BM_Pipeline, endoscope, std::string("endoscope"))->Apply(delays);
BENCHMARK_CAPTURE(BM_Pipeline, driving, std::string("driving"))->Apply(delays);
BENCHMARK_CAPTURE(BM_Pipeline, underwater, std::string("underwater"))->Apply(delays);
