#pragma once

// A conformance check for any Segmenter, shipped or your own, independent of the test framework:
//
//   const auto report = maskslam::testing::check_segmenter_conformance(
//       [] { return MySegmenter(options); }, maskslam::testing::conformance_frames());
//   REQUIRE(report.passed());   // report.summary() lists each broken rule
//
// It checks the rules of concepts/segmenter.hpp: CV_8UC1 masks of the image's size holding only 0 and 255,
// untouched inputs, masks that later calls do not overwrite, identical masks from a fresh instance on the
// same frames, InputError (and no other exception) for an empty image and for types other than CV_8UC1 and
// CV_8UC3, and normal work after such a refusal. The factory is called once per check so that stateful
// segmenters start clean.

#include <concepts>
#include <exception>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <type_traits>
#include <vector>

#include "maskslam/concepts/segmenter.hpp"
#include "maskslam/error.hpp"
#include "maskslam/segment/mask_ops.hpp"

namespace maskslam::testing {

/// One input of the check; ground_truth_mask may stay empty.
struct ConformanceFrame {
  cv::Mat image;
  cv::Mat ground_truth_mask;
};

/// The outcome of check_segmenter_conformance.
struct ConformanceReport {
  std::vector<std::string> failures;

  bool passed() const { return failures.empty(); }
  std::string summary() const {
    std::string text = passed() ? "segmenter conformance: all rules hold" : "segmenter conformance failures:";
    for (const std::string& failure : failures) text += "\n  - " + failure;
    return text;
  }
};

/// `count` BGR frames of a textured scene panning right with a bright square moving down, each with the
/// square as its ground-truth mask; deterministic.
inline std::vector<ConformanceFrame> conformance_frames(cv::Size size = cv::Size(160, 120), int count = 4) {
  cv::RNG rng(20261212);
  cv::Mat texture(size.height, size.width + 4 * count, CV_8UC3);
  rng.fill(texture, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
  cv::GaussianBlur(texture, texture, cv::Size(5, 5), 1.5);
  std::vector<ConformanceFrame> frames;
  for (int k = 0; k < count; ++k) {
    ConformanceFrame frame;
    frame.image = texture(cv::Rect(4 * k, 0, size.width, size.height)).clone();
    frame.ground_truth_mask = cv::Mat::zeros(size, CV_8UC1);
    const cv::Rect square(size.width / 3, size.height / 4 + 3 * k, size.width / 4, size.height / 4);
    cv::rectangle(frame.image, square, cv::Scalar(200, 220, 240), cv::FILLED);
    cv::rectangle(frame.ground_truth_mask, square, cv::Scalar(255), cv::FILLED);
    frames.push_back(std::move(frame));
  }
  return frames;
}

namespace detail {

inline double timestamp_of(std::size_t index) { return 0.1 * static_cast<double>(index + 1); }

inline SegmentationInput input_of(const ConformanceFrame& frame, std::size_t index) {
  return SegmentationInput{frame.image, timestamp_of(index),
                           frame.ground_truth_mask.empty() ? nullptr : &frame.ground_truth_mask};
}

inline bool identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && (a.empty() || cv::norm(a, b, cv::NORM_INF) == 0.0);
}

inline void check_mask(const cv::Mat& mask, const cv::Mat& image, std::size_t index, std::vector<std::string>& failures) {
  const std::string at = "frame " + std::to_string(index) + ": ";
  if (mask.type() != CV_8UC1) {
    failures.push_back(at + "mask type " + maskslam::detail::mat_type_name(mask.type()) + ", expected CV_8UC1");
    return;
  }
  if (mask.size() != image.size()) {
    failures.push_back(at + "mask " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows) +
                       ", expected the image's " + std::to_string(image.cols) + "x" + std::to_string(image.rows));
    return;
  }
  const int other = static_cast<int>(mask.total()) - cv::countNonZero(mask == 0) - cv::countNonZero(mask == 255);
  if (other != 0) failures.push_back(at + std::to_string(other) + " mask values are neither 0 nor 255");
}

template <class Call>
void expect_input_error(Call&& call, const std::string& what, std::vector<std::string>& failures) {
  try {
    call();
    failures.push_back(what + ": accepted, expected maskslam::InputError");
  } catch (const InputError&) {
  } catch (const std::exception& error) {
    failures.push_back(what + ": threw a std::exception that is not maskslam::InputError: " + error.what());
  } catch (...) {
    failures.push_back(what + ": threw something that is not maskslam::InputError");
  }
}

}  // namespace detail

