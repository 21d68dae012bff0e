// A long run that keeps revisiting the same places: whether memory and per-frame cost stop growing once the
// path comes round again (redundant keyframes culled, the map no longer extended). The endoscope circuit
// (640x480, its instruments masked by the ground truth) is driven lap after lap with the System's default
// threads, as a program runs it; each lap is the first lap's render with sensor noise of its own, so no image
// repeats. Every 500 frames it prints the resident memory, the map's size and that block's median and 99th
// percentile of track(); the counters compare the first and last blocks after the first lap.
//   build/bin/bench_soak --benchmark_filter=Soak/10000     10,000 frames
//   build/bin/bench_soak --benchmark_filter=Soak/3000      a shorter run

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>
#include <unistd.h>
#include <vector>

#include "maskslam/eval/ate.hpp"
#include "maskslam/presets.hpp"
#include "maskslam/sim/world.hpp"

namespace {

constexpr int kLap = 300;
constexpr int kBlock = 500;
constexpr double kNoiseSigma = 1.5;

// Resident set size in MB, from /proc/self/statm (the second field, in pages).
double resident_mb() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return double(resident) * double(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  return values[std::size_t(q * double(values.size() - 1))];
}

struct Block {
  int last_frame = 0;
  double rss_mb = 0.0;
  std::size_t keyframes = 0;
  std::size_t points = 0;
  double median_ms = 0.0;
  double p99_ms = 0.0;
  int tracked = 0;
};

void BM_Soak(benchmark::State& state) {
  const int frames = int(state.range(0));
  maskslam::WorldOptions options;  // 640x480, 30 fps, instruments on 30 % of the image
  options.frames = kLap;
  options.path = maskslam::CameraPath::Loop;
  const maskslam::World world = maskslam::make_world("endoscope", options);
  std::vector<maskslam::RenderedFrame> lap;
  for (int i = 0; i < kLap; ++i) lap.push_back(world.render(i));

  std::vector<Block> blocks;
  double ate_rmse = 0.0;
  for (auto _ : state) {
    maskslam::SystemOptions config = maskslam::endoscope_options();
    config.fps = options.fps;
    // The soak is about the run itself; a final global BA over thousands of keyframes would only add its end.
    config.global_ba_at_finish = false;
    maskslam::GroundTruthMaskSlam slam(world.camera(), config);
    maskslam::Trajectory ground_truth;
    std::vector<double> block_ms;
    Block block;
    cv::Mat noisy;
    cv::Mat noise(lap[0].image.size(), CV_32FC3);
    cv::RNG rng(17);
    for (int k = 0; k < frames; ++k) {
      const maskslam::RenderedFrame& frame = lap[std::size_t(k % kLap)];
      rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(kNoiseSigma));
      frame.image.convertTo(noisy, CV_32FC3);
      noisy += noise;
      noisy.convertTo(noisy, CV_8UC3);
      const double timestamp = k / options.fps;
      ground_truth.push_back({timestamp, frame.T_world_camera});
      const maskslam::TrackResult result = slam.track(noisy, timestamp, &frame.mask);
      block_ms.push_back(result.total_ms);
      block.tracked += result.state == maskslam::TrackingState::Ok;
      if ((k + 1) % kBlock != 0 && k + 1 != frames) continue;
      block.last_frame = k;
      block.rss_mb = resident_mb();
      {
        std::lock_guard lock(slam.map().mutex());
        block.keyframes = slam.map().keyframe_count();
        block.points = slam.map().point_count();
      }
      block.median_ms = percentile(block_ms, 0.5);
      block.p99_ms = percentile(block_ms, 0.99);
      std::printf("frames %5d-%5d  rss %7.1f MB  keyframes %5zu  points %7zu  track() median %6.2f p99 %7.2f ms"
                  "  tracked %d of %zu\n",
                  k + 1 - int(block_ms.size()), k, block.rss_mb, block.keyframes, block.points, block.median_ms,
                  block.p99_ms, block.tracked, block_ms.size());
      std::fflush(stdout);
      blocks.push_back(block);
      block = {};
      block_ms.clear();
    }
    slam.finish();
    ate_rmse = maskslam::compute_ate(ground_truth, slam.trajectory()).error.rmse;
  }
  if (blocks.size() < 2) return;
  // The first block after the first lap: the map has seen the whole circuit once.
  const Block& first = blocks[std::min(blocks.size() - 1, std::size_t((kLap + kBlock - 1) / kBlock))];
  const Block& last = blocks.back();
  state.counters["rss_first_mb"] = first.rss_mb;
  state.counters["rss_last_mb"] = last.rss_mb;
  state.counters["keyframes_first"] = double(first.keyframes);
  state.counters["keyframes_last"] = double(last.keyframes);
  state.counters["points_first"] = double(first.points);
  state.counters["points_last"] = double(last.points);
  state.counters["median_ms_first"] = first.median_ms;
  state.counters["median_ms_last"] = last.median_ms;
  state.counters["p99_ms_first"] = first.p99_ms;
  state.counters["p99_ms_last"] = last.p99_ms;
  state.counters["ate_rmse"] = ate_rmse;
}

BENCHMARK(BM_Soak)->Arg(10000)->Arg(3000)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
