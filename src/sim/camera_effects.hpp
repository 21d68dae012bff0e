#pragma once

// The camera model applied to a ray-cast frame (WorldOptions' defocus, lens distortion, gain drift, JPEG).
// Each is a pure function of the options and the frame, so renders stay independent of the thread count.

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>

#include "maskslam/geometry/camera.hpp"
#include "maskslam/sim/world.hpp"
#include "render_core.hpp"

namespace maskslam::detail {

// Seeds everything random about the camera (sensor noise, gain drift): noise_seed, or the world's seed.
inline std::uint64_t camera_seed(const WorldOptions& options) {
  return options.noise_seed != 0 ? options.noise_seed : options.seed;
}

// Where each pixel of a distorted image looks in a pinhole render of a wider canvas.
struct LensMap {
  PinholeCamera distorted;  // the world's intrinsics with the distortion, as camera.yaml carries them
  PinholeCamera canvas;     // no distortion, the same focal lengths, widened to every ray the image sees
  cv::Mat map_x;            // CV_32FC1: canvas column seen by each output pixel
  cv::Mat map_y;            // CV_32FC1: canvas row
};

// nullptr when `distortion` is all zeros. InputError when it does not map every pixel of `camera`'s image
// back to one ray (Newton fails or the Jacobian folds), or would need a canvas over 3 times the image's side.
std::shared_ptr<const LensMap> make_lens_map(const PinholeCamera& camera, const LensDistortion& distortion);

// Resamples a canvas render onto the distorted image: colour bilinear; depth and instances nearest, so
// every label and depth is one that a ray of the render produced.
void apply_lens(const LensMap& lens, RenderBuffers& buffers);

// Disc blur of the CV_32FC3 image by options' circle of confusion, from the z-depth (0 = at infinity).
void apply_defocus(const WorldOptions& options, const cv::Mat& depth, cv::Mat& image);

// Veils the CV_32FC3 image with options' haze along each pixel's ray through `camera` (depth 0: fully).
void apply_haze(const WorldOptions& options, const PinholeCamera& camera, RenderBuffers& buffers);

// Blackens the image beyond the image circle of `fraction` times half the diagonal round camera's principal
// point, darkening a soft rim inside it, and gives rim and surround kNoSurfaceInstance. Returns them, CV_8UC1 255.
cv::Mat apply_image_circle(double fraction, const PinholeCamera& camera, RenderBuffers& buffers);

// JPEG round trip of a CV_8UC3 image at `quality` (1..100), in memory.
void apply_jpeg(int quality, cv::Mat& image);

}  // namespace maskslam::detail