/// Runs every rule on segmenters made by `make_segmenter` (a fresh one per rule) over `frames`, which must
/// be valid input for it (give ground-truth masks for segmenters that read them).
template <class Factory>
  requires std::invocable<Factory&> && Segmenter<std::invoke_result_t<Factory&>>
ConformanceReport check_segmenter_conformance(Factory make_segmenter, const std::vector<ConformanceFrame>& frames) {
  ConformanceReport report;
  auto& failures = report.failures;
  if (frames.empty()) {
    failures.push_back("no frames given");
    return report;
  }

  std::vector<cv::Mat> masks, mask_copies;
  try {
    auto segmenter = make_segmenter();
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const cv::Mat image_before = frames[i].image.clone();
      cv::Mat mask = segmenter.segment(detail::input_of(frames[i], i));
      if (!detail::identical(image_before, frames[i].image)) {
        failures.push_back("frame " + std::to_string(i) + ": segment() modified the input image");
      }
      detail::check_mask(mask, frames[i].image, i, failures);
      mask_copies.push_back(mask.clone());
      masks.push_back(std::move(mask));
    }
  } catch (const std::exception& error) {
    failures.push_back(std::string("valid frames: threw ") + error.what());
    return report;
  }
  for (std::size_t i = 0; i < masks.size(); ++i) {
    if (!detail::identical(masks[i], mask_copies[i])) {
      failures.push_back("frame " + std::to_string(i) + ": a later segment() call overwrote this mask's pixels");
    }
  }

  try {
    auto segmenter = make_segmenter();
    for (std::size_t i = 0; i < frames.size(); ++i) {
      if (!detail::identical(segmenter.segment(detail::input_of(frames[i], i)), mask_copies[i])) {
        failures.push_back("frame " + std::to_string(i) + ": a fresh segmenter gave a different mask (not deterministic)");
      }
    }
  } catch (const std::exception& error) {
    failures.push_back(std::string("determinism run: threw ") + error.what());
  }

  const ConformanceFrame& sample = frames.front();
  const cv::Mat* ground_truth = sample.ground_truth_mask.empty() ? nullptr : &sample.ground_truth_mask;
  struct BadImage {
    cv::Mat image;
    std::string name;
  };
  const std::vector<BadImage> bad_images = {
      {cv::Mat(), "an empty image"},
      {cv::Mat(sample.image.size(), CV_32FC1, cv::Scalar(0.5)), "a CV_32FC1 image"},
      {cv::Mat(sample.image.size(), CV_16UC3, cv::Scalar::all(1000)), "a CV_16UC3 image"},
      {cv::Mat(sample.image.size(), CV_8UC2, cv::Scalar::all(100)), "a CV_8UC2 image"},
  };
  try {
    auto segmenter = make_segmenter();
    for (const BadImage& bad : bad_images) {
      detail::expect_input_error([&] { segmenter.segment(SegmentationInput{bad.image, 0.05, ground_truth}); },
                                 bad.name, failures);
    }
    cv::Mat mask = segmenter.segment(detail::input_of(sample, 0));
    detail::check_mask(mask, sample.image, 0, failures);
  } catch (const std::exception& error) {
    failures.push_back(std::string("valid frame after refused input: threw ") + error.what());
  }

  // The fallback keeps the same contract, or says it has none with an empty mask.
  if constexpr (ProvidesFallbackSegmentation<std::invoke_result_t<Factory&>>) {
    try {
      auto segmenter = make_segmenter();
      for (std::size_t i = 0; i < frames.size(); ++i) {
        const cv::Mat fallback = segmenter.segment_fallback(detail::input_of(frames[i], i));
        if (!fallback.empty()) detail::check_mask(fallback, frames[i].image, i, failures);
      }
    } catch (const std::exception& error) {
      failures.push_back(std::string("segment_fallback on valid frames: threw ") + error.what());
    }
  }
  return report;
}

}  // namespace maskslam::testing
