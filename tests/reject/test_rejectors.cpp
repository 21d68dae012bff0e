#include <catch2/catch.hpp>
#include <cmath>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "maskslam/concepts/rejector.hpp"
#include "maskslam/error.hpp"
#include "maskslam/reject/chained_rejector.hpp"
#include "maskslam/reject/epipolar_rejector.hpp"
#include "maskslam/reject/mask_rejector.hpp"
#include "maskslam/reject/no_rejector.hpp"
#include "maskslam/testing/rejector_conformance.hpp"

using maskslam::ChainedRejector;
using maskslam::EpipolarRejector;
using maskslam::FeatureRejector;
using maskslam::InputError;
using maskslam::MaskRejector;
using maskslam::NoRejector;
using maskslam::RejectionContext;

namespace {

struct NoKeep {};
struct KeepReturnsInts {
  std::vector<int> keep(const std::vector<cv::KeyPoint>&, const RejectionContext&);
};
struct KeepWithoutContext {
  std::vector<bool> keep(const std::vector<cv::KeyPoint>&);
};
struct NotCopyable {
  NotCopyable() = default;
  NotCopyable(const NotCopyable&) = delete;
  std::vector<bool> keep(const std::vector<cv::KeyPoint>&, const RejectionContext&);
};

// Keeps every second keypoint it is shown and remembers what it saw, to observe a chain from inside.
struct KeepEvenAndRecord {
  std::shared_ptr<std::vector<cv::KeyPoint>> seen_keypoints = std::make_shared<std::vector<cv::KeyPoint>>();
  std::shared_ptr<cv::Mat> seen_descriptors = std::make_shared<cv::Mat>();
  std::vector<bool> keep(const std::vector<cv::KeyPoint>& keypoints, const RejectionContext& context) const {
    *seen_keypoints = keypoints;
    *seen_descriptors = context.descriptors;
    std::vector<bool> kept(keypoints.size());
    for (std::size_t i = 0; i < kept.size(); ++i) kept[i] = i % 2 == 0;
    return kept;
  }
};

cv::KeyPoint at(float x, float y) { return cv::KeyPoint(cv::Point2f(x, y), 31.0f, 0.0f, 1.0f, 0); }

RejectionContext with_mask(const cv::Mat& mask) {
  RejectionContext context;
  context.image_size = mask.size();
  context.mask = mask;
  return context;
}

// Two views of a static scene with some points that move between them, projected by a pinhole camera.
struct TwoViews {
  std::vector<cv::KeyPoint> previous;
  std::vector<cv::KeyPoint> current;
  cv::Mat previous_descriptors;
  cv::Mat current_descriptors;
  std::vector<bool> moving;
  std::vector<double> true_epipolar_distance;  // of each current keypoint, under the static scene's F
  RejectionContext context() const {
    RejectionContext c;
    c.image_size = cv::Size(640, 480);
    c.descriptors = current_descriptors;
    c.previous_keypoints = previous;
    c.previous_descriptors = previous_descriptors;
    return c;
  }
};

TwoViews two_views(int n_points, int n_moving) {
  const cv::Matx33d K(500, 0, 320, 0, 500, 240, 0, 0, 1);
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(0.0, 0.015, 0.005), R);
  const cv::Vec3d t(0.15, 0.04, 0.08);  // X_current = R X_previous + t
  const cv::Matx33d tx(0, -t[2], t[1], t[2], 0, -t[0], -t[1], t[0], 0);
  const cv::Matx33d F = K.inv().t() * tx * R * K.inv();
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> x(-3.0, 3.0), y(-2.0, 2.0), z(5.0, 12.0), noise(-0.25, 0.25);
  cv::RNG descriptor_rng(18);
  TwoViews views;
  const auto project = [&](const cv::Vec3d& X) {
    const cv::Vec3d p = K * X;
    return cv::Point2f(static_cast<float>(p[0] / p[2] + noise(rng)), static_cast<float>(p[1] / p[2] + noise(rng)));
  };
  const auto inside = [](cv::Point2f p) { return p.x >= 0 && p.y >= 0 && p.x < 640 && p.y < 480; };
  while (static_cast<int>(views.current.size()) < n_points) {
    const cv::Vec3d X(x(rng), y(rng), z(rng));
    const bool moves = static_cast<int>(views.current.size()) < n_moving;
    // Movers climb 0.4 m between the frames: across the mostly horizontal epipolar lines.
    const cv::Vec3d X_later = moves ? X + cv::Vec3d(0.0, -0.4, 0.0) : X;
    const cv::Point2f before = project(X);
    const cv::Point2f now = project(R * X_later + t);
    if (!inside(before) || !inside(now)) continue;
    views.previous.push_back(at(before.x, before.y));
    views.current.push_back(at(now.x, now.y));
    views.moving.push_back(moves);
    const cv::Vec3d line = F * cv::Vec3d(before.x, before.y, 1.0);
    views.true_epipolar_distance.push_back(std::abs(line.dot(cv::Vec3d(now.x, now.y, 1.0))) /
                                           std::hypot(line[0], line[1]));
    cv::Mat descriptor(1, 32, CV_8UC1);
    descriptor_rng.fill(descriptor, cv::RNG::UNIFORM, 0, 256);
    views.previous_descriptors.push_back(descriptor);
    views.current_descriptors.push_back(descriptor);
  }
  return views;
}

