#include <catch2/catch.hpp>

#include "maskslam/eval/feature_difference.hpp"

using maskslam::compare_features;
using maskslam::OrbFeatures;

namespace {

OrbFeatures features(std::initializer_list<std::pair<cv::KeyPoint, int>> entries) {
  OrbFeatures f;
  f.descriptors = cv::Mat(static_cast<int>(entries.size()), maskslam::kOrbDescriptorBytes, CV_8UC1, cv::Scalar(0));
  int row = 0;
  for (const auto& [keypoint, first_byte] : entries) {
    f.keypoints.push_back(keypoint);
    f.descriptors.at<std::uint8_t>(row++, 0) = static_cast<std::uint8_t>(first_byte);
  }
  return f;
}

}  // namespace

TEST_CASE("compare_features counts keypoints placed or turned differently, and descriptors that differ", "[eval]") {
  const cv::KeyPoint a({10, 20}, 31, 45.0f, 30.0f, 0);
  const cv::KeyPoint b({50.5f, 60}, 37.2f, 90.0f, 25.0f, 1);
  const cv::KeyPoint c({70, 80}, 31, 10.0f, 22.0f, 0);
  const OrbFeatures reference = features({{a, 1}, {b, 2}, {c, 3}});

  const auto same = compare_features(reference, reference);
  CHECK(same.compared == 3);
  CHECK(same.missing == 0);
  CHECK(same.changed == 0);

  cv::KeyPoint turned = b;
  turned.angle = 91.0f;
  cv::KeyPoint other_level = c;
  other_level.octave = 2;
  const cv::KeyPoint elsewhere({11, 20}, 31, 45.0f, 30.0f, 0);
  // a with one bit flipped, b turned, c on another level, one new point; the order does not matter.
  const auto d = compare_features(reference, features({{elsewhere, 1}, {other_level, 3}, {turned, 2}, {a, 1 | 128}}));
  CHECK(d.compared == 4);
  CHECK(d.missing == 3);
  CHECK(d.changed == 1);
  // The response and size are not part of the identity.
  cv::KeyPoint weaker = a;
  weaker.response = 1.0f;
  CHECK(compare_features(reference, features({{weaker, 1}})).missing == 0);
  CHECK(compare_features(OrbFeatures{}, reference).missing == 3);
  CHECK(compare_features(reference, OrbFeatures{}).compared == 0);
}
