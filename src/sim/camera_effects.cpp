#include "camera_effects.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "maskslam/error.hpp"

namespace maskslam {

namespace {

// The gain wave: three sinusoids, one at the gain period and two at incommensurate fractions of it, with
// weights summing to 1 so the wave stays in [-1, 1]; the slowest dominates, the others keep it aperiodic.
constexpr double kWaveWeights[3] = {0.55, 0.3, 0.15};
constexpr double kWavePeriodDivisors[3] = {1.0, 2.3, 5.1};
// The nearest surfaces blur at most this many times the radius at infinity (a thin lens blurs without
// bound as the depth goes to 0; the layers below would grow with it).
constexpr double kMaxDefocusScale = 2.0;
// Spacing of the blur layers a depth-dependent defocus interpolates between, in pixels of radius.
constexpr double kDefocusLayerStep = 0.5;
// A distortion is refused when the canvas it needs is wider or taller than this many times the image.
constexpr int kMaxCanvasScale = 3;
// Width of the image circle's soft rim as a fraction of its radius: a few pixels, as a field stop slightly
// out of focus gives.
constexpr double kCircleRim = 0.015;

// Smooth wave in [-1, 1] of time t; `slot` picks an independent set of phases.
double gain_wave(std::uint64_t seed, double period, int slot, double t) {
  double wave = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double phase = 2.0 * std::numbers::pi * detail::cell_uniform(seed, slot, k, 0x6a17);
    wave += kWaveWeights[k] * std::sin(2.0 * std::numbers::pi * t * kWavePeriodDivisors[k] / period + phase);
  }
  return wave;
}

// An antialiased disc of `radius` pixels, normalised to sum 1 (radius 0: the identity).
cv::Mat disc_kernel(double radius) {
  const int half = static_cast<int>(std::ceil(radius + 0.5));
  cv::Mat kernel(2 * half + 1, 2 * half + 1, CV_32FC1);
  for (int y = 0; y < kernel.rows; ++y) {
    for (int x = 0; x < kernel.cols; ++x) {
      kernel.at<float>(y, x) =
          static_cast<float>(std::clamp(radius + 0.5 - std::hypot(x - half, y - half), 0.0, 1.0));
    }
  }
  return kernel / cv::sum(kernel)[0];
}

cv::Mat disc_blur(const cv::Mat& image, double radius) {
  cv::Mat out;
  cv::filter2D(image, out, -1, disc_kernel(radius), cv::Point(-1, -1), 0.0, cv::BORDER_REFLECT);
  return out;
}

}  // namespace

cv::Vec3d camera_gain(const WorldOptions& options, double t) {
  const std::uint64_t seed = detail::camera_seed(options);
  const double global = 1.0 + options.gain_amplitude * gain_wave(seed, options.gain_period, 0, t);
  cv::Vec3d gain;
  for (int c = 0; c < 3; ++c) {
    gain[c] = global * (1.0 + options.white_balance_amplitude * gain_wave(seed, options.gain_period, 1 + c, t));
  }
  return gain;
}

WorldOptions with_look(WorldOptions options, const std::string& kind, Look look) {
  struct Preset {
    const char* world;
    double noise_sigma, exposure, defocus_radius, focus_distance, gain_amplitude, white_balance_amplitude, gain_period;
    LensDistortion distortion;
    int jpeg_quality;
    // The scene's look; the options left at their defaults do nothing in the other worlds.
    double image_circle, haze_density, wet_specular, water_turbidity, caustics;
    int marine_snow;
    double cloud_shadows;
  };
  // Chosen by eye, not fitted to real footage: the endoscope's light source pumps its gain and its wide lens
  // bends most, focused at 4 cm; the car's camera has a short shutter and a mild lens; the diver's camera is
  // the noisiest, focused at 2 m, and its colours drift most. The endoscope's image circle is clipped at the
  // top and bottom, as a laparoscope's often is, and a light smoke veils a quarter at 10 cm.
  static constexpr Preset kReal[] = {
      {"endoscope", 3.0, 0.5, 1.5, 0.04, 0.25, 0.03, 6.0, {-0.18, 0.03, 0.0, 0.0, 0.0}, 80, 0.72, 3.0, 1.0, 1.0, 0.0, 0, 0.0},
      {"driving", 2.0, 0.3, 0.8, 0.0, 0.2, 0.03, 10.0, {-0.08, 0.01, 0.0005, -0.0005, 0.0}, 75, 0.0, 0.0, 0.0, 1.0, 0.0, 0, 0.5},
      {"underwater", 4.0, 0.6, 1.2, 2.0, 0.2, 0.06, 8.0, {-0.15, 0.03, 0.0, 0.0, 0.0}, 70, 0.0, 0.0, 0.0, 1.4, 0.3, 1500, 0.0},
  };
  for (const Preset& preset : kReal) {
    if (kind != preset.world) continue;
    if (look == Look::Clean) return options;
    options.noise_sigma = preset.noise_sigma;
    options.motion_blur = true;
    options.exposure = preset.exposure;
    options.defocus_radius = preset.defocus_radius;
    options.focus_distance = preset.focus_distance;
    options.gain_amplitude = preset.gain_amplitude;
    options.white_balance_amplitude = preset.white_balance_amplitude;
    options.gain_period = preset.gain_period;
    options.distortion = preset.distortion;
    options.jpeg_quality = preset.jpeg_quality;
    options.image_circle = preset.image_circle;
    options.haze_density = preset.haze_density;
    options.haze_colour = {210.0, 215.0, 225.0};  // cautery smoke: a warm white under the lamp
    options.wet_specular = preset.wet_specular;
    options.water_turbidity = preset.water_turbidity;
    options.caustics = preset.caustics;
    options.marine_snow = preset.marine_snow;
    options.cloud_shadows = preset.cloud_shadows;
    return options;
  }
  detail::unknown_world(kind);
}

