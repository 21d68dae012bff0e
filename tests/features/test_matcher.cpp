#include <catch2/catch.hpp>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/features/matcher.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/testing/synthetic_texture.hpp"

using maskslam::FeatureView;
using maskslam::InputError;
using maskslam::KeypointGrid;
using maskslam::MatcherOptions;
using maskslam::OrbFeatures;

namespace {

const cv::Size kImageSize(640, 480);

// Two views of one texture related by a known affine warp (first -> second).
struct WarpedPair {
  cv::Matx23d warp;
  OrbFeatures first;
  OrbFeatures second;
};

WarpedPair warped_pair(const cv::Matx23d& warp) {
  const cv::Mat image = maskslam::synthetic_texture(kImageSize, 11);
  cv::Mat moved;
  cv::warpAffine(image, moved, warp, kImageSize, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
  const maskslam::OrbExtractor extractor;
  return {warp, extractor.extract(image), extractor.extract(moved)};
}

cv::Point2f apply(const cv::Matx23d& warp, cv::Point2f p) {
  return {static_cast<float>(warp(0, 0) * p.x + warp(0, 1) * p.y + warp(0, 2)),
          static_cast<float>(warp(1, 0) * p.x + warp(1, 1) * p.y + warp(1, 2))};
}

// A match is right when the first keypoint, carried by the warp, lands within 2 pixels of its level
// (the coarser of the two) of the second keypoint.
double fraction_correct(const WarpedPair& pair, const std::vector<cv::DMatch>& matches) {
  if (matches.empty()) return 0.0;
  int correct = 0;
  for (const cv::DMatch& m : matches) {
    const cv::KeyPoint& a = pair.first.keypoints[static_cast<std::size_t>(m.queryIdx)];
    const cv::KeyPoint& b = pair.second.keypoints[static_cast<std::size_t>(m.trainIdx)];
    const double tolerance = 2.0 * std::pow(1.2, std::max(a.octave, b.octave));
    if (cv::norm(apply(pair.warp, a.pt) - b.pt) <= tolerance) ++correct;
  }
  return static_cast<double>(correct) / static_cast<double>(matches.size());
}

cv::Matx23d rotation_about_center(double degrees) {
  const cv::Mat m = cv::getRotationMatrix2D(cv::Point2f(319.5f, 239.5f), degrees, 1.0);
  return cv::Matx23d(m.ptr<double>());
}

bool one_per_train(const std::vector<cv::DMatch>& matches) {
  std::set<int> trains;
  for (const cv::DMatch& m : matches) trains.insert(m.trainIdx);
  return trains.size() == matches.size();
}

// A descriptor that differs from `base` in its first `flips` bits.
cv::Mat flipped(const cv::Mat& base, int flips) {
  cv::Mat out = base.clone();
  for (int bit = 0; bit < flips; ++bit) out.at<std::uint8_t>(0, bit / 8) ^= static_cast<std::uint8_t>(1u << (bit % 8));
  return out;
}

OrbFeatures features_of(const std::vector<cv::Mat>& rows, const std::vector<float>& angles) {
  OrbFeatures f;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    f.keypoints.emplace_back(cv::Point2f(100.0f + static_cast<float>(i), 100.0f), 31.0f, angles[i], 1.0f, 0);
    f.descriptors.push_back(rows[i]);
  }
  return f;
}

cv::Mat random_descriptor(cv::RNG& rng) {
  cv::Mat d(1, maskslam::kOrbDescriptorBytes, CV_8UC1);
  rng.fill(d, cv::RNG::UNIFORM, 0, 256);
  return d;
}

}  // namespace

