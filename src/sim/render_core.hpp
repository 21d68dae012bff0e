#pragma once

// Internals of the synthetic worlds: textures, solids, the camera-path spline, the per-frame scene
// interface each world implements, and the ray-casting renderer they share.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "maskslam/geometry/camera.hpp"
#include "maskslam/geometry/se3.hpp"
#include "maskslam/sim/world.hpp"

namespace maskslam::detail {

/// Uniform in [0, 1) from a grid cell, a slot and the seed (splitmix64 hashing), so that procedurally placed
/// structure depends on where it is, not on the order it was built in.
inline double cell_uniform(std::uint64_t seed, int i, int j, int slot) {
  const auto splitmix = [](std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
  };
  const std::uint64_t h = splitmix(seed ^ splitmix(static_cast<std::uint64_t>(i) * 73856093ull ^
                                                   static_cast<std::uint64_t>(j) * 19349663ull ^
                                                   static_cast<std::uint64_t>(slot) * 83492791ull));
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

// atan2 within 2e-8 rad (Abramowitz & Stegun 4.4.49 after reduction to [0, 1]), several times cheaper than
// std::atan2; texture angles need no more.
inline double fast_atan2(double y, double x) {
  const double ax = std::abs(x);
  const double ay = std::abs(y);
  const double big = std::max(ax, ay);
  if (big == 0.0) return 0.0;
  const double a = std::min(ax, ay) / big;
  const double s = a * a;
  double r = a * (1.0 + s * (-0.3333314528 + s * (0.1999355085 + s * (-0.1420889944 + s * (0.1065626393 +
             s * (-0.0752896400 + s * (0.0429096138 + s * (-0.0161657367 + s * 0.0028662257))))))));
  constexpr double kHalfPi = 1.57079632679489661923;
  if (ay > ax) r = kHalfPi - r;
  if (x < 0) r = 2.0 * kHalfPi - r;
  return y < 0 ? -r : r;
}

// A tiling BGR texture with its mip pyramid, addressed in metres. Sampling picks the pyramid level whose
// texel matches the pixel footprint, so distant surfaces neither alias nor shimmer from frame to frame.
class MipTexture {
 public:
  MipTexture() = default;
  // `bgr` is CV_8UC3 with power-of-two sides, seamless across its borders.
  MipTexture(const cv::Mat& bgr, double metres_per_texel);

  // BGR in [0, 1]; `footprint` is the pixel's size on the surface in metres.
  cv::Vec3f sample(double u, double v, double footprint) const;

 private:
  std::vector<cv::Mat> levels_;
  double texels_per_metre_ = 1.0;
};

// Tileable value noise in [0, 1]: a random grid of cells x cells, upsampled bicubically with wrap-around
// (a view into the padded upsampled buffer, as wrap_blur's result is into its padded one).
cv::Mat tileable_noise(int size, int cells, std::mt19937& rng);
// Sum of octaves of tileable_noise, weights halving, normalised to [0, 1].
cv::Mat tileable_fractal(int size, int base_cells, int octaves, std::mt19937& rng);
// Gaussian blur with wrap-around borders (cv::GaussianBlur has no BORDER_WRAP).
cv::Mat wrap_blur(const cv::Mat& image, double sigma);
// Draws a shape on a tiling canvas: `draw(offset)` is called for every copy of the shape, shifted by whole
// tiles, whose bounding box `bounds` meets the canvas.
template <class Draw>
void draw_wrapped(cv::Mat& canvas, const cv::Rect& bounds, Draw draw) {
  const cv::Rect area(0, 0, canvas.cols, canvas.rows);
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const cv::Point offset(dx * canvas.cols, dy * canvas.rows);
      if (((bounds + offset) & area).area() > 0) draw(offset);
    }
  }
}

struct Material {
  const MipTexture* texture = nullptr;
  cv::Vec3f tint{1.0f, 1.0f, 1.0f};
  float specular = 0.0f;
  float shininess = 1.0f;
};

enum class Shape : std::uint8_t { Box, Ellipsoid, Cylinder };

// A solid in its local frame: Box of half extents `half`; Ellipsoid of radii `half`; Cylinder along local z
// of radius half.x() and half length half.z(), capped. Texture coordinates (metres) follow the local frame.
struct Solid {
  Shape shape = Shape::Box;
  Eigen::Matrix3d R_world_local = Eigen::Matrix3d::Identity();
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d half = Eigen::Vector3d::Ones();
  int instance = kStaticInstance;
  int material = 0;
};

struct SurfaceHit {
  double t = kInfinity;
  int instance = kNoSurfaceInstance;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // world frame, facing the ray
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();      // texture coordinates in metres
  int material = -1;
  // A world-specific scalar carried from tracing to shading (paint coverage, surface index).
  float extra = 0.0f;
  // Where a neighbouring ray met the environment (0: unknown); a root finder may start its search there.
  double hint = 0.0;
};

// Replaces `hit` when the solid is hit in front of it.
void intersect_solid(const Solid& solid, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                     SurfaceHit& hit);

// One frame's scene as the renderer sees it: an environment traced analytically by the world, and solids
// (static or moving) the renderer bins into screen tiles.
class FrameScene {
 public:
  virtual ~FrameScene() = default;
  // Nearest environment surface (tube wall, ground, terrain) along the ray if nearer than `hit`.
  virtual void trace_environment(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                 SurfaceHit& hit) const = 0;
  // BGR colour in grey levels for the ray; `footprint` is the pixel size on the surface in metres. May set
  // hit.instance to kNoSurfaceInstance where the surface shows no usable structure.
  virtual cv::Vec3f shade(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, SurfaceHit& hit,
                          double footprint) const = 0;

