#include <catch2/catch.hpp>

#include "maskslam/concepts/segmenter.hpp"
#include "maskslam/error.hpp"
#include "maskslam/segment/endoscope.hpp"
#include "maskslam/segment/ground_truth.hpp"
#include "maskslam/segment/mask_ops.hpp"
#include "maskslam/segment/motion.hpp"
#include "maskslam/segment/no_segmenter.hpp"
#include "maskslam/segment/underwater.hpp"
#include "maskslam/segment/union.hpp"
#include "maskslam/segment/with_fallback.hpp"
#include "maskslam/testing/segmenter_conformance.hpp"

using namespace maskslam;

namespace {

struct ReturnsBool {
  bool segment(const SegmentationInput&) { return true; }
};
struct TakesMatOnly {
  cv::Mat segment(const cv::Mat& image) { return image; }
};
struct NotMovable {
  NotMovable() = default;
  NotMovable(NotMovable&&) = delete;
  cv::Mat segment(const SegmentationInput&) { return {}; }
};
struct ConstSegmenter {
  cv::Mat segment(const SegmentationInput& input) const { return cv::Mat::zeros(input.image.size(), CV_8UC1); }
};

// Breaks three rules: accepts any type, returns 0/1 instead of 0/255, and reuses one buffer.
struct SloppySegmenter {
  cv::Mat buffer;
  cv::Mat segment(const SegmentationInput& input) {
    buffer.create(input.image.size(), CV_8UC1);
    buffer.setTo(static_cast<int>(input.timestamp * 10) % 2);
    return buffer;
  }
};

}  // namespace

static_assert(Segmenter<NoSegmenter> && Segmenter<GroundTruthMasks> && Segmenter<EndoscopeSegmenter>);
static_assert(Segmenter<MotionSegmenter> && Segmenter<UnderwaterSegmenter> && Segmenter<ConstSegmenter>);
static_assert(Segmenter<UnionSegmenter<EndoscopeSegmenter, MotionSegmenter>>);
static_assert(check_segmenter<UnionSegmenter<UnderwaterSegmenter, MotionSegmenter>>());

TEST_CASE("Broken types fail the Segmenter concept, each for its own reason", "[segment][concept]") {
  CHECK_FALSE(Segmenter<ReturnsBool>);
  CHECK(detail::kHasSegmentMember<ReturnsBool>);
  CHECK_FALSE(detail::kSegmentReturnsMat<ReturnsBool>);
  CHECK_FALSE(Segmenter<TakesMatOnly>);
  CHECK_FALSE(detail::kHasSegmentMember<TakesMatOnly>);
  CHECK_FALSE(Segmenter<NotMovable>);
  CHECK(detail::kSegmentReturnsMat<NotMovable>);
  CHECK_FALSE(Segmenter<int>);
}

TEST_CASE("The conformance check catches a segmenter that breaks the contract", "[segment][conformance]") {
  const auto report = testing::check_segmenter_conformance([] { return SloppySegmenter{}; }, testing::conformance_frames());
  INFO(report.summary());
  REQUIRE_FALSE(report.passed());
  const std::string text = report.summary();
  CHECK(text.find("neither 0 nor 255") != std::string::npos);
  CHECK(text.find("overwrote") != std::string::npos);
  CHECK(text.find("an empty image: accepted") != std::string::npos);
  CHECK(text.find("a CV_32FC1 image: accepted") != std::string::npos);
}

TEST_CASE("Every shipped segmenter passes the conformance check", "[segment][conformance]") {
  const auto frames = testing::conformance_frames();
  const auto check = [&](auto make) {
    const auto report = testing::check_segmenter_conformance(make, frames);
    INFO(report.summary());
    CHECK(report.passed());
  };
  check([] { return NoSegmenter{}; });
  check([] { return GroundTruthMasks{}; });
  check([] { return GroundTruthMasks(GroundTruthMasks::Options{.dilation_radius_px = 2}); });
  check([] { return EndoscopeSegmenter{}; });
  check([] { return MotionSegmenter{}; });
  check([] { return UnderwaterSegmenter{}; });
  check([] { return UnionSegmenter<EndoscopeSegmenter, MotionSegmenter>{}; });
  using Parallel = UnionSegmenter<UnderwaterSegmenter, MotionSegmenter>;
  check([] { return Parallel({}, {}, Parallel::Options{.parallel = true}); });
  check([] { return WithFallback<MotionSegmenter, EndoscopeSegmenter>{}; });
}

namespace {

// A fallback that breaks the contract (0/1 values) is caught like a primary that does.
struct SloppyFallback {
  cv::Mat segment(const SegmentationInput& input) { return GroundTruthMasks{}.segment(input); }
  cv::Mat segment_fallback(const SegmentationInput& input) { return cv::Mat::ones(input.image.size(), CV_8UC1); }
};

}  // namespace

