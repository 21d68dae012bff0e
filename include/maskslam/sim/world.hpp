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
// The camera model after ray casting, in the order a camera applies it: motion blur over the exposure,
// defocus, lens distortion, auto-exposure gain and white-balance drift, sensor noise, 8-bit quantisation,
// burnt-in overlays, JPEG compression. Scene effects come before it: the world's own (wet glints, turbid
// water, caustics, marine snow, cloud shadows) while ray casting, haze after motion blur, the image circle
// after the lens. Each is off by default; with_look(options, world, Look::Real) sets a
// world's preset of them. The ground truth (pose, depth, instances, mask) stays that of the rays the image's
// pixels show: defocus and compression change colours only, distortion resamples every buffer alike.
//
// Instance ids: kStaticInstance (0) is static structure; positive ids are moving objects;
// kNoSurfaceInstance marks pixels without usable structure (sky, open water, seabed too dim or too far to
// show texture) and kOverlayInstance burnt-in text. Depth is 0 wherever the id is negative.

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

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

/// OpenCV's radial-tangential distortion coefficients (see PinholeCamera).
struct LensDistortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  /// True when any coefficient is non-zero.
  bool any() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }
};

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
  /// Tilt of the camera about its own x axis after the offset, degrees in [-90, 90], positive down: with a
  /// raised camera_offset, a view from above (a camera on a mast, a drone) instead of the path's own.
  double camera_pitch = 0.0;
  /// Darkening towards the image corners (30 % at the corners).
  bool vignetting = true;
  /// Averages renders at several instants over the exposure (five times the rendering cost). Ground truth
  /// stays the mid-exposure instant; pixels a moving object smears over are masked with that object.
  bool motion_blur = false;
  /// Shutter time as a fraction of the frame interval, in (0, 1], for motion_blur.
  double exposure = 0.5;
  /// Supersample pixels on silhouettes and depth edges.
  bool antialias = true;
  /// Auto-exposure: every channel is multiplied by 1 + gain_amplitude w(t), w a smooth seeded wave in [-1, 1]
  /// (camera_gain); in [0, 0.9], 0 for none. Seeded like the noise (noise_seed, else seed).
  double gain_amplitude = 0.0;
  /// White-balance drift: channel c further by 1 + white_balance_amplitude w_c(t), an independent wave per
  /// channel; in [0, 0.5], 0 for none.
  double white_balance_amplitude = 0.0;
  /// The longest period of the gain waves in seconds, in [0.1, 10000]; shorter terms at 1/2.3 and 1/5.1 of it.
  double gain_period = 8.0;
  /// Defocus: a disc blur of this radius in pixels, in [0, 20]; 0 for none.
  double defocus_radius = 0.0;
  /// Focus distance in metres, >= 0. 0 blurs every pixel by defocus_radius; otherwise a pixel at z-depth d is
  /// blurred by defocus_radius |1 - focus_distance / d| (a thin lens; defocus_radius is the blur at
  /// infinity), at most twice defocus_radius; pixels without depth count as at infinity.
  double focus_distance = 0.0;
  /// The images are rendered through this lens; World::camera() and camera.yaml carry it. Each coefficient
  /// within [-1, 1]; the world refuses (InputError) a distortion that does not map every pixel to one ray.
  LensDistortion distortion;
  /// JPEG quality in [1, 100] the image is compressed at (in memory, image only); 0 for none.
  int jpeg_quality = 0;
  /// The lens's image circle, as a fraction of half the image diagonal, in [0, 1]; 0 for none. Beyond it the
  /// image is black (an endoscope's field stop), with a soft rim 1.5 % of the radius wide inside it; rim and
  /// surround get kNoSurfaceInstance (so depth 0) and are masked, in every world.
  double image_circle = 0.0;
  /// Smoke or haze between the camera and the surfaces, per metre of ray, finite and >= 0; 0 for none. A pixel
  /// whose ray is d long becomes I e^(-haze_density d) + haze_colour (1 - e^(-haze_density d)); pixels without
  /// depth are veiled fully.
  double haze_density = 0.0;
  /// BGR grey levels of the haze, each in [0, 255].
  cv::Vec3d haze_colour{200.0, 200.0, 200.0};
  /// Endoscope only: strength in [0, 4] of the sharp glints of wet tissue (a mucus film's micro-relief tilts
  /// the normal of a second, narrow highlight); 0 for none.
  double wet_specular = 0.0;
  /// Underwater only: multiplies the water's attenuation beta_c (B, G, R 0.12, 0.15, 0.35 per metre at 1), so
  /// its backscatter too; in [0, 10]. Seabed that the lamp no longer shows through it is masked.
  double water_turbidity = 1.0;
  /// Underwater only: strength in [0, 1] of sunlight caustics drifting over the seabed and rocks; 0 for none.
  double caustics = 0.0;
  /// Underwater only: number of marine-snow flakes (radius 1.5 to 4 mm, bright, sinking) in the 6 x 6 x 3 m box
  /// round the camera that the particles fill, in [0, 20000]; each is a moving instance, so masked.
  int marine_snow = 0;
  /// Driving only: strength in [0, 1] of cloud shadows drifting over the scene (the sunlit share of the light
  /// falls by up to this fraction); 0 for none.
  double cloud_shadows = 0.0;
  /// Real photographs laid over the procedural textures: image files, or folders whose image files (.png,
  /// .jpg, .jpeg, .bmp, .tif, .tiff, .ppm, .pgm, .webp, subfolders too) are taken in path order. Each surface's texture
  /// takes a crop of one of them, both chosen from `seed`. Empty: procedural textures only. Ground truth is
  /// unchanged; the files are read when the world is made.
  std::vector<std::string> photo_textures;
  /// Share in [0, 1] of each texture the photograph makes.
  double photo_strength = 1.0;
  /// false: the photograph lends its detail (its luminance, normalised to mean 1) to the procedural texture,
  /// which keeps its colours and drawn structure (windows, markings, vessels); true: it replaces the
  /// texture, colours and all (for domain randomisation).
  bool photo_replace = false;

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
struct LensMap;
}

/// A synthetic world; copies share the (immutable) scene. Construct one of EndoscopeWorld, DrivingWorld,
/// UnderwaterWorld, or call make_world.
class World {
 public:
  /// "endoscope", "driving" or "underwater".
  const std::string& name() const;
  const WorldOptions& options() const;
  /// Intrinsics of the rendered images, with options().distortion as their distortion coefficients.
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
  std::shared_ptr<const detail::LensMap> lens_;  // null without distortion
};

/// Builds the world named `kind` ("endoscope", "driving", "underwater"); InputError for any other name.
World make_world(const std::string& kind, const WorldOptions& options);

/// The per-channel (B, G, R) gain of the auto-exposure and white-balance drift at time t (1, 1, 1 without).
cv::Vec3d camera_gain(const WorldOptions& options, double t);

/// Camera looks: Clean, the options as given (by default today's clean renders); Real, a world's preset of
/// sensor noise, motion blur, defocus, gain drift, lens distortion and JPEG, and of its scene effects (the
/// endoscope's image circle, smoke and wet glints; turbid water, caustics and marine snow; cloud shadows);
/// docs/worlds.md lists them.
enum class Look { Clean, Real };

/// `options` with the camera effects of `look` for the world `kind` set (Clean: unchanged); InputError for
/// an unknown world.
WorldOptions with_look(WorldOptions options, const std::string& kind, Look look);

}  // namespace maskslam
