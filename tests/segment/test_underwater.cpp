#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "maskslam/error.hpp"
#include "maskslam/segment/underwater.hpp"
#include "suim.hpp"
#include "synthetic_scenes.hpp"

using namespace maskslam;

namespace {

struct SuimFigures {
  double mean_iou = 0.0, mean_accuracy = 0.0, min_iou = 1.0;
};

SuimFigures suim_figures(const UnderwaterSegmenter& segmenter, bool print) {
  SuimFigures figures;
  const auto samples = test::suim_samples();
  for (const test::SuimSample& sample : samples) {
    const cv::Mat mask = segmenter.segment({sample.image});
    const double iou = test::iou(mask, sample.reject);
    const double accuracy = double(cv::countNonZero(mask == sample.reject)) / double(mask.total());
    if (print) std::printf("  %-12s IoU %.3f  pixel accuracy %.3f\n", sample.name.c_str(), iou, accuracy);
    figures.mean_iou += iou / double(samples.size());
    figures.mean_accuracy += accuracy / double(samples.size());
    figures.min_iou = std::min(figures.min_iou, iou);
  }
  return figures;
}

}  // namespace

TEST_CASE("UnderwaterSegmenter rejects open water and keeps a textured seabed", "[segment][underwater]") {
  for (unsigned seed : {41u, 42u, 43u}) {
    const test::LabelledImage scene = test::underwater_scene(cv::Size(320, 240), seed);
    const double iou = test::iou(UnderwaterSegmenter().segment({scene.image}), scene.mask);
    INFO("seed " << seed << ": IoU " << iou);
    CHECK(iou > 0.85);
  }
}

TEST_CASE("UnderwaterSegmenter scales larger frames to its processing width and back", "[segment][underwater]") {
  const test::LabelledImage scene = test::underwater_scene(cv::Size(640, 480), 44);
  const double iou = test::iou(UnderwaterSegmenter().segment({scene.image}), scene.mask);
  INFO("IoU " << iou);
  CHECK(iou > 0.85);
}

TEST_CASE("UnderwaterSegmenter with the fast guided filter agrees with the exact one", "[segment][underwater]") {
  UnderwaterSegmenter::Options exact_options;
  exact_options.dehazer.guided_subsample = 1;
  const UnderwaterSegmenter exact(exact_options), fast;
  REQUIRE(fast.options().dehazer.guided_subsample == 4);
  for (unsigned seed : {41u, 44u}) {
    const test::LabelledImage scene = test::underwater_scene(cv::Size(640, 480), seed);
    const double agreement = test::iou(fast.segment({scene.image}), exact.segment({scene.image}));
    std::printf("UnderwaterSegmenter, fast vs exact guided filter, synthetic 640x480 seed %u: mask IoU %.4f\n", seed,
                agreement);
    CHECK(agreement > 0.97);
  }
  double fast_iou = 0.0, exact_iou = 0.0;
  const auto samples = test::suim_samples();
  for (const test::SuimSample& sample : samples) {
    fast_iou += test::iou(fast.segment({sample.image}), sample.reject) / double(samples.size());
    exact_iou += test::iou(exact.segment({sample.image}), sample.reject) / double(samples.size());
  }
  std::printf("UnderwaterSegmenter on SUIM, mean IoU: fast guided filter %.3f, exact %.3f\n", fast_iou, exact_iou);
  CHECK(std::abs(fast_iou - exact_iou) < 0.02);
}

TEST_CASE("UnderwaterSegmenter on the 8 SUIM photographs (reject = water, divers, robots, fish)",
          "[segment][underwater][suim]") {
  std::printf("UnderwaterSegmenter (default options) on SUIM test images:\n");
  const SuimFigures figures = suim_figures(UnderwaterSegmenter(), true);
  std::printf("  mean IoU %.3f, mean pixel accuracy %.3f\n", figures.mean_iou, figures.mean_accuracy);
  const SuimFigures plain = suim_figures(UnderwaterSegmenter({.dehaze = false}), false);
  std::printf("  without dehazing: mean IoU %.3f, mean pixel accuracy %.3f\n", plain.mean_iou, plain.mean_accuracy);
  // Measured 0.716 (never tuned on these eight, as their README asks); the bound guards against regressions.
  CHECK(figures.mean_iou > 0.65);
}

TEST_CASE("UnderwaterSegmenter rejects bad options", "[segment][underwater]") {
  REQUIRE_THROWS_AS(UnderwaterSegmenter({.median_size = 4}), InputError);
  REQUIRE_THROWS_AS(UnderwaterSegmenter({.gradient_threshold = 0.0}), InputError);
  REQUIRE_THROWS_AS(UnderwaterSegmenter({.opening_radius = -2}), InputError);
  REQUIRE_THROWS_AS(UnderwaterSegmenter({.dehazer = {.t0 = 2.0}}), InputError);
}
