#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>
#include <vector>

#include "maskslam/features/matcher.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/testing/synthetic_texture.hpp"
#include "maskslam/reject/epipolar_rejector.hpp"
#include "maskslam/reject/mask_rejector.hpp"

namespace {

const cv::Size kVga(640, 480);

const cv::Mat& vga_image() {
  static const cv::Mat image = maskslam::synthetic_texture(kVga, 4);
  return image;
}

// 40% of the image: a bar from the left edge and a disc, like an instrument entering the view.
const cv::Mat& vga_mask() {
  static const cv::Mat mask = [] {
    cv::Mat m(kVga, CV_8UC1, cv::Scalar(0));
    m(cv::Rect(0, 150, 400, 150)).setTo(255);
    cv::circle(m, cv::Point(470, 320), 150, cv::Scalar(255), cv::FILLED);
    return m;
  }();
  return mask;
}

// The texture and a copy moved by a few pixels and turned by 3 degrees, with 1000 features each.
struct FramePair {
  cv::Matx23d warp;
  maskslam::OrbFeatures first;
  maskslam::OrbFeatures second;
};

const FramePair& frame_pair() {
  static const FramePair pair = [] {
    cv::Mat rotation = cv::getRotationMatrix2D(cv::Point2f(319.5f, 239.5f), 3.0, 1.0);
    rotation.at<double>(0, 2) += 6.0;
    rotation.at<double>(1, 2) -= 4.0;
    const cv::Matx23d warp(rotation.ptr<double>());
    cv::Mat moved;
    cv::warpAffine(vga_image(), moved, warp, kVga, cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
    const maskslam::OrbExtractor extractor;
    return FramePair{warp, extractor.extract(vga_image()), extractor.extract(moved)};
  }();
  return pair;
}

void BM_ExtractVga(benchmark::State& state) {
  maskslam::OrbExtractorOptions options;
  options.parallel_levels = state.range(1) != 0;
  const maskslam::OrbExtractor extractor(options);
  const cv::Mat mask = state.range(0) != 0 ? vga_mask() : cv::Mat();
  std::size_t keypoints = 0;
  for (auto _ : state) {
    const maskslam::OrbFeatures features = extractor.extract(vga_image(), mask);
    keypoints = features.keypoints.size();
    benchmark::DoNotOptimize(features.descriptors.data);
  }
  state.counters["keypoints"] = static_cast<double>(keypoints);
}
BENCHMARK(BM_ExtractVga)
    ->ArgNames({"mask40", "parallel"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({0, 1})
    ->Unit(benchmark::kMillisecond);

// The two halves System runs outside deterministic mode: detection beside the segmenter (finish 0), and the
// 40 % mask's finish once the mask is there (finish 1), with the mask filled for the descriptors (fill 1,
// the endoscope preset) or not.
void BM_ExtractHalvesVga(benchmark::State& state) {
  maskslam::OrbExtractorOptions options;
  options.mask_fill = state.range(1) == 1;
  const maskslam::OrbExtractor extractor(options);
  const maskslam::OrbDetection detection = extractor.detect(vga_image());
  for (auto _ : state) {
    if (state.range(0) == 0) {
      const maskslam::OrbDetection detected = extractor.detect(vga_image());
      benchmark::DoNotOptimize(detected.cells.data());
    } else {
      const maskslam::OrbFeatures features = extractor.extract(detection, vga_mask());
      benchmark::DoNotOptimize(features.descriptors.data);
    }
  }
}
BENCHMARK(BM_ExtractHalvesVga)
    ->ArgNames({"finish", "fill"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond);

void BM_MatchBruteForce1000(benchmark::State& state) {
  const FramePair& pair = frame_pair();
  std::size_t matches = 0;
  for (auto _ : state) {
    matches = maskslam::match_brute_force(pair.first, pair.second).size();
    benchmark::DoNotOptimize(matches);
  }
  state.counters["query"] = static_cast<double>(pair.first.keypoints.size());
  state.counters["train"] = static_cast<double>(pair.second.keypoints.size());
  state.counters["matches"] = static_cast<double>(matches);
}
BENCHMARK(BM_MatchBruteForce1000)->Unit(benchmark::kMillisecond);

void BM_MatchInWindow(benchmark::State& state) {
  const FramePair& pair = frame_pair();
  std::vector<cv::Point2f> expected;
  for (const cv::KeyPoint& k : pair.first.keypoints) expected.push_back(k.pt);
  std::size_t matches = 0;
  for (auto _ : state) {
    const maskslam::KeypointGrid grid(pair.second.keypoints, kVga);
    matches = maskslam::match_in_window(pair.first, expected, pair.second, grid, 30.0f).size();
    benchmark::DoNotOptimize(matches);
  }
  state.counters["matches"] = static_cast<double>(matches);
}
BENCHMARK(BM_MatchInWindow)->Unit(benchmark::kMicrosecond);

// Every first-frame keypoint projected by the true warp, searched within 4 pixels of its level.
void BM_MatchByProjection(benchmark::State& state) {
  const FramePair& pair = frame_pair();
  std::vector<maskslam::ProjectedPoint> points;
  for (const cv::KeyPoint& k : pair.first.keypoints) {
    const cv::Point2f p(static_cast<float>(pair.warp(0, 0) * k.pt.x + pair.warp(0, 1) * k.pt.y + pair.warp(0, 2)),
                        static_cast<float>(pair.warp(1, 0) * k.pt.x + pair.warp(1, 1) * k.pt.y + pair.warp(1, 2)));
    points.push_back({p, k.octave, 4.0f * k.size / maskslam::kOrbPatchSize, k.angle});
  }
  std::size_t matches = 0;
  for (auto _ : state) {
    const maskslam::KeypointGrid grid(pair.second.keypoints, kVga);
    matches =
        maskslam::match_by_projection(points, pair.first.descriptors, pair.second, grid, {.max_distance = 100}).size();
    benchmark::DoNotOptimize(matches);
  }
  state.counters["points"] = static_cast<double>(points.size());
  state.counters["matches"] = static_cast<double>(matches);
}
BENCHMARK(BM_MatchByProjection)->Unit(benchmark::kMicrosecond);

void BM_MaskRejector(benchmark::State& state) {
  const FramePair& pair = frame_pair();
  const maskslam::MaskRejector rejector({.dilation_radius = static_cast<int>(state.range(0))});
  maskslam::RejectionContext context;
  context.image_size = kVga;
  context.mask = vga_mask();
  for (auto _ : state) benchmark::DoNotOptimize(rejector.keep(pair.second.keypoints, context));
}
BENCHMARK(BM_MaskRejector)->ArgName("radius")->Arg(0)->Arg(5)->Arg(15)->Unit(benchmark::kMicrosecond);

void BM_EpipolarRejector(benchmark::State& state) {
  const FramePair& pair = frame_pair();
  const maskslam::EpipolarRejector rejector;
  maskslam::RejectionContext context;
  context.image_size = kVga;
  context.descriptors = pair.second.descriptors;
  context.previous_keypoints = pair.first.keypoints;
  context.previous_descriptors = pair.first.descriptors;
  for (auto _ : state) benchmark::DoNotOptimize(rejector.keep(pair.second.keypoints, context));
}
BENCHMARK(BM_EpipolarRejector)->Unit(benchmark::kMillisecond);

}  // namespace