namespace detail {

std::shared_ptr<const LensMap> make_lens_map(const PinholeCamera& camera, const LensDistortion& distortion) {
  if (!distortion.any()) return nullptr;
  auto lens = std::make_shared<LensMap>();
  lens->distorted = camera;
  lens->distorted.k1 = distortion.k1;
  lens->distorted.k2 = distortion.k2;
  lens->distorted.p1 = distortion.p1;
  lens->distorted.p2 = distortion.p2;
  lens->distorted.k3 = distortion.k3;
  const PinholeCamera& d = lens->distorted;
  cv::Mat ideal(camera.height, camera.width, CV_64FC2);
  double x_min = 0.0, y_min = 0.0, x_max = camera.width - 1.0, y_max = camera.height - 1.0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const Eigen::Vector2d xy = d.normalize_pixel(Eigen::Vector2d(u, v));
      const double residual = (d.project(Eigen::Vector3d(xy.x(), xy.y(), 1.0)) - Eigen::Vector2d(u, v)).norm();
      if (!(residual < 1e-6) || !(d.distort_jacobian(xy).determinant() > 0)) {
        std::ostringstream message;
        message << "WorldOptions: distortion k1 = " << d.k1 << ", k2 = " << d.k2 << ", p1 = " << d.p1 << ", p2 = " << d.p2
                << ", k3 = " << d.k3 << " does not map pixel (" << u << ", " << v << ") of the " << camera.width << "x"
                << camera.height << " image (fx = " << camera.fx << ") back to one ray";
        throw InputError(message.str());
      }
      const cv::Vec2d p(camera.fx * xy.x() + camera.cx, camera.fy * xy.y() + camera.cy);
      ideal.at<cv::Vec2d>(v, u) = p;
      x_min = std::min(x_min, p[0]);
      x_max = std::max(x_max, p[0]);
      y_min = std::min(y_min, p[1]);
      y_max = std::max(y_max, p[1]);
    }
  }
  // One pixel beyond the farthest ray, so bilinear sampling never reaches past the canvas.
  const int left = static_cast<int>(std::ceil(-x_min)) + 1;
  const int top = static_cast<int>(std::ceil(-y_min)) + 1;
  const int right = static_cast<int>(std::ceil(x_max - (camera.width - 1))) + 1;
  const int bottom = static_cast<int>(std::ceil(y_max - (camera.height - 1))) + 1;
  lens->canvas = camera;
  lens->canvas.cx += left;
  lens->canvas.cy += top;
  lens->canvas.width += left + right;
  lens->canvas.height += top + bottom;
  if (lens->canvas.width > kMaxCanvasScale * camera.width || lens->canvas.height > kMaxCanvasScale * camera.height) {
    std::ostringstream message;
    message << "WorldOptions: distortion k1 = " << d.k1 << ", k2 = " << d.k2 << " needs a render of "
            << lens->canvas.width << "x" << lens->canvas.height << " for the " << camera.width << "x" << camera.height
            << " image (at most " << kMaxCanvasScale << " times its sides)";
    throw InputError(message.str());
  }
  std::vector<cv::Mat> xy;
  cv::split(ideal + cv::Scalar(left, top), xy);
  xy[0].convertTo(lens->map_x, CV_32FC1);
  xy[1].convertTo(lens->map_y, CV_32FC1);
  return lens;
}