TEST_CASE("Hamming distance equals OpenCV's", "[matcher]") {
  cv::RNG rng(3);
  for (int i = 0; i < 200; ++i) {
    const cv::Mat a = random_descriptor(rng);
    const cv::Mat b = i % 10 == 0 ? a.clone() : random_descriptor(rng);
    CHECK(maskslam::hamming_distance(a.ptr<std::uint8_t>(), b.ptr<std::uint8_t>()) ==
          static_cast<int>(cv::norm(a, b, cv::NORM_HAMMING)));
  }
  // All 256 bits differ: the largest distance, one more than a byte can count.
  const cv::Mat a = random_descriptor(rng);
  cv::Mat complement;
  cv::bitwise_not(a, complement);
  CHECK(maskslam::hamming_distance(a.ptr<std::uint8_t>(), complement.ptr<std::uint8_t>()) == 256);
}

TEST_CASE("KeypointGrid finds exactly what a full scan finds", "[matcher]") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> x(-20.0f, 660.0f), y(-20.0f, 500.0f), radius(0.0f, 60.0f);
  std::uniform_int_distribution<int> octave(0, 7);
  std::vector<cv::KeyPoint> keypoints;
  for (int i = 0; i < 600; ++i) keypoints.emplace_back(cv::Point2f(x(rng), y(rng)), 31.0f, 0.0f, 0.0f, octave(rng));
  const KeypointGrid grid(keypoints, kImageSize, 16.0f);
  REQUIRE(grid.size() == keypoints.size());
  for (int q = 0; q < 300; ++q) {
    const cv::Point2f center(x(rng), y(rng));
    const float r = radius(rng);
    const int low = octave(rng);
    const int high = low + octave(rng) % 3;
    std::vector<int> expected;
    for (int i = 0; i < static_cast<int>(keypoints.size()); ++i) {
      const cv::KeyPoint& k = keypoints[static_cast<std::size_t>(i)];
      const float dx = k.pt.x - center.x;
      const float dy = k.pt.y - center.y;
      if (dx * dx + dy * dy <= r * r && k.octave >= low && k.octave <= high) expected.push_back(i);
    }
    REQUIRE(grid.query(center, r, low, high) == expected);
  }
  CHECK_THROWS_AS(KeypointGrid(keypoints, cv::Size(0, 480)), InputError);
  CHECK_THROWS_AS(KeypointGrid(keypoints, kImageSize, 0.0f), InputError);
}

TEST_CASE("Brute-force matching recovers a known shift", "[matcher]") {
  const WarpedPair pair = warped_pair(cv::Matx23d(1, 0, 12.3, 0, 1, -7.6));
  const std::vector<cv::DMatch> matches = maskslam::match_brute_force(pair.first, pair.second);
  INFO("matches " << matches.size() << ", correct " << fraction_correct(pair, matches));
  CHECK(matches.size() >= 400);
  CHECK(fraction_correct(pair, matches) >= 0.95);
  CHECK(one_per_train(matches));
  for (std::size_t i = 1; i < matches.size(); ++i) CHECK(matches[i - 1].queryIdx < matches[i].queryIdx);
}

TEST_CASE("Brute-force matching recovers a known rotation", "[matcher]") {
  const WarpedPair pair = warped_pair(rotation_about_center(25.0));
  const std::vector<cv::DMatch> matches = maskslam::match_brute_force(pair.first, pair.second);
  INFO("matches " << matches.size() << ", correct " << fraction_correct(pair, matches));
  CHECK(matches.size() >= 300);
  CHECK(fraction_correct(pair, matches) >= 0.95);
  // The image turned by 25 degrees (counter-clockwise on screen), so every keypoint angle drops by 25.
  double sum = 0.0;
  for (const cv::DMatch& m : matches) {
    double d = pair.first.keypoints[static_cast<std::size_t>(m.queryIdx)].angle -
               pair.second.keypoints[static_cast<std::size_t>(m.trainIdx)].angle;
    sum += std::remainder(d, 360.0);
  }
  CHECK(sum / static_cast<double>(matches.size()) == Approx(25.0).margin(2.0));
}