static_assert(ProvidesFallbackSegmentation<SloppyFallback> && !ProvidesFallbackSegmentation<MotionSegmenter>);

TEST_CASE("The conformance check holds a segmenter's fallback to the same contract", "[segment][conformance]") {
  const auto report =
      testing::check_segmenter_conformance([] { return SloppyFallback{}; }, testing::conformance_frames());
  INFO(report.summary());
  CHECK(report.failures.size() == testing::conformance_frames().size());
  CHECK(report.summary().find("neither 0 nor 255") != std::string::npos);
}

TEST_CASE("GroundTruthMasks reports a missing or misfit mask", "[segment][ground_truth]") {
  const cv::Mat image(48, 64, CV_8UC3, cv::Scalar::all(90));
  GroundTruthMasks masks;
  REQUIRE_THROWS_AS(masks.segment({image, 1.5, nullptr}), InputError);
  REQUIRE_THROWS_WITH(masks.segment({image, 1.5, nullptr}), Catch::Contains("has no ground-truth mask"));
  const cv::Mat small(24, 32, CV_8UC1, cv::Scalar(255));
  REQUIRE_THROWS_WITH(masks.segment({image, 2.0, &small}), Catch::Contains("CV_8UC1 32x24, expected CV_8UC1 64x48"));
  const cv::Mat wide(48, 64, CV_16UC1, cv::Scalar(255));
  REQUIRE_THROWS_WITH(masks.segment({image, 2.0, &wide}), Catch::Contains("CV_16UC1"));
  REQUIRE_THROWS_AS(GroundTruthMasks(GroundTruthMasks::Options{.dilation_radius_px = -1}), InputError);
}

TEST_CASE("GroundTruthMasks binarises and dilates the dataset mask", "[segment][ground_truth]") {
  const cv::Mat image(40, 40, CV_8UC1, cv::Scalar(90));
  cv::Mat truth = cv::Mat::zeros(40, 40, CV_8UC1);
  truth.at<uchar>(20, 20) = 1;
  truth.at<uchar>(5, 5) = 255;
  const cv::Mat plain = GroundTruthMasks().segment({image, 0.0, &truth});
  CHECK(cv::countNonZero(plain) == 2);
  CHECK(plain.at<uchar>(20, 20) == 255);
  const cv::Mat grown = GroundTruthMasks(GroundTruthMasks::Options{.dilation_radius_px = 2}).segment({image, 0.0, &truth});
  // Two isolated pixels grow into two disjoint copies of the structuring element.
  CHECK(cv::countNonZero(grown) == 2 * cv::countNonZero(detail::disc(2)));
  CHECK(grown.at<uchar>(22, 20) == 255);
  CHECK(grown.at<uchar>(23, 20) == 0);
}

TEST_CASE("NoSegmenter trusts every pixel", "[segment]") {
  const cv::Mat image(30, 50, CV_8UC3, cv::Scalar(10, 200, 30));
  const cv::Mat mask = NoSegmenter().segment({image});
  CHECK(mask.size() == image.size());
  CHECK(cv::countNonZero(mask) == 0);
}

TEST_CASE("UnionSegmenter rejects what either part rejects", "[segment][union]") {
  const cv::Mat image(40, 60, CV_8UC3, cv::Scalar::all(120));
  cv::Mat truth = cv::Mat::zeros(40, 60, CV_8UC1);
  truth(cv::Rect(0, 0, 10, 10)).setTo(255);
  UnionSegmenter<GroundTruthMasks, GroundTruthMasks> both(GroundTruthMasks{}, GroundTruthMasks({.dilation_radius_px = 1}));
  const cv::Mat mask = both.segment({image, 0.0, &truth});
  CHECK(cv::countNonZero(mask) == cv::countNonZero(both.second().segment({image, 0.0, &truth})));
  UnionSegmenter<NoSegmenter, GroundTruthMasks> one;
  CHECK(cv::countNonZero(one.segment({image, 0.0, &truth})) == 100);
}

namespace {

struct HalfSizeMasks {
  cv::Mat segment(const SegmentationInput& input) const {
    return cv::Mat::zeros(input.image.rows / 2, input.image.cols / 2, CV_8UC1);
  }
};

}  // namespace

TEST_CASE("UnionSegmenter names a part that returns a misfit mask", "[segment][union]") {
  const cv::Mat image(40, 60, CV_8UC3, cv::Scalar::all(120));
  UnionSegmenter<NoSegmenter, HalfSizeMasks> broken;
  REQUIRE_THROWS_WITH(broken.segment({image}), Catch::Contains("CV_8UC1 60x40 and CV_8UC1 30x20"));
}
