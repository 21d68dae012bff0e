#pragma once

#include <opencv2/core.hpp>

#include "maskslam/concepts/segmenter.hpp"

namespace maskslam {

/// Weight-free surgical instrument segmentation: instruments are grey metal or specular highlights, tissue
/// is saturated red. Pixels much less saturated than the frame's typical (tissue) saturation are candidates;
/// morphology cleans them, and only connected regions that touch the image border or the dark surround of
/// the endoscope's field of view are kept, because instruments enter the view from outside.
class EndoscopeSegmenter {
 public:
  struct Options {
    /// Frames are resized to this width first (0 = full size); the mask is scaled back. Radii are in pixels
    /// at this size.
    int processing_width = 320;
    /// HSV saturation (0..255) at or below which a pixel may be instrument, whatever the tissue looks like.
    int max_saturation = 70;
    /// The threshold is also at most this fraction of the median saturation of the field of view, so a pale
    /// frame does not become all instrument.
    double relative_saturation = 0.5;
    /// HSV value (0..255) at or above which a pixel is a specular highlight, whatever its saturation.
    int specular_value = 240;
    /// HSV value below which a pixel is outside the field of view (vignette, black surround).
    int min_value = 30;
    /// Opening radius, pixels: removes specks of pale tissue.
    int opening_radius = 2;
    /// Closing radius, pixels: fills texture and reflections on the instrument.
    int closing_radius = 4;
    /// Regions smaller than this fraction of the image are dropped.
    double min_area_fraction = 0.004;
    /// The kept regions grow by this many pixels: keypoints on the instrument's edge see the instrument.
    int dilation_radius = 3;
  };

  EndoscopeSegmenter() = default;
  /// InputError for a negative width, thresholds outside 0..255, a relative saturation outside (0, 1], a negative radius or an
  /// area fraction outside [0, 1).
  explicit EndoscopeSegmenter(const Options& options);

  /// InputError unless the image is a non-empty CV_8UC3 (BGR): the method needs colour.
  cv::Mat segment(const SegmentationInput& input) const;

  const Options& options() const { return options_; }

 private:
  Options options_;
};

}  // namespace maskslam
