#include <catch2/catch.hpp>
#include <cstdio>

#include "maskslam/segment/motion.hpp"
#include "real_seg.hpp"
#include "synthetic_scenes.hpp"

using namespace maskslam;

TEST_CASE("MotionSegmenter on the 10 labelled real street frames (reject = people)", "[segment][motion][realseg]") {
  const auto samples = test::street_samples();
  REQUIRE(samples.size() == 10);
  std::printf("MotionSegmenter (default options) on tests/data/real-seg/street, each frame after the one before:\n");
  double mean_iou = 0.0, mean_accuracy = 0.0;
  for (const test::StreetSample& sample : samples) {
    MotionSegmenter segmenter;  // a fresh one per pair: the frames are 75 apart in the clip
    segmenter.segment({sample.previous, 0.0});
    const cv::Mat mask = segmenter.segment({sample.image, 0.1});
    const double iou = test::iou(mask, sample.moving);
    const double accuracy = double(cv::countNonZero(mask == sample.moving)) / double(mask.total());
    std::printf("  %s  IoU %.3f  pixel accuracy %.3f\n", sample.name.c_str(), iou, accuracy);
    mean_iou += iou / double(samples.size());
    mean_accuracy += accuracy / double(samples.size());
  }
  std::printf("  mean IoU %.3f, mean pixel accuracy %.3f\n", mean_iou, mean_accuracy);
  // A regression bound, not a target: measured 0.177 with the defaults (never tuned on these frames, which
  // are the only real labelled street frames here); the margin covers JPEG decoder and flow differences.
  CHECK(mean_iou > 0.12);
}
