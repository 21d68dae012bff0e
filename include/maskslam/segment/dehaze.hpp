#pragma once

// Dark-channel-prior dehazing (He, Sun and Tang, CVPR 2009), with the parameters of the underwater seed:
// the hazy image is I = J t + A (1 - t); in a haze-free image most 15x15 patches hold a pixel dark in some
// channel, so the dark channel of I / A measures 1 - t. The transmission is refined by a guided filter
// guided by the grey image, and the scene is recovered as J = (I - A) / max(t, t0) + A.

#include <opencv2/core.hpp>

namespace maskslam {

/// Removes haze before feature extraction or segmentation; works on BGR and on grey images.
class Dehazer {
 public:
  struct Options {
    /// Side of the square patch of the dark channel, pixels (odd).
    int patch_size = 15;
    /// Fraction of the haze removed, 0..1 (the seed keeps half of it: distant things should look distant).
    double omega = 0.5;
    /// Lower bound of the transmission in the recovery, 0..1; limits noise amplification in dense haze.
    double t0 = 0.6;
    /// The atmospheric light is the mean colour of this fraction of the brightest dark-channel pixels.
    double bright_fraction = 0.001;
    /// Window radius of the guided filter, pixels.
    int guided_radius = 30;
    /// Regularisation of the guided filter, in squared intensity units of a 0..1 grey guide.
    double guided_eps = 1e-3;
    /// The guided filter's coefficients are computed at 1/guided_subsample of the resolution (the fast
    /// guided filter); the transmission is smooth, so 4 changes it by about a hundredth (see
    /// docs/segmenters.md) and saves most of the estimate's time. 1 = the exact filter.
    int guided_subsample = 4;
  };

  /// What dehazing inferred about one image.
  struct Estimate {
    /// Per channel (B, G, R or grey in [0]), 0..255.
    cv::Scalar atmospheric_light;
    /// CV_8UC1, the dark channel of the image.
    cv::Mat dark_channel;
    /// CV_32FC1 in [0, 1], the refined transmission t.
    cv::Mat transmission;
  };

  Dehazer() = default;
  /// InputError for an even or non-positive patch, omega or t0 outside [0, 1], a bright fraction outside
  /// (0, 1], guided_radius < 1, guided_eps <= 0 or guided_subsample < 1.
  explicit Dehazer(const Options& options);

  /// InputError unless the image is a non-empty CV_8UC3 or CV_8UC1.
  Estimate estimate(const cv::Mat& image) const;
  /// The dehazed image, of the input's size and type.
  cv::Mat dehaze(const cv::Mat& image) const;
  /// The recovery step alone, for an estimate made earlier on this image.
  cv::Mat recover(const cv::Mat& image, const Estimate& estimate) const;

  const Options& options() const { return options_; }

 private:
  Options options_;
};

}  // namespace maskslam
