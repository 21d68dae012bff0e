#include <catch2/catch.hpp>
#include <cstdio>

#include "maskslam/error.hpp"
#include "maskslam/segment/motion.hpp"
#include "synthetic_scenes.hpp"

using namespace maskslam;

namespace {

cv::Mat segment_pair(MotionSegmenter& segmenter, const test::MotionPair& pair) {
  const cv::Mat first = segmenter.segment({pair.previous.image, 0.0});
  REQUIRE(cv::countNonZero(first) == 0);
  return segmenter.segment({pair.current.image, 0.04});
}

}  // namespace

TEST_CASE("MotionSegmenter finds an object moving against the camera's epipolar geometry", "[segment][motion]") {
  for (unsigned seed : {1u, 2u, 3u}) {
    const test::MotionPair pair = test::motion_pair(cv::Size(320, 240), seed, {0.12, 0.0, 0.05}, {0.0, 0.08, 0.0});
    MotionSegmenter segmenter;
    const double iou = test::iou(segment_pair(segmenter, pair), pair.current.mask);
    std::printf("MotionSegmenter, synthetic 320x240 pair, seed %u: IoU %.3f\n", seed, iou);
    INFO("seed " << seed << ": IoU " << iou);
    CHECK(iou > 0.6);
  }
}

TEST_CASE("MotionSegmenter works at full resolution and with grey input", "[segment][motion]") {
  const test::MotionPair pair = test::motion_pair(cv::Size(320, 240), 4, {0.1, 0.02, 0.0}, {0.0, -0.07, 0.03});
  MotionSegmenter segmenter({.processing_width = 0});
  cv::Mat previous, current;
  cv::cvtColor(pair.previous.image, previous, cv::COLOR_BGR2GRAY);
  cv::cvtColor(pair.current.image, current, cv::COLOR_BGR2GRAY);
  segmenter.segment({previous, 1.0});
  const double iou = test::iou(segmenter.segment({current, 1.1}), pair.current.mask);
  INFO("IoU " << iou);
  CHECK(iou > 0.6);
}

TEST_CASE("MotionSegmenter keeps a static scene seen by a moving camera", "[segment][motion]") {
  const test::MotionPair pair = test::motion_pair(cv::Size(320, 240), 5, {0.12, 0.0, 0.05}, {0, 0, 0}, false);
  MotionSegmenter segmenter;
  const cv::Mat mask = segment_pair(segmenter, pair);
  CHECK(cv::countNonZero(mask) < 0.01 * mask.total());
}

TEST_CASE("MotionSegmenter with a still camera rejects whatever moves", "[segment][motion]") {
  const test::MotionPair pair = test::motion_pair(cv::Size(320, 240), 6, {0.0, 0.0, 0.0}, {0.06, 0.0, 0.0});
  // The generator turns the camera slightly, so the still second frame is made by moving the object alone.
  MotionSegmenter segmenter;
  segmenter.segment({pair.previous.image, 0.0});
  cv::Mat moved = pair.previous.image.clone();
  const cv::Rect box = cv::boundingRect(pair.previous.mask);
  const cv::Rect shifted = box + cv::Point(12, 0);
  pair.previous.image(box).copyTo(moved(shifted));
  cv::Mat truth = cv::Mat::zeros(moved.size(), CV_8UC1);
  truth(shifted).setTo(255);
  // The strip the object left keeps its old pixels, which do not move; it is not in the truth.
  const double iou = test::iou(segmenter.segment({moved, 0.04}), truth);
  INFO("IoU " << iou);
  CHECK(iou > 0.6);
}

TEST_CASE("MotionSegmenter refuses a size change and a timestamp going back", "[segment][motion]") {
  MotionSegmenter segmenter;
  const cv::Mat image(120, 160, CV_8UC3, cv::Scalar::all(50));
  const cv::Mat other(100, 160, CV_8UC3, cv::Scalar::all(50));
  segmenter.segment({image, 1.0});
  REQUIRE_THROWS_WITH(segmenter.segment({other, 2.0}), Catch::Contains("160x100 after frames of 160x120"));
  REQUIRE_THROWS_WITH(segmenter.segment({image, 1.0}), Catch::Contains("strictly increasing"));
  segmenter.reset();
  CHECK(cv::countNonZero(segmenter.segment({other, 0.5})) == 0);
  REQUIRE_THROWS_AS(MotionSegmenter({.grid_step = 0}), InputError);
  REQUIRE_THROWS_AS(MotionSegmenter({.epipolar_threshold_px = 0.0}), InputError);
}
