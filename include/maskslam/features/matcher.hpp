#pragma once

// Descriptor matching in the ORB-SLAM manner. Every search returns at most one match per query and per
// train keypoint (a train keypoint claimed twice goes to the closer descriptor), sorted by queryIdx, with
// cv::DMatch::distance the Hamming distance:
//
//   KeypointGrid grid(current.keypoints, image.size());
//   auto init  = match_in_window(first, previous_positions, current, grid, 100.0f, {.ratio = 0.9f});
//   auto coarse = match_brute_force(previous, current);
//   auto guided = match_by_projection(projected, map_descriptors, current, grid, {.max_distance = 100});
//
// A match is accepted when its distance is at most max_distance and below ratio x the second-best
// candidate's (Lowe's test; a lone candidate needs no second). With check_orientation, the difference of
// keypoint angles is put in a 30-bin histogram and only matches in the three fullest bins survive (the
// second and third only if they hold at least a tenth of the first): a rigid image motion turns all
// keypoints alike, so the rest are mostly wrong.

#include <climits>
#include <cstdint>
#include <cstring>
#include <opencv2/core.hpp>
#include <span>
#include <vector>

#include "maskslam/features/orb_extractor.hpp"

namespace maskslam {

/// Hamming distance between two descriptors of kOrbDescriptorBytes bytes.
inline int hamming_distance(const std::uint8_t* a, const std::uint8_t* b) noexcept {
  static_assert(kOrbDescriptorBytes == 32, "the bit counting below adds up four 64-bit words");
  std::uint64_t words[4];
  for (int k = 0; k < 4; ++k) {
    std::uint64_t x = 0;
    std::uint64_t y = 0;
    std::memcpy(&x, a + 8 * k, sizeof x);
    std::memcpy(&y, b + 8 * k, sizeof y);
    words[k] = x ^ y;
  }
#if defined(__POPCNT__)
  return __builtin_popcountll(words[0]) + __builtin_popcountll(words[1]) + __builtin_popcountll(words[2]) +
         __builtin_popcountll(words[3]);
#else
  // Without -mpopcnt (Debian's x86-64 baseline) __builtin_popcountll is a call into libgcc per word, which
  // made up a tenth of a whole SLAM run. Counting bits in parallel within each word instead keeps it inline:
  // the four words' per-byte counts add up to at most 32 per byte, are widened to 16-bit lanes (the total
  // reaches 256, one more than a byte holds) and summed by one multiply.
  std::uint64_t bytes = 0;
  for (std::uint64_t w : words) {
    w -= (w >> 1) & 0x5555555555555555ULL;
    w = (w & 0x3333333333333333ULL) + ((w >> 2) & 0x3333333333333333ULL);
    bytes += (w + (w >> 4)) & 0x0f0f0f0f0f0f0f0fULL;
  }
  const std::uint64_t lanes = (bytes & 0x00ff00ff00ff00ffULL) + ((bytes >> 8) & 0x00ff00ff00ff00ffULL);
  return static_cast<int>((lanes * 0x0001000100010001ULL) >> 48);
#endif
}

/// Keypoints with their descriptors, without owning either; descriptors.row(i) belongs to keypoints[i].
/// Throws InputError unless descriptors is CV_8UC1 with kOrbDescriptorBytes columns and one row per
/// keypoint (or empty with no keypoints).
class FeatureView {
 public:
  // Implicit, like std::span from a container: a view converts from what it views.
  FeatureView(const OrbFeatures& features);
  FeatureView(std::span<const cv::KeyPoint> keypoints, const cv::Mat& descriptors);

  std::span<const cv::KeyPoint> keypoints() const noexcept { return keypoints_; }
  const cv::Mat& descriptors() const noexcept { return descriptors_; }
  std::size_t size() const noexcept { return keypoints_.size(); }
  const std::uint8_t* descriptor(std::size_t i) const { return descriptors_.ptr<std::uint8_t>(static_cast<int>(i)); }

 private:
  std::span<const cv::KeyPoint> keypoints_;
  cv::Mat descriptors_;
};

/// Acceptance rules shared by all searches.
struct MatcherOptions {
  int max_distance = 50;  ///< largest Hamming distance accepted (ORB-SLAM uses 50, or 100 when guided)
  float ratio = 0.8f;     ///< best must be below ratio x second best; above 1 only two candidates at distance 0 fail
  bool check_orientation = true;  ///< keep only the dominant bins of the angle-difference histogram
  int octave_window = 1;          ///< guided searches take train octaves within +-this of the reference octave
};

/// Buckets keypoints in square cells so that the keypoints near a pixel are found without a full scan.
class KeypointGrid {
 public:
  KeypointGrid() = default;
  /// Keypoints outside the image are filed in the nearest border cell, so they are still found.
  /// Throws InputError for a non-positive image size or cell size.
  KeypointGrid(std::span<const cv::KeyPoint> keypoints, cv::Size image_size, float cell_size = 10.0f);

  /// Indices, ascending, of the keypoints within `radius` pixels (Euclidean) of `center` whose octave is
  /// in [min_octave, max_octave].
  std::vector<int> query(cv::Point2f center, float radius, int min_octave = 0, int max_octave = INT_MAX) const;
  std::size_t size() const noexcept { return entries_.size(); }

 private:
  struct Entry {
    float x, y;
    int octave;
    int index;
  };
  int cell_of(float coordinate, int cells) const;

  float cell_size_ = 10.0f;
  int cols_ = 0;
  int rows_ = 0;
  std::vector<int> cell_start_;
  std::vector<Entry> entries_;
};

/// Every query keypoint against every train keypoint.
std::vector<cv::DMatch> match_brute_force(const FeatureView& query, const FeatureView& train,
                                          const MatcherOptions& options = {});

/// Query keypoint i against the train keypoints within `radius` pixels of expected[i] (e.g. its position in
/// an earlier frame, as in ORB-SLAM's initialisation) and within options.octave_window of its octave.
/// `train_grid` must index train's keypoints.
std::vector<cv::DMatch> match_in_window(const FeatureView& query, std::span<const cv::Point2f> expected,
                                        const FeatureView& train, const KeypointGrid& train_grid, float radius,
                                        const MatcherOptions& options = {});

/// A map point projected into the image being matched.
struct ProjectedPoint {
  cv::Point2f pixel;    ///< projection, level-0 pixels
  int octave = 0;       ///< predicted pyramid level
  float radius = 0.0f;  ///< search radius, level-0 pixels (typically a multiple of the level's scale)
  float angle = -1.0f;  ///< angle (degrees) of the keypoint the descriptor came from; < 0 skips the rotation check
};

/// Point i (descriptor point_descriptors.row(i)) against the train keypoints within points[i].radius of
/// points[i].pixel and within options.octave_window of points[i].octave. queryIdx indexes `points`.
std::vector<cv::DMatch> match_by_projection(std::span<const ProjectedPoint> points, const cv::Mat& point_descriptors,
                                            const FeatureView& train, const KeypointGrid& train_grid,
                                            const MatcherOptions& options = {});

}  // namespace maskslam