EpipolarRejector wide_epipolar_rejector() {
  maskslam::EpipolarRejectorOptions options;
  options.search_radius = 80.0f;
  return EpipolarRejector(options);
}

}  // namespace

static_assert(!FeatureRejector<NoKeep>);
static_assert(!FeatureRejector<KeepReturnsInts>);
static_assert(!FeatureRejector<KeepWithoutContext>);
static_assert(!FeatureRejector<NotCopyable>);
static_assert(!FeatureRejector<int>);
static_assert(maskslam::check_feature_rejector<NoRejector>());
static_assert(maskslam::check_feature_rejector<MaskRejector>());
static_assert(maskslam::check_feature_rejector<EpipolarRejector>());
static_assert(maskslam::check_feature_rejector<ChainedRejector<MaskRejector, EpipolarRejector>>());
static_assert(maskslam::check_feature_rejector<KeepEvenAndRecord>());

TEST_CASE("Every shipped rejector passes the conformance suite", "[reject]") {
  SECTION("NoRejector") { maskslam::testing::check_rejector_conformance(NoRejector{}); }
  SECTION("MaskRejector") { maskslam::testing::check_rejector_conformance(MaskRejector{}); }
  SECTION("MaskRejector with dilation") {
    maskslam::testing::check_rejector_conformance(MaskRejector({.dilation_radius = 4}));
  }
  SECTION("EpipolarRejector") { maskslam::testing::check_rejector_conformance(EpipolarRejector{}); }
  SECTION("MaskRejector then EpipolarRejector") {
    maskslam::testing::check_rejector_conformance(ChainedRejector<MaskRejector, EpipolarRejector>{});
  }
}

TEST_CASE("NoRejector keeps everything", "[reject]") {
  const cv::Mat mask(80, 100, CV_8UC1, cv::Scalar(255));
  CHECK(NoRejector{}.keep({at(1, 1), at(50, 40), at(99.4f, 79.4f)}, with_mask(mask)) ==
        std::vector<bool>{true, true, true});
}

