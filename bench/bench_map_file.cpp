// Saving and loading a map of the size a long run makes: 600 keyframes of 1000 keypoints each, every
// keypoint observing one of 100,000 points seen by six consecutive keyframes (ORB-SLAM-like sharing).
// Descriptors are random, which costs the bag-of-words recomputation on loading what real ones cost.
//   build/bin/bench_map_file

#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <random>

#include "maskslam/place/vocabulary.hpp"
#include "maskslam/slam/map.hpp"
#include "maskslam/slam/map_file.hpp"

namespace {

constexpr int kKeyframes = 600;
constexpr int kKeypoints = 1000;
constexpr int kViews = 6;

const maskslam::Vocabulary& vocabulary() {
  static const maskslam::Vocabulary v = maskslam::Vocabulary::load(maskslam::default_vocabulary_path());
  return v;
}

maskslam::PinholeCamera camera() {
  maskslam::PinholeCamera c;
  c.fx = c.fy = 500;
  c.cx = 319.5;
  c.cy = 239.5;
  c.width = 640;
  c.height = 480;
  return c;
}

const std::string& encoded_map() {
  static const std::string bytes = [] {
    maskslam::Map map(1.2, 8, &vocabulary());
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> pixel(0.0f, 639.0f);
    for (int k = 0; k < kKeyframes; ++k) {
      maskslam::KeyFrame keyframe;
      keyframe.timestamp = k / 30.0;
      keyframe.T_camera_world.translation() = Eigen::Vector3d(0.01 * k, 0.0, 0.0);
      keyframe.descriptors.create(kKeypoints, 32, CV_8U);
      cv::randu(keyframe.descriptors, 0, 256);
      for (int i = 0; i < kKeypoints; ++i) {
        keyframe.keypoints.emplace_back(pixel(rng), pixel(rng) * 0.75f, 31.0f, 90.0f, 1.0f, i % 8);
        keyframe.undistorted.emplace_back(keyframe.keypoints.back().pt.x, keyframe.keypoints.back().pt.y);
        keyframe.colours_bgr.emplace_back(100, 120, 140);
      }
      keyframe.map_points.assign(kKeypoints, maskslam::kNoMapPoint);
      map.add_keyframe(std::move(keyframe));
    }
    // Point p is seen by keypoint p % 1000 of keyframes 6 (p / 1000) ... 6 (p / 1000) + 5.
    for (int block = 0; block < kKeyframes / kViews; ++block) {
      for (int i = 0; i < kKeypoints; ++i) {
        const maskslam::MapPointId point =
            map.add_map_point(Eigen::Vector3d(0.01 * block, 0.001 * i, 2.0), maskslam::KeyFrameId(block * kViews));
        for (int v = 0; v < kViews; ++v) map.add_observation(point, maskslam::KeyFrameId(block * kViews + v), i);
        map.update_descriptor(point);
        map.update_normal_and_depth(point);
      }
    }
    for (int k = 0; k < kKeyframes; ++k) map.update_covisibility(maskslam::KeyFrameId(k));
    return maskslam::encode_map(map, {camera(), {}});
  }();
  return bytes;
}

void BM_EncodeMap(benchmark::State& state) {
  maskslam::Map map(1.2, 8, &vocabulary());
  maskslam::decode_map(encoded_map(), map, nullptr, "bench");
  for (auto _ : state) benchmark::DoNotOptimize(maskslam::encode_map(map, {camera(), {}}));
  state.counters["megabytes"] = double(encoded_map().size()) / 1e6;
}

// Checks, restores and recomputes every keyframe's bag of words.
void BM_DecodeMap(benchmark::State& state) {
  for (auto _ : state) {
    maskslam::Map map(1.2, 8, &vocabulary());
    maskslam::decode_map(encoded_map(), map, nullptr, "bench");
    benchmark::DoNotOptimize(map.point_count());
  }
  state.counters["keyframes"] = kKeyframes;
  state.counters["points"] = double(kKeyframes / kViews * kKeypoints);
  state.counters["megabytes"] = double(encoded_map().size()) / 1e6;
}

BENCHMARK(BM_EncodeMap)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DecodeMap)->Unit(benchmark::kMillisecond);

}  // namespace
