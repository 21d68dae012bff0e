#pragma once

// Conformance suite for Sequence models (dataset readers, synthetic worlds, your own source): call it from a
// Catch2 test case with a factory that opens the sequence and what you know it holds, and it checks the
// contract of concepts/sequence.hpp on every frame:
//
//   maskslam::testing::SequenceExpectation expected;
//   expected.frames = 4;
//   expected.image_size = {64, 48};
//   expected.frames_with_pose = 4;
//   maskslam::testing::check_sequence_conformance([&] { return MySequence(dir); }, expected);
//
// Checked: the number of frames, and size() where the type states one (before, during and after reading);
// images non-empty, of the stated size and type; timestamps finite and strictly increasing; a source named;
// masks CV_8UC1 of the image's size holding only 0 and 255, depth CV_32FC1 of the image's size, finite and
// non-negative, and ground-truth poses finite with an orthonormal rotation, each as many as stated; the
// poses ground_truth() lists, where the type has one and it is not empty, equal to those the frames carry
// (an empty list means none is offered); next() past the end returns std::nullopt, and keeps doing so;
// frames already returned are not overwritten by later reads; and a second instance from the factory
// yields bit-identical frames.

#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <cmath>
#include <concepts>
#include <cstddef>
#include <cstring>
#include <limits>
#include <optional>
#include <opencv2/core.hpp>
#include <type_traits>
#include <vector>

#include "maskslam/concepts/sequence.hpp"
#include "maskslam/trajectory.hpp"

