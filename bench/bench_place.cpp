#include <benchmark/benchmark.h>

#include <vector>

#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/place/keyframe_database.hpp"
#include "maskslam/place/vocabulary.hpp"
#include "maskslam/sim/world.hpp"

namespace {

const maskslam::Vocabulary& vocabulary() {
  static const maskslam::Vocabulary v = maskslam::Vocabulary::load(maskslam::default_vocabulary_path());
  return v;
}

// 1000 ORB descriptors of each of 100 frames of the driving world at 640x480 (every 5th of a 500-frame path).
const std::vector<cv::Mat>& driving_descriptors() {
  static const std::vector<cv::Mat> descriptors = [] {
    maskslam::WorldOptions options;
    options.frames = 500;
    const maskslam::World world = maskslam::make_world("driving", options);
    const maskslam::OrbExtractor extractor;
    std::vector<cv::Mat> d;
    for (int i = 0; i < options.frames; i += 5) d.push_back(extractor.extract(world.render(i).image).descriptors);
    return d;
  }();
  return descriptors;
}

void BM_VocabularyTransform(benchmark::State& state) {
  const cv::Mat& descriptors = driving_descriptors().front();
  for (auto _ : state) benchmark::DoNotOptimize(vocabulary().transform(descriptors));
  state.counters["descriptors"] = descriptors.rows;
}

// A relocalisation query against a database of N keyframes (the 100 frames' bags repeated under new ids),
// neighbours as the tracker asks for them: the 10 keyframes before, standing in for the covisible ones.
void BM_RelocalisationQuery(benchmark::State& state) {
  const auto keyframes = std::size_t(state.range(0));
  std::vector<maskslam::BowVector> bags;
  for (const cv::Mat& d : driving_descriptors()) bags.push_back(vocabulary().transform(d));
  maskslam::KeyframeDatabase database;
  for (std::size_t k = 0; k < keyframes; ++k) database.add(maskslam::KeyFrameId(k), bags[k % bags.size()]);
  const auto neighbours = [](maskslam::KeyFrameId id) {
    std::vector<maskslam::KeyFrameId> before;
    for (maskslam::KeyFrameId k = id >= 10 ? id - 10 : 0; k < id; ++k) before.push_back(k);
    return before;
  };
  const maskslam::BowVector& query = bags[bags.size() / 2];
  std::size_t candidates = 0;
  for (auto _ : state) candidates = database.relocalisation_candidates(query, neighbours).size();
  state.counters["candidates"] = double(candidates);
}

}  // namespace

BENCHMARK(BM_VocabularyTransform)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RelocalisationQuery)->Arg(100)->Arg(600)->Arg(3000)->Unit(benchmark::kMillisecond);
