#pragma once

// Synthetic worlds with exact ground truth. A World renders frame i of a camera path through a scene of
// static structure and independently moving objects, ray cast at the pixel centres (edges supersampled with
// a rotated 4-sample grid, textures mip-mapped), and returns with the image everything a test or an
// evaluation needs: the pose, the z-depth, the instance of every pixel and the mask.
//
//   maskslam::WorldOptions options;
//   options.frames = 300;
//   options.dynamic_fraction = 0.3;
//   maskslam::EndoscopeWorld world(options);
//   maskslam::RenderedFrame frame = world.render(0);   // frame.mask: 255 on the instruments
//
// Rendering is a pure function of (options, frame index): the same options give byte-identical frames in
// any order and with any number of threads.
//
// Instance ids: kStaticInstance (0) is static structure; positive ids are moving objects;
// kNoSurfaceInstance marks pixels without usable structure (sky, open water, seabed too dim or too far to
// show texture) and kOverlayInstance burnt-in text. Depth is 0 wherever the id is negative.

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "maskslam/geometry/camera.hpp"
#include "maskslam/geometry/se3.hpp"
#include "maskslam/trajectory.hpp"

namespace maskslam {

inline constexpr int kStaticInstance = 0;
inline constexpr int kNoSurfaceInstance = -1;
inline constexpr int kOverlayInstance = -2;

/// Open: the camera travels once along the world's route. Loop: it goes round a closed circuit and its
/// last frame is one step before the first pose, so a loop closer sees the start again.
enum class CameraPath { Open, Loop };

/// Parameters shared by every world. Lengths in metres, times in seconds.
struct WorldOptions {
  int width = 640;
  int height = 480;
  int frames = 600;   ///< 1..1000000
  double fps = 30.0;  ///< (0, 10000]
  std::uint64_t seed = 1;
  CameraPath path = CameraPath::Open;
  /// Pace of the camera along its path in [0, 1] of the world's nominal speed; 0 holds it at its first
  /// pose (below 1 a loop no longer closes).
  double camera_speed = 1.0;
  /// false renders the same camera path with no moving objects at all (the static reference).
  bool moving_objects = true;
  /// Number of independently moving objects; 0 takes the world's default (instruments: 2, cars and
  /// pedestrians: 6, fish: 6).
  int object_count = 0;
  /// Multiplies the objects' own speeds.
  double object_speed = 1.0;
  /// Multiplies the objects' sizes (instrument radius, car and fish dimensions).
  double object_size = 1.0;
  /// Target fraction of the image on moving objects, met per frame by adjusting how far the objects
  /// reach into the view (instrument insertion, distance of the car ahead, fish size). Negative: no
  /// control, the reach is `object_reach`.
  double dynamic_fraction = 0.3;
  /// Reach in [0, 1] used when dynamic_fraction is negative.
  double object_reach = 0.5;
  /// Underwater only: burnt-in telemetry text in two image corners (masked).
  bool overlay_text = true;
  /// Standard deviation of Gaussian sensor noise in grey levels; 0 for none.
  double noise_sigma = 0.0;
  /// Seeds the sensor noise; 0 derives it from `seed`. Another value gives the same scene other noise.
  std::uint64_t noise_seed = 0;
  /// Shift of the camera from the world's path in its own axes (x right, y down, z forward), metres, each
  /// within 10 m: the same route driven a little beside it (a loop's second pass, say). Not checked against
  /// the scene: keep it inside the world's free space.
  Eigen::Vector3d camera_offset = Eigen::Vector3d::Zero();
  /// Darkening towards the image corners (30 % at the corners).
  bool vignetting = true;
  /// Averages renders at several instants over the exposure (five times the rendering cost). Ground truth
  /// stays the mid-exposure instant; pixels a moving object smears over are masked with that object.
  bool motion_blur = false;
  /// Shutter time as a fraction of the frame interval, in (0, 1], for motion_blur.
  double exposure = 0.5;
  /// Supersample pixels on silhouettes and depth edges.
  bool antialias = true;

  /// Throws InputError naming the first bad value.
  void validate() const;
};

/// One rendered frame. image CV_8UC3 BGR; depth CV_32FC1 z-depth in metres (0 = none); instances CV_32SC1;
/// mask CV_8UC1 with 255 = pixel not to be trusted (moving object, and underwater also open water,
/// particles and overlay text).
struct RenderedFrame {
  int index = 0;
  double timestamp = 0.0;
  cv::Mat image;
  cv::Mat depth;
  cv::Mat instances;
  cv::Mat mask;
  SE3d T_world_camera;
  /// Fraction of pixels whose instance is a moving object (id > 0).
  double dynamic_fraction = 0.0;
  /// Fraction of pixels with mask 255.
  double mask_fraction = 0.0;
};

namespace detail {
class SceneModel;
}

/// A synthetic world; copies share the (immutable) scene. Construct one of EndoscopeWorld, DrivingWorld,
/// UnderwaterWorld, or call make_world.
class World {
 public:
  /// "endoscope", "driving" or "underwater".
  const std::string& name() const;
  const WorldOptions& options() const;
  /// Undistorted intrinsics of the rendered images.
  const PinholeCamera& camera() const;
  int frame_count() const;
  /// index / fps.
  double timestamp(int frame) const;
  /// Ground-truth pose of frame `frame` (0 <= frame < frame_count(), else InputError).
  SE3d T_world_camera(int frame) const;
  /// Every frame's ground-truth pose.
  Trajectory trajectory() const;
  /// Renders frame `frame` (0 <= frame < frame_count(), else InputError). Thread-safe.
  RenderedFrame render(int frame) const;

 protected:
  explicit World(std::shared_ptr<const detail::SceneModel> model);

 private:
  double choose_reach(int frame, const SE3d& T_world_camera) const;

  std::shared_ptr<const detail::SceneModel> model_;
};

/// Builds the world named `kind` ("endoscope", "driving", "underwater"); InputError for any other name.
World make_world(const std::string& kind, const WorldOptions& options);

}  // namespace maskslam
