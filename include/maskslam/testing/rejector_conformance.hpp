#pragma once

// Conformance suite for FeatureRejector models, in the manner of Sophus' LieGroupTests: call it from a
// Catch2 test case on your own rejector and it checks the contract of concepts/rejector.hpp on a textured
// frame and its predecessor:
//
//   TEST_CASE("my rejector") { maskslam::testing::check_rejector_conformance(MyRejector{}); }
//
// Checked, for contexts without and with a mask (partly and wholly masked), without and with a previous
// frame, and without descriptors: one decision per keypoint; the same decisions again from the same
// instance and from a fresh copy; an empty result for no keypoints; InputError for a mask of the wrong
// size or type, descriptor rows that do not match, a keypoint outside the image and an empty image size.

#include <catch2/catch.hpp>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <utility>
#include <vector>

#include "maskslam/concepts/rejector.hpp"
#include "maskslam/error.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/testing/synthetic_texture.hpp"

namespace maskslam::testing {

/// Runs the conformance checks on copies of `prototype` (see the top of this file).
template <class R>
void check_rejector_conformance(const R& prototype) {
  static_assert(check_feature_rejector<R>());
  const cv::Size size(320, 240);
  const cv::Mat image = synthetic_texture(size, 20261212);
  cv::Mat earlier;
  cv::warpAffine(image, earlier, cv::Matx23d(1, 0, -3, 0, 1, 2), size, cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  OrbExtractorOptions extractor_options;
  extractor_options.n_features = 300;
  const OrbExtractor extractor(extractor_options);
  const OrbFeatures current = extractor.extract(image);
  const OrbFeatures previous = extractor.extract(earlier);
  REQUIRE(current.keypoints.size() > 100);

  cv::Mat partial_mask(size, CV_8UC1, cv::Scalar(0));
  partial_mask(cv::Rect(0, 0, size.width * 2 / 5, size.height)).setTo(255);
  const cv::Mat full_mask(size, CV_8UC1, cv::Scalar(255));
  const auto context = [&](const cv::Mat& mask, bool with_previous, bool with_descriptors) {
    RejectionContext c;
    c.image_size = size;
    c.mask = mask;
    if (with_descriptors) c.descriptors = current.descriptors;
    if (with_previous) {
      c.previous_keypoints = previous.keypoints;
      c.previous_descriptors = previous.descriptors;
    }
    return c;
  };
  const std::vector<std::pair<std::string, RejectionContext>> contexts = {
      {"no mask, no previous frame", context(cv::Mat(), false, true)},
      {"40% masked", context(partial_mask, false, true)},
      {"all masked", context(full_mask, false, true)},
      {"previous frame", context(cv::Mat(), true, true)},
      {"previous frame and 40% masked", context(partial_mask, true, true)},
      {"previous frame, all masked", context(full_mask, true, true)},
      {"no descriptors", context(partial_mask, true, false)},
  };
  for (const auto& [name, ctx] : contexts) {
    INFO("context: " << name);
    R rejector = prototype;
    const std::vector<bool> decisions = rejector.keep(current.keypoints, ctx);
    REQUIRE(decisions.size() == current.keypoints.size());
    CHECK(rejector.keep(current.keypoints, ctx) == decisions);
    R copy = prototype;
    CHECK(copy.keep(current.keypoints, ctx) == decisions);

    RejectionContext no_keypoints = ctx;
    no_keypoints.descriptors = cv::Mat();
    CHECK(rejector.keep({}, no_keypoints).empty());
  }

  R rejector = prototype;
  const RejectionContext good = context(partial_mask, true, true);
  RejectionContext bad = good;
  bad.mask = cv::Mat(size.height + 1, size.width, CV_8UC1, cv::Scalar(0));
  CHECK_THROWS_AS(rejector.keep(current.keypoints, bad), InputError);
  bad = good;
  bad.mask = cv::Mat(size, CV_32FC1, cv::Scalar(0));
  CHECK_THROWS_AS(rejector.keep(current.keypoints, bad), InputError);
  bad = good;
  bad.descriptors = current.descriptors.rowRange(1, current.descriptors.rows);
  CHECK_THROWS_AS(rejector.keep(current.keypoints, bad), InputError);
  bad = good;
  bad.previous_descriptors = previous.descriptors.rowRange(1, previous.descriptors.rows);
  CHECK_THROWS_AS(rejector.keep(current.keypoints, bad), InputError);
  bad = good;
  bad.image_size = cv::Size(0, 0);
  bad.mask = cv::Mat();
  CHECK_THROWS_AS(rejector.keep(current.keypoints, bad), InputError);
  std::vector<cv::KeyPoint> outside = current.keypoints;
  outside.front().pt = cv::Point2f(static_cast<float>(size.width) + 5.0f, 10.0f);
  CHECK_THROWS_AS(rejector.keep(outside, good), InputError);
}

}  // namespace maskslam::testing