TEST_CASE("MaskRejector drops keypoints on and near masked pixels", "[reject]") {
  cv::Mat mask(80, 100, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(40, 20, 20, 20)).setTo(255);  // x 40..59, y 20..39
  const std::vector<cv::KeyPoint> keypoints = {
      at(50, 30),     // inside
      at(39.4f, 30),  // rounds to x = 39, one pixel left of the square
      at(39.6f, 30),  // rounds to x = 40, on its edge
      at(37, 30),     // three pixels left
      at(37, 17),     // diagonal from the corner (40, 20): sqrt(18) = 4.24 pixels
      at(10, 70),     // far away
  };
  CHECK(MaskRejector{}.keep(keypoints, with_mask(mask)) == std::vector<bool>{false, true, false, true, true, true});
  CHECK(MaskRejector({.dilation_radius = 1}).keep(keypoints, with_mask(mask)) ==
        std::vector<bool>{false, false, false, true, true, true});
  CHECK(MaskRejector({.dilation_radius = 3}).keep(keypoints, with_mask(mask)) ==
        std::vector<bool>{false, false, false, false, true, true});
  // A disc, not a square: radius 4 does not reach the corner 4.24 pixels away, radius 5 does.
  CHECK(MaskRejector({.dilation_radius = 4}).keep(keypoints, with_mask(mask))[4]);
  CHECK_FALSE(MaskRejector({.dilation_radius = 5}).keep(keypoints, with_mask(mask))[4]);
  // Any non-zero value rejects, and without a mask nothing is dropped.
  mask.at<std::uint8_t>(70, 10) = 1;
  CHECK_FALSE(MaskRejector{}.keep(keypoints, with_mask(mask))[5]);
  RejectionContext unmasked;
  unmasked.image_size = mask.size();
  CHECK(MaskRejector({.dilation_radius = 50}).keep(keypoints, unmasked) == std::vector<bool>(6, true));
  CHECK_THROWS_AS(MaskRejector({.dilation_radius = -1}), InputError);
}

TEST_CASE("EpipolarRejector drops points that move across their epipolar lines", "[reject]") {
  const TwoViews views = two_views(300, 30);
  const std::vector<bool> kept = wide_epipolar_rejector().keep(views.current, views.context());
  int static_kept = 0;
  int static_total = 0;
  int movers_caught = 0;
  int movers_visible = 0;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    if (!views.moving[i]) {
      ++static_total;
      static_kept += kept[i] ? 1 : 0;
    } else if (views.true_epipolar_distance[i] > 3.0) {
      ++movers_visible;
      movers_caught += kept[i] ? 0 : 1;
    }
  }
  INFO("static kept " << static_kept << "/" << static_total << ", movers caught " << movers_caught << "/"
                      << movers_visible);
  REQUIRE(movers_visible >= 25);
  CHECK(movers_caught == movers_visible);
  CHECK(static_kept >= static_total * 98 / 100);
}

TEST_CASE("EpipolarRejector keeps everything it cannot judge", "[reject]") {
  const TwoViews views = two_views(300, 30);
  RejectionContext first_frame = views.context();
  first_frame.previous_keypoints = {};
  first_frame.previous_descriptors = cv::Mat();
  CHECK(wide_epipolar_rejector().keep(views.current, first_frame) == std::vector<bool>(views.current.size(), true));
  // Ten matches are fewer than min_matches = 20.
  const TwoViews few = two_views(10, 3);
  CHECK(wide_epipolar_rejector().keep(few.current, few.context()) == std::vector<bool>(few.current.size(), true));
  // A keypoint without a partner in the previous frame is kept, even when everything else moves.
  TwoViews unmatched = two_views(300, 30);
  unmatched.current_descriptors.row(0).setTo(cv::Scalar(0));
  unmatched.previous_descriptors.row(0).setTo(cv::Scalar(255));
  CHECK(wide_epipolar_rejector().keep(unmatched.current, unmatched.context())[0]);
  CHECK_THROWS_AS(EpipolarRejector({.min_matches = 7}), InputError);
  CHECK_THROWS_AS(EpipolarRejector({.search_radius = 0.0f}), InputError);
  CHECK_THROWS_AS(EpipolarRejector({.ransac_confidence = 1.0}), InputError);
}