namespace maskslam::testing {

/// What the sequence under test holds.
struct SequenceExpectation {
  std::size_t frames = 0;
  cv::Size image_size;
  int image_type = CV_8UC3;
  std::size_t frames_with_pose = 0;
  std::size_t frames_with_mask = 0;
  std::size_t frames_with_depth = 0;
};

namespace detail {

inline bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  if (a.empty()) return true;
  const cv::Mat x = a.isContinuous() ? a : a.clone();
  const cv::Mat y = b.isContinuous() ? b : b.clone();
  return std::memcmp(x.data, y.data, x.total() * x.elemSize()) == 0;
}

inline bool same_double_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

inline bool same_pose_bits(const SE3d& a, const SE3d& b) {
  const Eigen::Matrix4d x = a.matrix();
  const Eigen::Matrix4d y = b.matrix();
  return std::memcmp(x.data(), y.data(), sizeof(double) * 16) == 0;
}

inline bool same_frame(const SequenceFrame& a, const SequenceFrame& b) {
  return same_pixels(a.image, b.image) && same_double_bits(a.timestamp, b.timestamp) &&
         a.T_world_camera.has_value() == b.T_world_camera.has_value() &&
         (!a.T_world_camera || same_pose_bits(*a.T_world_camera, *b.T_world_camera)) && same_pixels(a.mask, b.mask) &&
         same_pixels(a.depth, b.depth) && a.source == b.source;
}

inline SequenceFrame deep_copy(const SequenceFrame& frame) {
  SequenceFrame copy = frame;
  copy.image = frame.image.clone();
  copy.mask = frame.mask.clone();
  copy.depth = frame.depth.clone();
  return copy;
}

inline void check_pose(const SE3d& T_world_camera) {
  const Eigen::Matrix4d T = T_world_camera.matrix();
  REQUIRE(T.allFinite());
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  CHECK((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(std::abs(R.determinant() - 1.0) < 1e-9);
}

inline void check_mask(const cv::Mat& mask, const cv::Mat& image) {
  CHECK(mask.type() == CV_8UC1);
  CHECK(mask.size() == image.size());
  if (mask.type() != CV_8UC1) return;
  const int binary = cv::countNonZero(mask == 0) + cv::countNonZero(mask == 255);
  CHECK(binary == static_cast<int>(mask.total()));
}

inline void check_depth(const cv::Mat& depth, const cv::Mat& image) {
  CHECK(depth.type() == CV_32FC1);
  CHECK(depth.size() == image.size());
  if (depth.type() != CV_32FC1) return;
  CHECK(cv::checkRange(depth, true, nullptr, 0.0, std::numeric_limits<float>::max()));
}

template <class S>
constexpr bool kHasSize = requires(const S& sequence) { std::optional<std::size_t>(sequence.size()); };

template <class S>
constexpr bool kHasGroundTruth = requires(const S& sequence) {
  { sequence.ground_truth() } -> std::convertible_to<Trajectory>;
};

// size() of a sequence that has one (a count or an optional count), else nullopt.
template <class S>
std::optional<std::size_t> stated_size(const S& sequence) {
  if constexpr (kHasSize<S>) {
    return std::optional<std::size_t>(sequence.size());
  } else {
    return std::nullopt;
  }
}

}  // namespace detail

/// Runs every rule (see the top of this file) on sequences made by `make_sequence`, a fresh one per pass.
template <class Factory>
  requires std::invocable<Factory&> && Sequence<std::invoke_result_t<Factory&>>
void check_sequence_conformance(Factory make_sequence, const SequenceExpectation& expected) {
  using S = std::invoke_result_t<Factory&>;
  S sequence = make_sequence();
  const std::optional<std::size_t> size_before = detail::stated_size(sequence);
  if (size_before) {
    INFO("size() before reading");
    CHECK(*size_before == expected.frames);
  }

  std::vector<SequenceFrame> frames;
  std::vector<SequenceFrame> copies;
  std::size_t with_pose = 0, with_mask = 0, with_depth = 0;
  while (std::optional<SequenceFrame> frame = sequence.next()) {
    INFO("frame " << frames.size() << " from '" << frame->source << "'");
    CHECK_FALSE(frame->source.empty());
    REQUIRE_FALSE(frame->image.empty());
    CHECK(frame->image.type() == expected.image_type);
    CHECK(frame->image.size() == expected.image_size);
    REQUIRE(std::isfinite(frame->timestamp));
    if (!frames.empty()) CHECK(frame->timestamp > frames.back().timestamp);
    if (frame->T_world_camera) {
      ++with_pose;
      detail::check_pose(*frame->T_world_camera);
    }
    if (!frame->mask.empty()) {
      ++with_mask;
      detail::check_mask(frame->mask, frame->image);
    }
    if (!frame->depth.empty()) {
      ++with_depth;
      detail::check_depth(frame->depth, frame->image);
    }
    CHECK(detail::stated_size(sequence) == size_before);
    copies.push_back(detail::deep_copy(*frame));
    frames.push_back(std::move(*frame));
    // A sequence that never ends would hang the suite; stop well past what it should hold.
    if (frames.size() > expected.frames + 1) break;
  }
  CHECK(frames.size() == expected.frames);
  CHECK(with_pose == expected.frames_with_pose);
  CHECK(with_mask == expected.frames_with_mask);
  CHECK(with_depth == expected.frames_with_depth);
  for (int extra = 0; extra < 3; ++extra) {
    INFO("next() call " << extra + 1 << " past the end");
    CHECK_FALSE(sequence.next().has_value());
  }
  CHECK(detail::stated_size(sequence) == size_before);

  for (std::size_t i = 0; i < frames.size(); ++i) {
    INFO("frame " << i << " kept from '" << copies[i].source << "'");
    CHECK(detail::same_frame(frames[i], copies[i]));
  }

  if constexpr (detail::kHasGroundTruth<S>) {
    INFO("ground_truth() against the frames' poses");
    const Trajectory truth = sequence.ground_truth();
    // Empty means "not offered" (AnySequence around a sequence without ground_truth()).
    if (!truth.empty()) {
      std::vector<const SequenceFrame*> posed;
      for (const SequenceFrame& frame : copies) {
        if (frame.T_world_camera) posed.push_back(&frame);
      }
      REQUIRE(truth.size() == posed.size());
      for (std::size_t k = 0; k < truth.size(); ++k) {
        CHECK(detail::same_double_bits(truth[k].timestamp, posed[k]->timestamp));
        CHECK(detail::same_pose_bits(truth[k].T_world_camera, *posed[k]->T_world_camera));
      }
    }
  }

  S again = make_sequence();
  std::size_t index = 0;
  while (std::optional<SequenceFrame> frame = again.next()) {
    INFO("second read, frame " << index);
    REQUIRE(index < copies.size());
    CHECK(detail::same_frame(*frame, copies[index]));
    ++index;
  }
  CHECK(index == copies.size());
}

}  // namespace maskslam::testing
