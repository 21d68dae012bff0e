// Rendering speed of the synthetic worlds at 640x480 with the default 30 % dynamic fraction (the issue's
// target: at least 30 frames/s on 2 cores). Items per second = frames per second. On a shared machine the
// wall-clock rate depends on the load, so the process CPU time per frame (all threads) is reported too:
// 2000 / cpu_ms_per_frame is the rate two idle cores would reach if rendering scaled perfectly. The `_real`
// cases render the world's --look real preset (its motion blur included; `_real_still` without it).

#include <benchmark/benchmark.h>

#include <ctime>

#include "maskslam/sim/world.hpp"

namespace {

void render_world(benchmark::State& state, const char* name, bool controlled, bool motion_blur,
                  maskslam::Look look = maskslam::Look::Clean) {
  maskslam::WorldOptions options = maskslam::with_look({}, name, look);
  options.frames = 600;
  options.motion_blur = motion_blur;
  if (!controlled) options.dynamic_fraction = -1.0;
  const maskslam::World world = maskslam::make_world(name, options);
  int frame = 0;
  const std::clock_t cpu_start = std::clock();
  for (auto _ : state) {
    maskslam::RenderedFrame rendered = world.render(frame);
    benchmark::DoNotOptimize(rendered.image.data);
    frame = (frame + 7) % options.frames;
  }
  const double cpu_ms = 1000.0 * static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  state.counters["cpu_ms_per_frame"] = cpu_ms / static_cast<double>(state.iterations());
  state.SetItemsProcessed(state.iterations());
}

}  // namespace

BENCHMARK_CAPTURE(render_world, endoscope, "endoscope", true, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_world, driving, "driving", true, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_world, underwater, "underwater", true, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_world, endoscope_fixed_reach, "endoscope", false, false)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_world, endoscope_motion_blur, "endoscope", true, true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_world, endoscope_real, "endoscope", true, true, maskslam::Look::Real)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_world, driving_real, "driving", true, true, maskslam::Look::Real)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_world, underwater_real, "underwater", true, true, maskslam::Look::Real)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_world, endoscope_real_still, "endoscope", true, false, maskslam::Look::Real)->Unit(benchmark::kMillisecond)->UseRealTime();
