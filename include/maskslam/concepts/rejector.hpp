#pragma once

// A FeatureRejector decides which keypoints of a frame are kept for tracking and mapping. The contract,
// checked by maskslam::testing::check_rejector_conformance:
// - keep(keypoints, context) returns one bool per keypoint, in order: true = keep, false = drop. It never
//   reorders, adds or edits keypoints;
// - keypoints are in level-0 pixels of the current image (cv::KeyPoint::pt, octave = pyramid level) and lie
//   inside context.image_size;
// - context.mask is empty or CV_8UC1 of context.image_size, non-zero = reject (segmenters write 255);
// - context.descriptors is empty or one CV_8UC1 row of 32 bytes per keypoint; previous_keypoints and
//   previous_descriptors describe the previous frame the same way (empty on the first frame, or when the
//   caller has none);
// - a malformed context (wrong mask size or type, descriptor rows that do not match) throws
//   maskslam::InputError naming the offending value; an empty keypoint list gives an empty result;
// - the result depends only on the arguments: calling keep twice with the same arguments, on the same or
//   on a copied rejector, gives the same answer.
// Rejectors are held by value (copyable) and called from one thread at a time, frame after frame.

#include <concepts>
#include <opencv2/core.hpp>
#include <span>
#include <vector>

namespace maskslam {

/// What the System hands a rejector besides the keypoints.
struct RejectionContext {
  /// Size of the current image in pixels.
  cv::Size image_size;
  /// Empty, or CV_8UC1 of image_size; non-zero pixels are not to be trusted.
  cv::Mat mask;
  /// Empty, or the current keypoints' descriptors, one row each (CV_8UC1, 32 columns).
  cv::Mat descriptors;
  /// The previous frame's keypoints (level-0 pixels); empty on the first frame.
  std::span<const cv::KeyPoint> previous_keypoints;
  /// The previous frame's descriptors, one row per previous keypoint, or empty.
  cv::Mat previous_descriptors;
};

template <class R>
concept FeatureRejector = std::copy_constructible<R> &&
    requires(R& rejector, const std::vector<cv::KeyPoint>& keypoints, const RejectionContext& context) {
  { rejector.keep(keypoints, context) } -> std::same_as<std::vector<bool>>;
};

/// Optional extension: a rejector that rejects by mask can name the pixels the ORB extractor should not spend
/// features on (CV_8UC1 of the mask's size, non-zero = avoid), so the budget goes to what it will keep.
/// System uses it when SystemOptions::extract_with_mask is set; rejectors without it get unmasked extraction.
template <class R>
concept ProvidesExtractionMask = requires(const R& rejector, const cv::Mat& mask) {
  { rejector.extraction_mask(mask) } -> std::same_as<cv::Mat>;
};

namespace detail {

template <class R>
inline constexpr bool kHasKeepMember = requires(R& rejector, const std::vector<cv::KeyPoint>& keypoints,
                                                const RejectionContext& context) {
  rejector.keep(keypoints, context);
};

template <class R>
inline constexpr bool kKeepReturnsBools = requires(R& rejector, const std::vector<cv::KeyPoint>& keypoints,
                                                   const RejectionContext& context) {
  { rejector.keep(keypoints, context) } -> std::same_as<std::vector<bool>>;
};

}  // namespace detail

/// True when R models FeatureRejector; `static_assert(check_feature_rejector<R>())` instead reports which
/// requirement failed, one line each.
template <class R>
consteval bool check_feature_rejector() {
  static_assert(
      std::copy_constructible<R>,
      "FeatureRejector: the type must be copy-constructible, it is held by value (see concepts/rejector.hpp)");
  static_assert(detail::kHasKeepMember<R>,
                "FeatureRejector: needs a member `std::vector<bool> keep(const std::vector<cv::KeyPoint>&, const "
                "maskslam::RejectionContext&)` (see concepts/rejector.hpp)");
  static_assert(!detail::kHasKeepMember<R> || detail::kKeepReturnsBools<R>,
                "FeatureRejector: keep() must return std::vector<bool>, one per keypoint (see concepts/rejector.hpp)");
  return FeatureRejector<R>;
}

}  // namespace maskslam
