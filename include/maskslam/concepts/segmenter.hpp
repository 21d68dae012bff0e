#pragma once

// A Segmenter decides which pixels of a frame are not to be trusted (moving things, water, instruments).
// The contract, checked by maskslam::testing::check_segmenter_conformance:
// - segment(input) returns a CV_8UC1 mask of exactly input.image's size; every value is 0 or 255,
//   255 = reject (a keypoint there is dropped), 0 = static, usable for tracking;
// - input.image is CV_8UC1 (grey) or CV_8UC3 (BGR), as a Sequence yields it; an empty image or one of
//   any other type throws maskslam::InputError naming the segmenter and the offending type or size,
//   and a model that needs colour may refuse grey the same way;
// - input.timestamp is in seconds and strictly increases over calls; stateful segmenters (motion) may use
//   it, the others ignore it;
// - input.ground_truth_mask is the Sequence frame's mask when the dataset has one, else nullptr; only
//   GroundTruthMasks reads it;
// - the returned mask owns its pixels: a later call never overwrites an earlier result, and the input
//   image is never modified;
// - the same sequence of inputs given to a freshly constructed segmenter yields the same masks.
// Segmenters are held by value (movable) and called from one thread at a time, frame after frame.

#include <concepts>
#include <opencv2/core.hpp>

namespace maskslam {

/// What the System hands a segmenter for one frame.
struct SegmentationInput {
  const cv::Mat& image;
  double timestamp = 0.0;
  const cv::Mat* ground_truth_mask = nullptr;
};

template <class S>
concept Segmenter = std::movable<S> && requires(S& segmenter, const SegmentationInput& input) {
  { segmenter.segment(input) } -> std::same_as<cv::Mat>;
};

/// A segmenter that can also mask a frame with a cheaper rule of its own, for frames whose carried mask has
/// grown stale (SystemOptions::max_mask_age_s); an empty result means it has none, and the carried mask is
/// grown instead. segment_fallback() may run on the tracking thread while segment() runs on the segmentation
/// thread, so the two must share no state (segment/with_fallback.hpp).
template <class S>
concept ProvidesFallbackSegmentation = Segmenter<S> && requires(S& segmenter, const SegmentationInput& input) {
  { segmenter.segment_fallback(input) } -> std::same_as<cv::Mat>;
};

namespace detail {

template <class S>
inline constexpr bool kHasSegmentMember = requires(S& segmenter, const SegmentationInput& input) {
  segmenter.segment(input);
};

template <class S>
inline constexpr bool kSegmentReturnsMat = requires(S& segmenter, const SegmentationInput& input) {
  { segmenter.segment(input) } -> std::same_as<cv::Mat>;
};

}  // namespace detail

/// True when S models Segmenter; `static_assert(check_segmenter<S>())` instead reports which requirement
/// failed, one line each.
template <class S>
consteval bool check_segmenter() {
  static_assert(std::movable<S>, "Segmenter: the type must be movable, it is held by value (see concepts/segmenter.hpp)");
  static_assert(detail::kHasSegmentMember<S>,
                "Segmenter: needs a member `cv::Mat segment(const maskslam::SegmentationInput&)` (see concepts/segmenter.hpp)");
  static_assert(!detail::kHasSegmentMember<S> || detail::kSegmentReturnsMat<S>,
                "Segmenter: segment() must return cv::Mat by value, a CV_8UC1 0/255 mask (see concepts/segmenter.hpp)");
  return Segmenter<S>;
}

}  // namespace maskslam
