#pragma once

// ORB features in the ORB-SLAM2 manner, with one difference that matters for dynamic scenes: the extractor
// sees the rejection mask, so the feature budget is spent on the static part of the image.
//
//   OrbExtractor extractor;                              // 1000 features, 8 levels, scale 1.2
//   OrbFeatures features = extractor.extract(image, mask);
//   // features.keypoints[i] (level-0 pixels) <-> features.descriptors.row(i) (32 bytes)
//
// Per pyramid level the image is cut into cells of `cell_size` pixels; FAST runs in each cell with
// `ini_th_fast` and, where a cell yields nothing, again with `min_th_fast`. A quadtree then keeps the
// strongest corner of each of N regions so the features cover the image evenly; N per level is geometric in
// the scale (coarse levels hold less image). Corners in cells wholly inside the mask, and corners whose
// FAST ring (3 pixels of their level) touches a masked pixel, are dropped, and a level that cannot fill its
// share hands the rest to the other levels, so the total stays close to n_features when part of the image
// is masked (ORB-SLAM2/3 accept a mask and ignore it). Orientation is the intensity centroid of a radius-15
// disc; descriptors are rBRIEF (the 256 learned pairs of Rublee et al.) on the level image smoothed with a
// 7x7 Gaussian, sigma 2.

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace maskslam {

/// Size in bytes of an ORB descriptor (256 bits).
inline constexpr int kOrbDescriptorBytes = 32;
/// Side of the square patch a keypoint describes, in pixels of its own level.
inline constexpr int kOrbPatchSize = 31;
/// Keypoints lie at least this many pixels inside their level image, so patch and pattern fit.
inline constexpr int kOrbEdge = 19;

/// Keypoints and their descriptors; descriptors.row(i) belongs to keypoints[i].
struct OrbFeatures {
  /// pt in level-0 pixels, octave = pyramid level, size = kOrbPatchSize * scale^octave (level-0 pixels),
  /// angle in degrees [0, 360), response = FAST score.
  std::vector<cv::KeyPoint> keypoints;
  /// CV_8UC1, keypoints.size() rows of kOrbDescriptorBytes; empty when there are no keypoints.
  cv::Mat descriptors;
  /// FAST corners found at ini_th_fast over all levels, and how many of them the mask removed (in a cell it
  /// covers, or with a masked pixel within mask_support_radius): what the mask cost before the budget went
  /// elsewhere. Corners found again at min_th_fast are not counted.
  int corners_detected = 0;
  int corners_masked = 0;
};

/// ORB-SLAM2's feature budget for road scenes (its KITTI settings); n_features' default, 1000, is its budget
/// for 640x480 indoor cameras.
inline constexpr int kRoadSceneFeatures = 2000;
/// Upper bounds of the options, far above any use (ORB-SLAM: 1000-2000 features, 8 levels), so that a typo
/// in a settings file is an error instead of gigabytes of pyramid and keypoint buffers.
inline constexpr int kMaxOrbFeatures = 100000;
inline constexpr int kMaxOrbLevels = 32;

/// Settings of OrbExtractor; the constructor rejects values outside the stated ranges with InputError.
struct OrbExtractorOptions {
  int n_features = 1000;         ///< total budget over all levels, 1..kMaxOrbFeatures
  double scale_factor = 1.2;     ///< ratio between successive levels, > 1
  int n_levels = 8;              ///< pyramid levels, 1..kMaxOrbLevels
  int ini_th_fast = 20;          ///< FAST threshold tried first, 1..255
  int min_th_fast = 7;           ///< FAST threshold for cells where ini_th_fast finds nothing, 1..ini_th_fast
  int cell_size = 30;            ///< FAST grid cell side in level pixels, >= 8
  /// Process the pyramid levels with cv::parallel_for_; the keypoints are the same. A deterministic System
  /// turns it off.
  bool parallel_levels = true;
  /// A corner is dropped when a masked pixel lies within this many pixels of its level (a square),
  /// 0..kOrbEdge.
  /// FAST decides on a ring of radius 3 around the corner: where the ring crosses a moving object's rim, the
  /// corner is made by the rim and moves with it, though its own pixel is static. 0 checks only the corner's
  /// own pixel, as the seeds' rejection does.
  int mask_support_radius = 3;
  /// Orientation and rBRIEF read a disc of radius 15 pixels of the keypoint's level, which near a moving
  /// object holds pixels that move with it. With mask_fill they read the image with the masked pixels
  /// replaced by a smooth fill from the pixels around them (push-pull interpolation), so that nothing under
  /// the mask reaches a descriptor; the mask is first grown by mask_fill_margin level-0 pixels (0..kOrbEdge),
  /// which the corner test then uses too, to take in the rim a binary mask leaves out (anti-aliasing, blur).
  /// It also takes from the descriptors near the mask what the static scene behind it would have given, so
  /// it is off by default, as ORB-SLAM reads the image as it is; the endoscope preset turns it on
  /// (docs/slam.md, "What the mask costs"). Costs about 3 ms a 640x480 frame with a mask.
  bool mask_fill = false;
  int mask_fill_margin = 2;
};

/// The half of extraction that needs no mask: the pyramid, its smoothed levels and each FAST cell's corners
/// at ini_th_fast. System builds it while the segmenter works on the same frame, then finishes it with the
/// mask (OrbExtractor::extract(detection, mask)): the features are those extract(image, mask) gives, bit for
/// bit, since the mask acts only after detection (corners dropped, fallback thresholds, budgets).
struct OrbDetection {
  /// A FAST cell, [x0, x1) x [y0, y1) in its level's pixels, and its corners at ini_th_fast (CellFast).
  struct Cell {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    std::vector<cv::KeyPoint> corners;
  };
  cv::Size image_size;
  std::vector<cv::Mat> pyramid;
  std::vector<cv::Mat> smoothed;
  std::vector<std::vector<Cell>> cells;
};

/// ORB-SLAM2-style ORB extractor that spends its budget outside the rejection mask.
class OrbExtractor {
 public:
  using Options = OrbExtractorOptions;

  OrbExtractor();
  explicit OrbExtractor(const Options& options);

  /// `image` CV_8UC1 or CV_8UC3 (BGR); `mask` empty or CV_8UC1 of the image's size, non-zero = reject.
  /// Throws InputError for an empty image, another type, or a mask of another size or type. A blank or
  /// fully masked image yields no features.
  OrbFeatures extract(const cv::Mat& image, const cv::Mat& mask = cv::Mat()) const;
  /// The mask-free half of extract(image, mask). Same image checks as extract.
  OrbDetection detect(const cv::Mat& image) const;
  /// Finishes a detection of this extractor with the rejection mask (empty or CV_8UC1 of the image's size).
  /// Throws InputError for a detection made with another number of levels or a mask of another size or type.
  OrbFeatures extract(const OrbDetection& detection, const cv::Mat& mask = cv::Mat()) const;

  const Options& options() const noexcept { return options_; }
  /// scale_factor^level: how many level-0 pixels one pixel of `level` spans.
  double scale(int level) const { return scales_.at(static_cast<std::size_t>(level)); }
  /// scale(level)^2, the variance factor ORB-SLAM gives a measurement at that level.
  double level_sigma2(int level) const { return scale(level) * scale(level); }

 private:
  Options options_;
  std::vector<double> scales_;
};

/// Intensity-centroid orientation (degrees, [0, 360)) of the disc of radius 15 around `level_point`
/// (rounded to a pixel) in a CV_8UC1 image; the point must lie at least 15 pixels inside.
float intensity_centroid_angle(const cv::Mat& image, cv::Point2f level_point);

/// rBRIEF descriptor of `level_point` (rounded to a pixel) rotated by `angle_degrees`, sampled from a
/// smoothed CV_8UC1 level image; the point must lie at least kOrbEdge - 1 pixels inside. Writes
/// kOrbDescriptorBytes bytes to `descriptor`; bit j of byte i compares pattern pair 8i + j.
void compute_orb_descriptor(const cv::Mat& smoothed, cv::Point2f level_point, float angle_degrees,
                            std::uint8_t* descriptor);

/// The smoothing compute_orb_descriptor expects: 7x7 Gaussian, sigma 2, reflected border.
cv::Mat smooth_for_orb(const cv::Mat& image);

}  // namespace maskslam
