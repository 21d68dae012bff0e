#include <catch2/catch.hpp>
#include <cstdio>

#include "maskslam/error.hpp"
#include "maskslam/segment/endoscope.hpp"
#include "synthetic_scenes.hpp"

using namespace maskslam;

namespace {

double endoscope_iou(const test::LabelledImage& scene) {
  return test::iou(EndoscopeSegmenter().segment({scene.image}), scene.mask);
}

}  // namespace

TEST_CASE("EndoscopeSegmenter finds grey shafts entering from the border", "[segment][endoscope]") {
  for (unsigned seed : {11u, 12u, 13u}) {
    for (int shafts : {1, 2}) {
      const test::LabelledImage scene = test::endoscope_scene(cv::Size(320, 256), seed, shafts, false);
      const double iou = endoscope_iou(scene);
      std::printf("EndoscopeSegmenter, synthetic 320x256, seed %u, %d shaft(s): IoU %.3f\n", seed, shafts, iou);
      INFO("seed " << seed << ", " << shafts << " shaft(s)");
      CHECK(iou > 0.8);
    }
  }
}

TEST_CASE("EndoscopeSegmenter scales larger frames to its processing width and back", "[segment][endoscope]") {
  const test::LabelledImage scene = test::endoscope_scene(cv::Size(640, 480), 14, 2, false);
  CHECK(endoscope_iou(scene) > 0.8);
  const cv::Mat full = EndoscopeSegmenter({.processing_width = 0}).segment({scene.image});
  CHECK(test::iou(full, scene.mask) > 0.8);
}

TEST_CASE("EndoscopeSegmenter treats the black surround as the border", "[segment][endoscope]") {
  for (unsigned seed : {21u, 22u}) {
    const test::LabelledImage scene = test::endoscope_scene(cv::Size(320, 256), seed, 2, true);
    INFO("seed " << seed);
    // Highlights on tissue right beside a shaft merge with it: that costs a few points of IoU here.
    CHECK(endoscope_iou(scene) > 0.75);
  }
}

TEST_CASE("EndoscopeSegmenter leaves tissue and its highlights alone", "[segment][endoscope]") {
  const test::LabelledImage scene = test::endoscope_scene(cv::Size(320, 256), 31, 0, false);
  // The scene has specular highlights on tissue but no instrument: they touch no border and stay.
  CHECK(cv::countNonZero(EndoscopeSegmenter().segment({scene.image})) == 0);
  const test::LabelledImage framed = test::endoscope_scene(cv::Size(320, 256), 32, 0, true);
  CHECK(cv::countNonZero(EndoscopeSegmenter().segment({framed.image})) == 0);
}

TEST_CASE("EndoscopeSegmenter needs colour and sane options", "[segment][endoscope]") {
  const cv::Mat grey(64, 64, CV_8UC1, cv::Scalar(100));
  REQUIRE_THROWS_WITH(EndoscopeSegmenter().segment({grey}), Catch::Contains("CV_8UC1") && Catch::Contains("CV_8UC3"));
  REQUIRE_THROWS_AS(EndoscopeSegmenter({.max_saturation = 300}), InputError);
  REQUIRE_THROWS_AS(EndoscopeSegmenter({.relative_saturation = 0.0}), InputError);
  REQUIRE_THROWS_AS(EndoscopeSegmenter({.closing_radius = -1}), InputError);
}