  std::vector<Solid> solids;
};

// Instance ids, depth and colour of one frame.
struct RenderBuffers {
  cv::Mat image;        // CV_32FC3, grey levels
  cv::Mat depth;        // CV_32FC1, metres
  cv::Mat instances;    // CV_32SC1
  cv::Mat environment;  // CV_64FC1, ray distance to the environment at the pixel centre, 0 where none
};

// `untrusted(id)` decides which instances win an edge pixel: if any sample there sees one, the pixel takes
// that sample's id and depth, so a mask built from the ids covers every pixel a moving object touches.
using UntrustedPredicate = bool (*)(int instance);

bool moving_instance(int instance);

struct RenderOptions {
  bool antialias = true;
  bool vignetting = true;
  // Half the diagonal, in pixels, at which vignetting reaches its 30 %; 0: the camera's image's. A canvas
  // wider than the output image (lens distortion) keeps the output image's.
  double vignetting_half_diagonal = 0.0;
  bool shade = true;  // false: ids only (the dynamic-fraction controller's low-resolution passes)
  UntrustedPredicate untrusted = moving_instance;
  // For id passes without antialiasing: the `environment` of an earlier render of the same frame with the
  // same camera, used instead of tracing the environment again (it does not depend on the moving objects).
  const cv::Mat* environment = nullptr;
};

RenderBuffers render_scene(const FrameScene& scene, const PinholeCamera& camera, const SE3d& T_world_camera,
                           const RenderOptions& settings);

// Uniform Catmull-Rom spline through control points, reparametrised by arc length.
class SplinePath {
 public:
  SplinePath() = default;
  SplinePath(std::vector<Eigen::Vector3d> points, bool closed);

  double length() const { return length_; }
  bool closed() const { return closed_; }
  // Position at arc length s; wraps for a closed path, continues straight past the ends of an open one.
  Eigen::Vector3d position(double s) const;
  Eigen::Vector3d tangent(double s) const;

 private:
  Eigen::Vector3d evaluate(double u) const;
  double parameter(double s) const;

  std::vector<Eigen::Vector3d> points_;
  bool closed_ = false;
  std::vector<double> arc_;  // arc length at u = i / kSamplesPerSegment
  double length_ = 0.0;
};

// Camera orientation looking along `forward` with `up` up: camera x right, y down, z forward.
Eigen::Matrix3d look_rotation(const Eigen::Vector3d& forward, const Eigen::Vector3d& up);
// Rotation of `angle` radians about a unit axis.
Eigen::Matrix3d axis_rotation(const Eigen::Vector3d& axis, double angle);

// Everything a world knows for the whole sequence; build_scene assembles one frame from it.
class SceneModel {
 public:
  SceneModel(std::string name, const WorldOptions& options, double focal_ratio);
  virtual ~SceneModel() = default;

  const std::string& name() const { return name_; }
  const WorldOptions& options() const { return options_; }
  const PinholeCamera& camera() const { return camera_; }

  // Ground-truth pose at time t (seconds; frame i is at i / fps): the path's pose, shifted by
  // options().camera_offset in the camera's own axes and tilted down by options().camera_pitch.
  SE3d T_world_camera_at(double t) const {
    const Eigen::AngleAxisd tilt(-options_.camera_pitch * (M_PI / 180.0), Eigen::Vector3d::UnitX());
    return path_pose_at(t) * SE3d(Eigen::Quaterniond(tilt), options_.camera_offset);
  }
  // The pose on the world's path at time t, the camera advancing along it at camera_time(t).
  virtual SE3d path_pose_at(double t) const = 0;
  SE3d T_world_camera(int frame) const { return T_world_camera_at(time(frame)); }
  // The scene at time t with moving objects at `reach` in [0, 1] (none when options().moving_objects is off).
  virtual std::unique_ptr<FrameScene> build_scene(double t, const SE3d& T_world_camera, double reach) const = 0;
  // Ids the mask marks; moving objects by default.
  virtual UntrustedPredicate untrusted() const;
  // Burnt-in overlays after rendering (underwater telemetry); they set their pixels' ids.
  virtual void decorate(int frame, const SE3d& T_world_camera, cv::Mat& image, cv::Mat& instances) const;

  double time(int frame) const { return frame / options_.fps; }
  // How far along its path the camera is at time t, in seconds of nominal pace.
  double camera_time(double t) const { return t * options_.camera_speed; }
  // On a loop, `hertz` rounded to a whole number of cycles per sequence, so that camera wobbles end where
  // they began; unchanged on an open path.
  double cycle_frequency(double hertz) const;

 private:
  std::string name_;
  WorldOptions options_;
  PinholeCamera camera_;
};

// InputError for a world name other than endoscope, driving and underwater.
[[noreturn]] void unknown_world(const std::string& kind);

std::shared_ptr<const SceneModel> make_endoscope_model(const WorldOptions& options);
std::shared_ptr<const SceneModel> make_driving_model(const WorldOptions& options);
std::shared_ptr<const SceneModel> make_underwater_model(const WorldOptions& options);

}  // namespace maskslam::detail