TEST_CASE("ChainedRejector shows the second rejector only the survivors of the first", "[reject]") {
  cv::Mat mask(80, 100, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(0, 0, 50, 80)).setTo(255);  // left half
  const std::vector<cv::KeyPoint> keypoints = {at(10, 10), at(60, 10), at(20, 50), at(70, 50), at(80, 60), at(90, 70)};
  cv::Mat descriptors(6, 32, CV_8UC1);
  for (int i = 0; i < 6; ++i) descriptors.row(i).setTo(cv::Scalar(i));
  RejectionContext context = with_mask(mask);
  context.descriptors = descriptors;

  ChainedRejector<MaskRejector, KeepEvenAndRecord> chain;
  const std::vector<bool> kept = chain.keep(keypoints, context);
  // The mask keeps 1, 3, 4, 5; the second stage keeps the 1st and 3rd of those.
  CHECK(kept == std::vector<bool>{false, true, false, false, true, false});
  const std::vector<cv::KeyPoint>& seen = *chain.second().seen_keypoints;
  REQUIRE(seen.size() == 4);
  CHECK(seen[0].pt == keypoints[1].pt);
  CHECK(seen[3].pt == keypoints[5].pt);
  const cv::Mat& seen_descriptors = *chain.second().seen_descriptors;
  REQUIRE(seen_descriptors.rows == 4);
  CHECK(seen_descriptors.at<std::uint8_t>(0, 0) == 1);
  CHECK(seen_descriptors.at<std::uint8_t>(1, 31) == 3);
  CHECK(seen_descriptors.at<std::uint8_t>(3, 7) == 5);
}

TEST_CASE("Mask then epipolar: masked and moving keypoints both go", "[reject]") {
  const TwoViews views = two_views(300, 30);
  // Mask the left third of the image.
  cv::Mat mask(480, 640, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(0, 0, 213, 480)).setTo(255);
  RejectionContext context = views.context();
  context.mask = mask;
  ChainedRejector<MaskRejector, EpipolarRejector> chain(MaskRejector{}, wide_epipolar_rejector());
  const std::vector<bool> kept = chain.keep(views.current, context);
  for (std::size_t i = 0; i < kept.size(); ++i) {
    const bool masked = views.current[i].pt.x < 212.5f;
    if (masked) {
      CHECK_FALSE(kept[i]);
    } else if (views.moving[i] && views.true_epipolar_distance[i] > 3.0) {
      CHECK_FALSE(kept[i]);
    }
  }
  // The static keypoints outside the mask survive both stages.
  int static_unmasked = 0;
  int static_unmasked_kept = 0;
  for (std::size_t i = 0; i < kept.size(); ++i) {
    if (views.moving[i] || views.current[i].pt.x < 212.5f) continue;
    ++static_unmasked;
    static_unmasked_kept += kept[i] ? 1 : 0;
  }
  INFO("static unmasked kept " << static_unmasked_kept << "/" << static_unmasked);
  CHECK(static_unmasked_kept >= static_unmasked * 98 / 100);
}

TEST_CASE("MaskRejector's extraction mask covers exactly the pixels keep() rejects", "[reject][mask]") {
  cv::Mat mask(60, 80, CV_8UC1, cv::Scalar(0));
  cv::rectangle(mask, cv::Rect(30, 20, 10, 8), cv::Scalar(255), cv::FILLED);
  mask.at<std::uint8_t>(5, 5) = 7;
  for (int radius : {0, 1, 4}) {
    const maskslam::MaskRejector rejector({radius});
    const cv::Mat avoid = rejector.extraction_mask(mask);
    REQUIRE(avoid.size() == mask.size());
    std::vector<cv::KeyPoint> keypoints;
    for (int y = 0; y < mask.rows; ++y) {
      for (int x = 0; x < mask.cols; ++x) keypoints.emplace_back(float(x), float(y), 31.f);
    }
    maskslam::RejectionContext context;
    context.image_size = mask.size();
    context.mask = mask;
    const std::vector<bool> kept = rejector.keep(keypoints, context);
    int disagreements = 0;
    for (std::size_t i = 0; i < keypoints.size(); ++i) {
      const bool avoided = avoid.at<std::uint8_t>(int(keypoints[i].pt.y), int(keypoints[i].pt.x)) != 0;
      disagreements += avoided == kept[i];
    }
    CHECK(disagreements == 0);
  }
  const maskslam::ChainedRejector<maskslam::MaskRejector, maskslam::NoRejector> chained;
  CHECK(cv::countNonZero(chained.extraction_mask(mask) != (mask != 0)) == 0);
}