void apply_lens(const LensMap& lens, RenderBuffers& buffers) {
  const auto resample = [&](cv::Mat& buffer, int interpolation) {
    cv::Mat out;
    cv::remap(buffer, out, lens.map_x, lens.map_y, interpolation, cv::BORDER_REPLICATE);
    buffer = out;
  };
  resample(buffers.image, cv::INTER_LINEAR);
  resample(buffers.depth, cv::INTER_NEAREST);
  resample(buffers.instances, cv::INTER_NEAREST);
  buffers.environment = cv::Mat();  // canvas distances; nothing reads them after rendering
}

void apply_defocus(const WorldOptions& options, const cv::Mat& depth, cv::Mat& image) {
  const double radius = options.defocus_radius;
  if (options.focus_distance == 0.0) {
    image = disc_blur(image, radius);
    return;
  }
  // Thin lens: the circle of confusion grows with |1 - focus / z|, reaching `radius` at infinity.
  cv::Mat blur(depth.size(), CV_64FC1);
  double widest = 0.0;
  for (int y = 0; y < depth.rows; ++y) {
    const float* z = depth.ptr<float>(y);
    auto* r = blur.ptr<double>(y);
    for (int x = 0; x < depth.cols; ++x) {
      r[x] = z[x] > 0 ? std::min(radius * std::abs(1.0 - options.focus_distance / z[x]), kMaxDefocusScale * radius)
                      : radius;
      widest = std::max(widest, r[x]);
    }
  }
  // Each pixel interpolates between the two blur layers around its own radius.
  const int layers = std::max(2, static_cast<int>(std::ceil(widest / kDefocusLayerStep)) + 1);
  std::vector<cv::Mat> blurred(static_cast<std::size_t>(layers));
  for (int j = 0; j < layers; ++j) blurred[static_cast<std::size_t>(j)] = disc_blur(image, j * kDefocusLayerStep);
  for (int y = 0; y < image.rows; ++y) {
    const auto* r = blur.ptr<double>(y);
    auto* out = image.ptr<cv::Vec3f>(y);
    for (int x = 0; x < image.cols; ++x) {
      const double level = r[x] / kDefocusLayerStep;
      const int j = std::min(static_cast<int>(level), layers - 2);
      const auto f = static_cast<float>(std::min(level - j, 1.0));
      const auto layer = static_cast<std::size_t>(j);
      out[x] = blurred[layer].at<cv::Vec3f>(y, x) * (1.0f - f) + blurred[layer + 1].at<cv::Vec3f>(y, x) * f;
    }
  }
}

void apply_haze(const WorldOptions& options, const PinholeCamera& camera, RenderBuffers& buffers) {
  const cv::Vec3f colour(options.haze_colour);
  for (int y = 0; y < buffers.image.rows; ++y) {
    const float* z = buffers.depth.ptr<float>(y);
    auto* pixel = buffers.image.ptr<cv::Vec3f>(y);
    const double v = (y - camera.cy) / camera.fy;
    for (int x = 0; x < buffers.image.cols; ++x) {
      const double u = (x - camera.cx) / camera.fx;
      const auto t = static_cast<float>(z[x] > 0 ? std::exp(-options.haze_density * z[x] * std::sqrt(u * u + v * v + 1.0)) : 0.0);
      pixel[x] = pixel[x] * t + colour * (1.0f - t);
    }
  }
}

cv::Mat apply_image_circle(double fraction, const PinholeCamera& camera, RenderBuffers& buffers) {
  const double radius = fraction * 0.5 * std::hypot(camera.width, camera.height);
  const double rim = kCircleRim * radius;
  cv::Mat outside(buffers.image.size(), CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < outside.rows; ++y) {
    auto* pixel = buffers.image.ptr<cv::Vec3f>(y);
    int* ids = buffers.instances.ptr<int>(y);
    auto* out = outside.ptr<std::uint8_t>(y);
    for (int x = 0; x < outside.cols; ++x) {
      const double s = std::clamp((radius - std::hypot(x - camera.cx, y - camera.cy)) / rim, 0.0, 1.0);
      if (s >= 1.0) continue;
      pixel[x] *= static_cast<float>(s * s * (3.0 - 2.0 * s));
      ids[x] = kNoSurfaceInstance;
      out[x] = 255;
    }
  }
  return outside;
}

void apply_jpeg(int quality, cv::Mat& image) {
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, quality})) {
    throw InputError("JPEG compression failed at quality " + std::to_string(quality));
  }
  image = cv::imdecode(bytes, cv::IMREAD_COLOR);
}

}  // namespace detail

}  // namespace maskslam
