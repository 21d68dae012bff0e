#include "maskslam/sim/world.hpp"

#include <cmath>
#include <opencv2/core.hpp>
#include <sstream>

#include "maskslam/error.hpp"
#include "maskslam/io/file_sequence.hpp"
#include "maskslam/sim/driving_world.hpp"
#include "maskslam/sim/endoscope_world.hpp"
#include "maskslam/sim/underwater_world.hpp"
#include "camera_effects.hpp"
#include "photo_textures.hpp"
#include "render_core.hpp"

namespace maskslam {

namespace {

// The controller measures coverage on images this many times smaller than the output.
constexpr int kCoverageDownscale = 8;
constexpr int kBisectionSteps = 9;
// Instants averaged for motion blur; odd, so that the middle one is the frame's own.
constexpr int kExposureSamples = 5;

[[noreturn]] void reject(const char* name, double value, const char* requirement) {
  std::ostringstream message;
  message << "WorldOptions: " << name << " = " << value << " must be " << requirement;
  throw InputError(message.str());
}

double fraction_of(const cv::Mat& instances, detail::UntrustedPredicate predicate) {
  std::size_t count = 0;
  for (int y = 0; y < instances.rows; ++y) {
    const int* row = instances.ptr<int>(y);
    for (int x = 0; x < instances.cols; ++x) count += predicate(row[x]) ? 1 : 0;
  }
  return static_cast<double>(count) / static_cast<double>(instances.total());
}

detail::RenderBuffers render_at(const detail::SceneModel& model, const PinholeCamera& camera, double t,
                                const SE3d& T_world_camera, double reach, const detail::RenderOptions& settings) {
  const auto scene = model.build_scene(t, T_world_camera, reach);
  return detail::render_scene(*scene, camera, T_world_camera, settings);
}

// Replaces the image rendered at time t by the mean over the exposure centred on t. Accumulating in double
// keeps a scene that does not change over the exposure bit-identical to the unblurred render. Pixels that
// are trusted at t but show an untrusted instance at another instant take that instance, so the mask covers
// the whole smear.
void blur_over_exposure(const detail::SceneModel& model, const PinholeCamera& camera, double t, double reach,
                        const detail::RenderOptions& settings, detail::RenderBuffers& buffers) {
  const WorldOptions& options = model.options();
  cv::Mat sum;
  buffers.image.convertTo(sum, CV_64FC3);
  const cv::Mat centre_instances = buffers.instances.clone();
  for (int k = 0; k < kExposureSamples; ++k) {
    const double offset = (static_cast<double>(k) / (kExposureSamples - 1) - 0.5) * options.exposure / options.fps;
    if (offset == 0.0) continue;
    const detail::RenderBuffers sub =
        render_at(model, camera, t + offset, model.T_world_camera_at(t + offset), reach, settings);
    cv::Mat sub_image;
    sub.image.convertTo(sub_image, CV_64FC3);
    sum += sub_image;
    for (int y = 0; y < sum.rows; ++y) {
      const int* centre = centre_instances.ptr<int>(y);
      const int* seen = sub.instances.ptr<int>(y);
      const float* seen_depth = sub.depth.ptr<float>(y);
      int* ids = buffers.instances.ptr<int>(y);
      float* depth = buffers.depth.ptr<float>(y);
      for (int x = 0; x < sum.cols; ++x) {
        if (ids[x] != centre[x] || settings.untrusted(centre[x]) || !settings.untrusted(seen[x])) continue;
        ids[x] = seen[x];
        depth[x] = seen_depth[x];
      }
    }
  }
  sum.convertTo(buffers.image, CV_32FC3, 1.0 / kExposureSamples);
}

}  // namespace

void WorldOptions::validate() const {
  if (width < 32 || width > 8192) reject("width", width, "in [32, 8192]");
  if (height < 32 || height > 8192) reject("height", height, "in [32, 8192]");
  // A million frames is nine hours at 30 Hz; the path and its poses are laid out up front for all of them.
  if (frames < 1 || frames > 1000000) reject("frames", frames, "in [1, 1000000]");
  // The TUM files are named by their timestamps to the microsecond, so frames closer than that would share one.
  if (!(fps > 0 && fps <= 10000)) reject("fps", fps, "in (0, 10000]");
  if (object_count < 0 || object_count > 64) reject("object_count", object_count, "in [0, 64]");
  if (!(object_speed >= 0) || !std::isfinite(object_speed)) reject("object_speed", object_speed, "finite and >= 0");
  if (!(object_size > 0) || !std::isfinite(object_size)) reject("object_size", object_size, "finite and > 0");
  if (!std::isfinite(dynamic_fraction) || dynamic_fraction >= 1.0)
    reject("dynamic_fraction", dynamic_fraction, "below 1 (negative: uncontrolled)");
  if (!(object_reach >= 0 && object_reach <= 1)) reject("object_reach", object_reach, "in [0, 1]");
  if (!(noise_sigma >= 0) || !std::isfinite(noise_sigma)) reject("noise_sigma", noise_sigma, "finite and >= 0");
  if (!(camera_speed >= 0 && camera_speed <= 1)) reject("camera_speed", camera_speed, "in [0, 1]");
  if (!(exposure > 0 && exposure <= 1)) reject("exposure", exposure, "in (0, 1]");
  // The gain stays positive (at most 0.9 below 1), and channels drift apart by at most half.
  if (!(gain_amplitude >= 0 && gain_amplitude <= 0.9)) reject("gain_amplitude", gain_amplitude, "in [0, 0.9]");
  if (!(white_balance_amplitude >= 0 && white_balance_amplitude <= 0.5))
    reject("white_balance_amplitude", white_balance_amplitude, "in [0, 0.5]");
  if (!(gain_period >= 0.1 && gain_period <= 10000)) reject("gain_period", gain_period, "in [0.1, 10000]");
  if (!(defocus_radius >= 0 && defocus_radius <= 20)) reject("defocus_radius", defocus_radius, "in [0, 20]");
  if (!(focus_distance >= 0) || !std::isfinite(focus_distance))
    reject("focus_distance", focus_distance, "finite and >= 0");
  const struct {
    const char* name;
    double value;
  } coefficients[] = {{"distortion.k1", distortion.k1}, {"distortion.k2", distortion.k2}, {"distortion.p1", distortion.p1},
                      {"distortion.p2", distortion.p2}, {"distortion.k3", distortion.k3}};
  // Only a bound against nonsense: whether the lens maps every pixel to one ray depends on the world's focal
  // length, which the world checks.
  for (const auto& c : coefficients) {
    if (!(c.value >= -1 && c.value <= 1)) reject(c.name, c.value, "in [-1, 1]");
  }
  if (jpeg_quality < 0 || jpeg_quality > 100) reject("jpeg_quality", jpeg_quality, "in [1, 100] (0: none)");
  if (!(image_circle >= 0 && image_circle <= 1)) reject("image_circle", image_circle, "in [0, 1]");
  if (!(haze_density >= 0) || !std::isfinite(haze_density)) reject("haze_density", haze_density, "finite and >= 0");
  for (int c = 0; c < 3; ++c) {
    if (!(haze_colour[c] >= 0 && haze_colour[c] <= 255)) reject("haze_colour", haze_colour[c], "in [0, 255] per channel");
  }
  if (!(wet_specular >= 0 && wet_specular <= 4)) reject("wet_specular", wet_specular, "in [0, 4]");
  if (!(water_turbidity >= 0 && water_turbidity <= 10)) reject("water_turbidity", water_turbidity, "in [0, 10]");
  if (!(caustics >= 0 && caustics <= 1)) reject("caustics", caustics, "in [0, 1]");
  // The flakes are solids the renderer bins per tile; beyond this they would dominate its cost.
  if (marine_snow < 0 || marine_snow > 20000) reject("marine_snow", marine_snow, "in [0, 20000]");
  if (!(cloud_shadows >= 0 && cloud_shadows <= 1)) reject("cloud_shadows", cloud_shadows, "in [0, 1]");
  if (!(photo_strength >= 0 && photo_strength <= 1)) reject("photo_strength", photo_strength, "in [0, 1]");
  detail::image_files(photo_textures, "photo_textures");  // throws for a missing path or a folder without images
  // Only a bound against nonsense: whether the shifted camera stays in free space is the caller's to choose
  // (the endoscope's lumen is 4 cm across, the road several metres).
  const double offset = camera_offset.allFinite() ? camera_offset.cwiseAbs().maxCoeff() : camera_offset.sum();
  if (!(offset <= 10)) reject("camera_offset", offset, "finite and within 10 m in each axis");
  if (!(camera_pitch >= -90 && camera_pitch <= 90)) reject("camera_pitch", camera_pitch, "in [-90, 90] degrees");
}

World::World(std::shared_ptr<const detail::SceneModel> model)
    : model_(std::move(model)), lens_(detail::make_lens_map(model_->camera(), model_->options().distortion)) {}

const std::string& World::name() const { return model_->name(); }
const WorldOptions& World::options() const { return model_->options(); }
const PinholeCamera& World::camera() const { return lens_ ? lens_->distorted : model_->camera(); }
int World::frame_count() const { return model_->options().frames; }
double World::timestamp(int frame) const { return model_->time(frame); }

SE3d World::T_world_camera(int frame) const {
  if (frame < 0 || frame >= frame_count()) {
    throw InputError("World " + name() + ": frame " + std::to_string(frame) + " outside [0, " +
                     std::to_string(frame_count()) + ")");
  }
  return model_->T_world_camera(frame);
}

Trajectory World::trajectory() const {
  Trajectory trajectory;
  trajectory.reserve(static_cast<std::size_t>(frame_count()));
  for (int i = 0; i < frame_count(); ++i) trajectory.push_back({timestamp(i), model_->T_world_camera(i)});
  return trajectory;
}

double World::choose_reach(int frame, const SE3d& T_world_camera) const {
  const WorldOptions& options = model_->options();
  if (options.dynamic_fraction < 0) return options.object_reach;
  PinholeCamera small = model_->camera();
  small.width = std::max(8, small.width / kCoverageDownscale);
  small.height = std::max(8, small.height / kCoverageDownscale);
  const double sx = static_cast<double>(small.width) / model_->camera().width;
  const double sy = static_cast<double>(small.height) / model_->camera().height;
  small.fx *= sx;
  small.fy *= sy;
  small.cx = (small.cx + 0.5) * sx - 0.5;
  small.cy = (small.cy + 0.5) * sy - 0.5;
  detail::RenderOptions settings;
  settings.antialias = false;
  settings.shade = false;
  // The first pass traces the environment; the others reuse its distances.
  cv::Mat environment;
  const auto coverage = [&](double reach) {
    const auto scene = model_->build_scene(model_->time(frame), T_world_camera, reach);
    detail::RenderBuffers ids = detail::render_scene(*scene, small, T_world_camera, settings);
    // The fraction is of the frame the circle leaves, as RenderedFrame::dynamic_fraction counts it.
    if (options.image_circle > 0) detail::apply_image_circle(options.image_circle, small, ids);
    if (settings.environment == nullptr) {
      environment = ids.environment;
      settings.environment = &environment;
    }
    return fraction_of(ids.instances, detail::moving_instance);
  };
  // Coverage grows with the reach; bisect for the target.
  double lo = 0.0;
  double hi = 1.0;
  if (coverage(hi) <= options.dynamic_fraction) return hi;
  for (int step = 0; step < kBisectionSteps; ++step) {
    const double mid = 0.5 * (lo + hi);
    (coverage(mid) < options.dynamic_fraction ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

RenderedFrame World::render(int frame) const {
  RenderedFrame out;
  out.index = frame;
  out.T_world_camera = T_world_camera(frame);
  out.timestamp = timestamp(frame);
  const WorldOptions& options = model_->options();
  const double reach = options.moving_objects ? choose_reach(frame, out.T_world_camera) : 0.0;
  detail::RenderOptions settings;
  settings.antialias = options.antialias;
  settings.vignetting = options.vignetting;
  settings.untrusted = model_->untrusted();
  const PinholeCamera& canvas = lens_ ? lens_->canvas : model_->camera();
  if (lens_) settings.vignetting_half_diagonal = 0.5 * std::hypot(options.width, options.height);
  detail::RenderBuffers buffers = render_at(*model_, canvas, out.timestamp, out.T_world_camera, reach, settings);
  if (options.motion_blur) blur_over_exposure(*model_, canvas, out.timestamp, reach, settings, buffers);
  // Haze and defocus before the lens resampling: they read the canvas depth of the same pixels.
  if (options.haze_density > 0) detail::apply_haze(options, canvas, buffers);
  if (options.defocus_radius > 0) detail::apply_defocus(options, buffers.depth, buffers.image);
  if (lens_) detail::apply_lens(*lens_, buffers);
  // The field stop sits behind the lens, so the circle is round in the distorted image.
  const cv::Mat outside_circle =
      options.image_circle > 0 ? detail::apply_image_circle(options.image_circle, camera(), buffers) : cv::Mat();
  if (options.gain_amplitude > 0 || options.white_balance_amplitude > 0) {
    cv::multiply(buffers.image, cv::Scalar(camera_gain(options, out.timestamp)), buffers.image);
  }
  if (options.noise_sigma > 0) {
    // Serial and seeded per frame, so noise does not depend on the thread count or the rendering order.
    cv::RNG rng(detail::camera_seed(options) * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(frame) + 1);
    cv::Mat noise(buffers.image.size(), CV_32FC3);
    rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(options.noise_sigma));
    buffers.image += noise;
  }
  buffers.image.convertTo(out.image, CV_8UC3);
  model_->decorate(frame, out.T_world_camera, out.image, buffers.instances);
  // After the overlays: a recorder burns them in before it compresses.
  if (options.jpeg_quality > 0) detail::apply_jpeg(options.jpeg_quality, out.image);
  out.instances = buffers.instances;
  out.depth = buffers.depth;
  out.depth.setTo(0.0f, out.instances < kStaticInstance);
  const detail::UntrustedPredicate untrusted = model_->untrusted();
  out.mask = cv::Mat(out.instances.size(), CV_8UC1);
  for (int y = 0; y < out.mask.rows; ++y) {
    const int* ids = out.instances.ptr<int>(y);
    auto* m = out.mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < out.mask.cols; ++x) m[x] = untrusted(ids[x]) ? 255 : 0;
  }
  // Whatever a world's predicate says of structureless pixels, the black surround offers nothing to track.
  if (!outside_circle.empty()) out.mask.setTo(255, outside_circle);
  out.dynamic_fraction = fraction_of(out.instances, detail::moving_instance);
  out.mask_fraction = static_cast<double>(cv::countNonZero(out.mask)) / static_cast<double>(out.mask.total());
  return out;
}

World make_world(const std::string& kind, const WorldOptions& options) {
  if (kind == "endoscope") return EndoscopeWorld(options);
  if (kind == "driving") return DrivingWorld(options);
  if (kind == "underwater") return UnderwaterWorld(options);
  detail::unknown_world(kind);
}

namespace detail {

void unknown_world(const std::string& kind) {
  throw InputError("unknown world '" + kind + "' (expected endoscope, driving or underwater)");
}

}  // namespace detail

EndoscopeWorld::EndoscopeWorld(const WorldOptions& options)
    : World((options.validate(), detail::make_endoscope_model(options))) {}
DrivingWorld::DrivingWorld(const WorldOptions& options)
    : World((options.validate(), detail::make_driving_model(options))) {}
UnderwaterWorld::UnderwaterWorld(const WorldOptions& options)
    : World((options.validate(), detail::make_underwater_model(options))) {}

}  // namespace maskslam
