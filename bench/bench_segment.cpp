// Speed of the segmenters per frame at 320x256 and 640x480, on 1 and 2 OpenCV threads, in wall time (CPU
// time of the calling thread would hide the second thread's work). Targets (issue 5): endoscope and
// underwater >= 100 Hz at 640x480 on one thread, motion >= 30 Hz. The networks run the shipped models of
// models/ (or $MASKSLAM_MODEL_DIR) and are skipped when a model is absent; their CPU time is the whole
// process's, so that a second thread's work shows.

#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <string>

#include "../tests/segment/synthetic_scenes.hpp"
#include "maskslam/error.hpp"
#include "maskslam/segment/dehaze.hpp"
#include "maskslam/segment/endoscope.hpp"
#include "maskslam/segment/mask_carrier.hpp"
#include "maskslam/segment/motion.hpp"
#include "maskslam/segment/network_presets.hpp"
#include "maskslam/segment/onnx_segmenter.hpp"
#include "maskslam/segment/underwater.hpp"

using namespace maskslam;

namespace {

cv::Size size_of(const benchmark::State& state) {
  return state.range(0) == 320 ? cv::Size(320, 256) : cv::Size(640, 480);
}

template <class Segment>
void run(benchmark::State& state, Segment&& segment) {
  cv::setNumThreads(static_cast<int>(state.range(1)));
  // One untimed call: the first frames of a process grow the heap, which is not the segmenter's cost.
  benchmark::DoNotOptimize(segment());
  for (auto _ : state) benchmark::DoNotOptimize(segment());
  state.SetItemsProcessed(state.iterations());
  cv::setNumThreads(-1);
}

void endoscope(benchmark::State& state) {
  const test::LabelledImage scene = test::endoscope_scene(size_of(state), 7, 2, true);
  const EndoscopeSegmenter segmenter;
  run(state, [&] { return segmenter.segment({scene.image}); });
}

void underwater(benchmark::State& state) {
  const test::LabelledImage scene = test::underwater_scene(size_of(state), 7);
  const UnderwaterSegmenter segmenter;
  run(state, [&] { return segmenter.segment({scene.image}); });
}

void dehaze(benchmark::State& state) {
  const test::LabelledImage scene = test::underwater_scene(size_of(state), 7);
  const Dehazer dehazer;
  run(state, [&] { return dehazer.dehaze(scene.image); });
}

// Alternates two frames so that every call computes flow and a fundamental matrix.
void motion(benchmark::State& state) {
  const test::MotionPair pair = test::motion_pair(size_of(state), 7, {0.12, 0.0, 0.05}, {0.0, 0.08, 0.0});
  MotionSegmenter segmenter;
  double timestamp = 0.0;
  bool odd = false;
  run(state, [&] {
    odd = !odd;
    timestamp += 0.04;
    return segmenter.segment({odd ? pair.current.image : pair.previous.image, timestamp});
  });
}

// A mask carried between two frames of a moving camera: the dense flow (on the images scaled by
// `flow_scale`) and the remap (no growth).
void carry(benchmark::State& state, double flow_scale) {
  const test::MotionPair pair = test::motion_pair(size_of(state), 7, {0.12, 0.0, 0.05}, {0.0, 0.08, 0.0});
  const test::LabelledImage scene = test::endoscope_scene(size_of(state), 7, 2, true);
  MaskCarrier carrier({MaskCarry::Flow, 0.0, 0, flow_scale});
  run(state, [&] { return carrier.carry(scene.mask, pair.previous.image, pair.current.image, 1); });
}

template <OnnxSegmenter::Options (*preset)(const std::string&)>
void network(benchmark::State& state) {
  try {
    OnnxSegmenter::Options options = preset({});
    options.threads = static_cast<int>(state.range(1));
    // The presets shrink every frame to the manifest's input; a network exported at the frame's own size
    // costs what this runs (a network whose fixed pooling does not fit that size is skipped).
    if (state.range(2) != 0) options.input_size = size_of(state);
    OnnxSegmenter segmenter(options);
    const test::LabelledImage scene = test::endoscope_scene(size_of(state), 7, 2, true);
    benchmark::DoNotOptimize(segmenter.segment({scene.image}));
    for (auto _ : state) benchmark::DoNotOptimize(segmenter.segment({scene.image}));
    state.SetItemsProcessed(state.iterations());
  } catch (const InputError& error) {
    state.SkipWithError(error.what());
  }
}

OnnxSegmenter::Options icnet(const std::string& model_path) { return icnet_options(model_path); }

void sizes_and_threads(benchmark::internal::Benchmark* benchmark) {
  benchmark->ArgNames({"width", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime();
  for (int width : {320, 640}) {
    for (int threads : {1, 2}) benchmark->Args({width, threads});
  }
}

void networks_at_sizes_and_threads(benchmark::internal::Benchmark* benchmark) {
  benchmark->ArgNames({"width", "threads", "at_frame_size"})->Unit(benchmark::kMillisecond)->UseRealTime();
  benchmark->MeasureProcessCPUTime();
  for (int at_frame_size : {0, 1}) {
    for (int width : {320, 640}) {
      for (int threads : {1, 2}) benchmark->Args({width, threads, at_frame_size});
    }
  }
}

}  // namespace

BENCHMARK(endoscope)->Apply(sizes_and_threads);
BENCHMARK(underwater)->Apply(sizes_and_threads);
BENCHMARK(dehaze)->Apply(sizes_and_threads);
BENCHMARK(motion)->Apply(sizes_and_threads);
BENCHMARK_CAPTURE(carry, full_flow, 1.0)->Apply(sizes_and_threads);
BENCHMARK_CAPTURE(carry, half_flow, 0.5)->Apply(sizes_and_threads);
BENCHMARK(network<ternausnet16_options>)->Name("ternausnet16")->Apply(networks_at_sizes_and_threads);
BENCHMARK(network<icnet>)->Name("icnet")->Apply(networks_at_sizes_and_threads);
BENCHMARK(network<fcn8s_options>)->Name("fcn8s")->Apply(networks_at_sizes_and_threads);