TEST_CASE("Window search matches within the radius of the expected positions", "[matcher]") {
  const WarpedPair pair = warped_pair(cv::Matx23d(1, 0, 9.0, 0, 1, 11.0));
  std::vector<cv::Point2f> expected;
  for (const cv::KeyPoint& k : pair.first.keypoints) expected.push_back(k.pt);
  const KeypointGrid grid(pair.second.keypoints, kImageSize);
  const std::vector<cv::DMatch> matches =
      maskslam::match_in_window(pair.first, expected, pair.second, grid, 20.0f, {.ratio = 0.9f});
  INFO("matches " << matches.size() << ", correct " << fraction_correct(pair, matches));
  CHECK(matches.size() >= 400);
  CHECK(fraction_correct(pair, matches) >= 0.95);
  for (const cv::DMatch& m : matches) {
    const cv::KeyPoint& a = pair.first.keypoints[static_cast<std::size_t>(m.queryIdx)];
    const cv::KeyPoint& b = pair.second.keypoints[static_cast<std::size_t>(m.trainIdx)];
    CHECK(cv::norm(b.pt - a.pt) <= 20.0);
    CHECK(std::abs(a.octave - b.octave) <= 1);
  }
  // The true partners are 14.2 pixels away: a 5-pixel window cannot hold them.
  const auto near = maskslam::match_in_window(pair.first, expected, pair.second, grid, 5.0f);
  CHECK(fraction_correct(pair, near) < 0.05);
  CHECK_THROWS_AS(maskslam::match_in_window(pair.first, std::span(expected).subspan(1), pair.second, grid, 20.0f),
                  InputError);
  CHECK_THROWS_AS(maskslam::match_in_window(pair.first, expected, pair.second, grid, 0.0f), InputError);
  const KeypointGrid partial(std::span(pair.second.keypoints).subspan(1), kImageSize);
  CHECK_THROWS_AS(maskslam::match_in_window(pair.first, expected, pair.second, partial, 20.0f), InputError);
}

TEST_CASE("Guided search by projection finds the projected keypoints", "[matcher]") {
  const WarpedPair pair = warped_pair(rotation_about_center(10.0));
  std::vector<maskslam::ProjectedPoint> points;
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> noise(-1.0f, 1.0f);
  for (const cv::KeyPoint& k : pair.first.keypoints) {
    const float scale = static_cast<float>(std::pow(1.2, k.octave));
    points.push_back({apply(pair.warp, k.pt) + cv::Point2f(noise(rng), noise(rng)), k.octave, 4.0f * scale, k.angle});
  }
  const KeypointGrid grid(pair.second.keypoints, kImageSize);
  const std::vector<cv::DMatch> matches =
      maskslam::match_by_projection(points, pair.first.descriptors, pair.second, grid, {.max_distance = 100});
  // Guided search must find at least the right matches an exhaustive search finds.
  const std::vector<cv::DMatch> exhaustive = maskslam::match_brute_force(pair.first, pair.second);
  const double right = static_cast<double>(matches.size()) * fraction_correct(pair, matches);
  const double right_exhaustive = static_cast<double>(exhaustive.size()) * fraction_correct(pair, exhaustive);
  INFO("matches " << matches.size() << " of " << points.size() << ", correct " << fraction_correct(pair, matches)
                  << "; exhaustive " << exhaustive.size() << ", correct " << fraction_correct(pair, exhaustive));
  CHECK(matches.size() >= 400);
  CHECK(fraction_correct(pair, matches) >= 0.95);
  CHECK(right >= right_exhaustive);
  CHECK(one_per_train(matches));
  CHECK_THROWS_AS(maskslam::match_by_projection(points, pair.first.descriptors.rowRange(1, 10), pair.second, grid),
                  InputError);
  points.front().radius = -1.0f;
  CHECK_THROWS_AS(maskslam::match_by_projection(points, pair.first.descriptors, pair.second, grid), InputError);
}

