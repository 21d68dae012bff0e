// Rendering speed of the synthetic worlds at 640x480 with the default 30 % dynamic fraction (the issue's
// target: at least 30 frames/s on 2 cores). Items per second = frames per second.

#include <benchmark/benchmark.h>

#include "maskslam/sim/world.hpp"

namespace {

void render_world(benchmark::State& state, const char* name, bool controlled) {
  maskslam::WorldOptions options;
  options.frames = 600;
  if (!controlled) options.dynamic_fraction = -1.0;
  const maskslam::World world = maskslam::make_world(name, options);
  int frame = 0;
  for (auto _ : state) {
    maskslam::RenderedFrame rendered = world.render(frame);
    benchmark::DoNotOptimize(rendered.image.data);
    frame = (frame + 7) % options.frames;
  }
  state.SetItemsProcessed(state.iterations());
}

}  // namespace

BENCHMARK_CAPTURE(render_world, endoscope, "endoscope", true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_world, driving, "driving", true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_world, underwater, "underwater", true)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(render_world, endoscope_fixed_reach, "endoscope", false)->Unit(benchmark::kMillisecond)->UseRealTime();