TEST_CASE("Distance and ratio tests on hand-made descriptors", "[matcher]") {
  cv::RNG rng(21);
  const cv::Mat base = random_descriptor(rng);
  const OrbFeatures query = features_of({base}, {0.0f});
  const MatcherOptions options{.check_orientation = false};
  // Best 10 against second 11: 10 < 0.8 * 11 fails.
  CHECK(
      maskslam::match_brute_force(query, features_of({flipped(base, 10), flipped(base, 11)}, {0, 0}), options).empty());
  // Best 10 against second 20 passes, and the match names the closer train keypoint.
  const auto clear =
      maskslam::match_brute_force(query, features_of({flipped(base, 20), flipped(base, 10)}, {0, 0}), options);
  REQUIRE(clear.size() == 1);
  CHECK(clear[0].trainIdx == 1);
  CHECK(clear[0].distance == 10.0f);
  // A lone candidate needs no ratio, but must be within max_distance.
  CHECK(maskslam::match_brute_force(query, features_of({flipped(base, 50)}, {0}), options).size() == 1);
  CHECK(maskslam::match_brute_force(query, features_of({flipped(base, 51)}, {0}), options).empty());
}

TEST_CASE("A train keypoint goes to the closest query", "[matcher]") {
  cv::RNG rng(22);
  const cv::Mat base = random_descriptor(rng);
  const OrbFeatures query = features_of({flipped(base, 5), flipped(base, 3), random_descriptor(rng)}, {0, 0, 0});
  const OrbFeatures train = features_of({base}, {0});
  const auto matches = maskslam::match_brute_force(query, train, {.check_orientation = false});
  REQUIRE(matches.size() == 1);
  CHECK(matches[0].queryIdx == 1);
  CHECK(matches[0].trainIdx == 0);
}

TEST_CASE("The rotation histogram drops matches that turn unlike the rest", "[matcher]") {
  cv::RNG rng(23);
  std::vector<cv::Mat> rows;
  std::vector<float> query_angles;
  std::vector<float> train_angles;
  // 15 matches turning by 40 degrees, 5 turning by 100, 150, 200, 250 and 300: one each per bin, under a tenth of 15.
  for (int i = 0; i < 20; ++i) {
    rows.push_back(random_descriptor(rng));
    query_angles.push_back(50.0f + static_cast<float>(i));
    const float turn = i < 15 ? 40.0f : 100.0f + 50.0f * static_cast<float>(i - 15);
    train_angles.push_back(std::fmod(query_angles.back() - turn + 360.0f, 360.0f));
  }
  const OrbFeatures query = features_of(rows, query_angles);
  const OrbFeatures train = features_of(rows, train_angles);
  CHECK(maskslam::match_brute_force(query, train, {.check_orientation = false}).size() == 20);
  const auto checked = maskslam::match_brute_force(query, train);
  REQUIRE(checked.size() == 15);
  for (const cv::DMatch& m : checked) CHECK(m.queryIdx < 15);
}

TEST_CASE("FeatureView rejects descriptors that do not fit the keypoints", "[matcher]") {
  OrbFeatures features =
      features_of({cv::Mat(1, 32, CV_8UC1, cv::Scalar(0)), cv::Mat(1, 32, CV_8UC1, cv::Scalar(1))}, {0, 0});
  CHECK_NOTHROW(FeatureView(features));
  CHECK_THROWS_AS(FeatureView(features.keypoints, features.descriptors.rowRange(0, 1)), InputError);
  CHECK_THROWS_AS(FeatureView(features.keypoints, cv::Mat(2, 16, CV_8UC1)), InputError);
  CHECK_THROWS_AS(FeatureView(features.keypoints, cv::Mat(2, 32, CV_32FC1)), InputError);
  CHECK_NOTHROW(FeatureView(std::span<const cv::KeyPoint>(), cv::Mat()));
}
