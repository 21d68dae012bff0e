#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <opencv2/imgproc.hpp>

#include "photo_textures.hpp"
#include "render_core.hpp"

namespace maskslam::detail {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kNominalRadius = 0.020;
constexpr double kSphereSpacing = 0.018;
constexpr double kCameraSpeed = 0.012;
constexpr double kViewRange = 0.11;          // spheres further along the centreline cannot be seen
constexpr double kTissueTile = 0.126;        // metres covered by one tissue texture tile
constexpr int kTissueSize = 2048;
constexpr double kLightReference = 0.04;     // distance at which the lamp gives unit irradiance
constexpr int kMaxInstruments = 3;
constexpr double kSweep = 0.012;            // amplitude of an instrument aim point, metres at 45 mm
// Wet glints: a mucus film's bumps, 4 mm per tile at 0.5 mm each, tilt the normal by up to this much for a
// narrow second highlight.
constexpr double kMucusTile = 0.004;
constexpr double kMucusTilt = 0.5;
constexpr double kGlintShininess = 400.0;
// Below this cosine between the tilted normal and the view, cos^400 < 6e-6: no glint worth its pow. And a
// tilt of length at most 0.87 (each component within 0.5) turns the normal by at most 60 degrees (asin
// 0.87), so a wall seen more obliquely than 74 degrees (cosine 0.27) cannot glint: its bumps go unsampled.
constexpr double kGlintCosine = 0.97;
constexpr double kGlintIncidence = 0.27;
constexpr int kTissueMaterial = 0;
constexpr int kShaftMaterial = 1;
constexpr int kJawMaterial = 2;

struct LumenSphere {
  Eigen::Vector3d center;
  double radius = kNominalRadius;
  double s = 0.0;  // arc length of the centre along the centreline
  Eigen::Vector3d tangent, normal, binormal;
};

cv::Mat tissue_texture(std::mt19937& rng) {
  const int n = kTissueSize;
  const cv::Mat tone = tileable_fractal(n, 8, 6, rng);
  cv::Mat bgr(n, n, CV_32FC3);
  const cv::Vec3f pale(0.42f, 0.48f, 0.92f);
  const cv::Vec3f deep(0.22f, 0.25f, 0.68f);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const float a = tone.at<float>(y, x);
      bgr.at<cv::Vec3f>(y, x) = deep + a * (pale - deep);
    }
  }
  // Vessels: branching random walks of thinning width, drawn as a darkness mask.
  cv::Mat vessels = cv::Mat::zeros(n, n, CV_32F);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> turn(0.0, 0.35);
  struct Branch {
    cv::Point2d p;
    double heading;
    double width;
    int steps;
  };
  std::vector<Branch> stack;
  for (int tree = 0; tree < 70; ++tree) {
    stack.push_back({{uniform(rng) * n, uniform(rng) * n}, uniform(rng) * 2 * kPi, 3.0 + 6.0 * uniform(rng), 40});
    while (!stack.empty()) {
      Branch b = stack.back();
      stack.pop_back();
      std::vector<cv::Point> line{cv::Point(cvRound(b.p.x), cvRound(b.p.y))};
      for (int step = 0; step < b.steps && b.width >= 1.0; ++step) {
        b.heading += turn(rng);
        const double length = 12.0 + 18.0 * uniform(rng);
        b.p += cv::Point2d(std::cos(b.heading), std::sin(b.heading)) * length;
        line.emplace_back(cvRound(b.p.x), cvRound(b.p.y));
        if (uniform(rng) < 0.12) stack.push_back({b.p, b.heading + (uniform(rng) < 0.5 ? 0.7 : -0.7), b.width * 0.7, 25});
        b.width *= 0.985;
      }
      const int thickness = std::max(1, static_cast<int>(b.width));
      const float darkness = static_cast<float>(0.5 + 0.5 * uniform(rng));
      const cv::Rect bounds = cv::boundingRect(line) + cv::Size(2 * thickness + 2, 2 * thickness + 2) -
                              cv::Point(thickness + 1, thickness + 1);
      draw_wrapped(vessels, bounds, [&](cv::Point offset) {
        std::vector<cv::Point> shifted(line);
        for (auto& q : shifted) q += offset;
        cv::polylines(vessels, shifted, false, cv::Scalar(darkness), thickness, cv::LINE_AA);
      });
    }
  }
  vessels = wrap_blur(cv::min(vessels, 1.0), 1.2);
  // Follicles and pits: small bright and dark spots, the blobs ORB locks onto.
  cv::Mat spots = cv::Mat::zeros(n, n, CV_32F);
  for (int i = 0; i < 9000; ++i) {
    const cv::Point c(static_cast<int>(uniform(rng) * n), static_cast<int>(uniform(rng) * n));
    const cv::Size axes(2 + static_cast<int>(uniform(rng) * 6), 2 + static_cast<int>(uniform(rng) * 6));
    const double value = uniform(rng) < 0.55 ? 0.5 : -0.45;
    const double angle = uniform(rng) * 180.0;
    const int extent = std::max(axes.width, axes.height) + 2;
    draw_wrapped(spots, cv::Rect(c.x - extent, c.y - extent, 2 * extent + 1, 2 * extent + 1), [&](cv::Point offset) {
      cv::ellipse(spots, c + offset, axes, angle, 0, 360, cv::Scalar(value), cv::FILLED, cv::LINE_AA);
    });
  }
  spots = wrap_blur(spots, 1.0);
  const cv::Mat grain = tileable_noise(n, 512, rng);
  cv::Mat out(n, n, CV_8UC3);
  const cv::Vec3f vessel_absorption(0.7f, 0.75f, 0.45f);
  const cv::Vec3f follicle(0.75f, 0.85f, 1.0f);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      cv::Vec3f c = bgr.at<cv::Vec3f>(y, x);
      const float v = vessels.at<float>(y, x);
      for (int k = 0; k < 3; ++k) c[k] *= 1.0f - v * vessel_absorption[k];
      const float spot = spots.at<float>(y, x);
      c = spot > 0 ? c + spot * (follicle - c) : c * (1.0f + spot);
      c *= 0.9f + 0.2f * grain.at<float>(y, x);
      out.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(c[0] * 255), cv::saturate_cast<uchar>(c[1] * 255),
                                           cv::saturate_cast<uchar>(c[2] * 255));
    }
  }
  return out;
}

// Brushed steel, 10 mm per tile (u around the shaft, v along it): dark graduation rings every 2.5 mm,
// printed depth numbers and ticks between them, and slotted screw heads, so that an instrument offers
// corners as densely as the tissue does, the way laparoscopic shafts with their markings do.
cv::Mat shaft_texture(std::mt19937& rng) {
  const int n = 256;
  const cv::Mat streaks = tileable_noise(n, 128, rng);
  cv::Mat brushed;
  cv::resize(streaks(cv::Rect(0, 0, n, 2)), brushed, cv::Size(n, n), 0, 0, cv::INTER_NEAREST);
  cv::Mat out(n, n, CV_8UC3);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) out.at<cv::Vec3b>(y, x) = cv::Vec3b::all(cv::saturate_cast<uchar>((0.72f + 0.25f * brushed.at<float>(y, x)) * 255));
  }
  const cv::Scalar ink(25, 25, 25);
  std::uniform_int_distribution<int> digit(0, 9);
  for (int ring = 0; ring < 4; ++ring) {
    const int y0 = ring * 64;
    cv::rectangle(out, cv::Rect(0, y0, n, 7), ink, cv::FILLED);
    for (int x = 0; x < n; x += 32) cv::rectangle(out, cv::Rect(x + 4, y0 + 7, 4, 14), ink, cv::FILLED);
    for (int column = 0; column < 4; ++column) {
      const std::string label{static_cast<char>('0' + digit(rng)), static_cast<char>('0' + digit(rng))};
      cv::putText(out, label, cv::Point(column * 64 + 14, y0 + 46), cv::FONT_HERSHEY_SIMPLEX, 0.75, ink, 2, cv::LINE_AA);
    }
    const cv::Point screw(ring % 2 == 0 ? 50 : 178, y0 + 54);
    cv::circle(out, screw, 7, cv::Scalar(90, 90, 95), cv::FILLED, cv::LINE_AA);
    cv::circle(out, screw, 7, ink, 1, cv::LINE_AA);
    cv::line(out, screw - cv::Point(5, 2), screw + cv::Point(5, 2), ink, 2, cv::LINE_AA);
  }
  return out;
}

// Jaw steel, 5 mm per tile: serrations across the jaw (v along it) every 0.3 mm, broken by a fenestration
// slot and grip dots.
cv::Mat jaw_texture(std::mt19937& rng) {
  const int n = 256;
  const cv::Mat tone = tileable_noise(n, 16, rng);
  cv::Mat out(n, n, CV_8UC3);
  for (int y = 0; y < n; ++y) {
    const bool ridge = (y % 16) < 6;
    for (int x = 0; x < n; ++x) {
      const float v = (ridge ? 0.15f : 0.85f) * (0.85f + 0.3f * tone.at<float>(y, x));
      out.at<cv::Vec3b>(y, x) = cv::Vec3b::all(cv::saturate_cast<uchar>(v * 255));
    }
  }
  cv::rectangle(out, cv::Rect(96, 40, 64, 120), cv::Scalar::all(20), cv::FILLED);
  for (int k = 0; k < 6; ++k) cv::circle(out, cv::Point(40 + 36 * k, 210), 9, cv::Scalar::all(235), cv::FILLED, cv::LINE_AA);
  return out;
}

// Three independent tileable noise fields in the channels: the tilt of the mucus film's normal, about 0.5.
cv::Mat mucus_texture(std::mt19937& rng) {
  const int n = 256;
  std::vector<cv::Mat> channels;
  for (int c = 0; c < 3; ++c) channels.push_back(tileable_noise(n, 8, rng) * 255.0);
  cv::Mat out;
  cv::merge(channels, out);
  out.convertTo(out, CV_8UC3);
  return out;
}

class EndoscopeModel;

class EndoscopeScene : public FrameScene {
 public:
  EndoscopeScene(const EndoscopeModel& model, std::vector<int> spheres) : model_(model), spheres_(std::move(spheres)) {}
  void trace_environment(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                         SurfaceHit& hit) const override;
  cv::Vec3f shade(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, SurfaceHit& hit,
                  double footprint) const override;

 private:
  const EndoscopeModel& model_;
  std::vector<int> spheres_;
};

class EndoscopeModel : public SceneModel {
 public:
  explicit EndoscopeModel(const WorldOptions& options) : SceneModel("endoscope", options, 0.55) {
    std::mt19937 rng(static_cast<std::uint32_t>(options.seed * 2654435761u + 11));
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    const bool loop = options.path == CameraPath::Loop;
    const double duration = options.frames / options.fps;
    std::vector<Eigen::Vector3d> points;
    if (loop) {
      for (int i = 0; i < 12; ++i) {
        const double a = 2 * kPi * i / 12;
        points.emplace_back(0.085 * std::cos(a), 0.06 * std::sin(a), 0.01 * std::sin(2 * a));
      }
    } else {
      const double length = kCameraSpeed * duration + 2 * kViewRange;
      double yaw = 0.0, pitch = 0.0;
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      std::normal_distribution<double> turn(0.0, 0.3);
      for (double s = 0.0; s <= length + 0.03; s += 0.03) {
        points.push_back(p);
        yaw += turn(rng);
        pitch = std::clamp(0.7 * pitch + 0.5 * turn(rng), -0.4, 0.4);
        p += 0.03 * Eigen::Vector3d(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch), std::sin(pitch));
      }
    }
    centreline_ = SplinePath(points, loop);
    start_s_ = loop ? 0.0 : kViewRange;
    speed_ = loop ? centreline_.length() / duration : kCameraSpeed;
    const int count = static_cast<int>(std::floor(centreline_.length() / kSphereSpacing));
    for (int k = 0; k < count; ++k) {
      LumenSphere sphere;
      sphere.s = loop ? k * centreline_.length() / count : k * kSphereSpacing;
      sphere.tangent = centreline_.tangent(sphere.s);
      sphere.normal = sphere.tangent.cross(Eigen::Vector3d::UnitZ()).normalized();
      sphere.binormal = sphere.normal.cross(sphere.tangent);
      sphere.radius = kNominalRadius * (0.85 + 0.3 * uniform(rng));
      sphere.center = centreline_.position(sphere.s) + 0.002 * (uniform(rng) - 0.5) * sphere.normal +
                      0.002 * (uniform(rng) - 0.5) * sphere.binormal;
      spheres_.push_back(sphere);
    }
    PhotoTextures photos(options);  // slots: tissue 0, shaft 1, jaw 2
    tissue_ = MipTexture(photos.apply(tissue_texture(rng), 0), kTissueTile / kTissueSize);
    shaft_ = MipTexture(photos.apply(shaft_texture(rng), 1), 0.01 / 256);
    // A generator of its own, so that the instrument phases drawn below keep their values per seed.
    std::mt19937 jaw_rng(static_cast<std::uint32_t>(options.seed * 2654435761u + 17));
    jaw_ = MipTexture(photos.apply(jaw_texture(jaw_rng), 2), 0.005 / 256);
    if (options.wet_specular > 0) {
      // Its own generator too, so that wet tissue keeps every other texture and phase of the seed.
      std::mt19937 mucus_rng(static_cast<std::uint32_t>(options.seed * 2654435761u + 23));
      mucus_ = MipTexture(mucus_texture(mucus_rng), kMucusTile / 256);
    }
    materials_ = {{&tissue_, {1.0f, 1.0f, 1.0f}, 0.35f, 60.0f},
                  {&shaft_, {0.62f, 0.63f, 0.66f}, 0.9f, 30.0f},
                  {&jaw_, {0.45f, 0.45f, 0.48f}, 0.8f, 20.0f}};
    instrument_count_ = std::clamp(options.object_count == 0 ? 2 : options.object_count, 1, kMaxInstruments);
    for (int i = 0; i < kMaxInstruments; ++i) {
      phases_[static_cast<std::size_t>(i)] = {2 * kPi * uniform(rng), 2 * kPi * uniform(rng), 2 * kPi * uniform(rng)};
    }
  }

  SE3d path_pose_at(double object_time) const override {
    const double t = camera_time(object_time);
    const double s = start_s_ + speed_ * t;
    const Eigen::Vector3d tangent = centreline_.tangent(s);
    const Eigen::Vector3d normal = tangent.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d binormal = normal.cross(tangent);
    const auto wave = [&](double hertz, double phase) { return std::sin(2 * kPi * cycle_frequency(hertz) * t + phase); };
    const Eigen::Vector3d position = centreline_.position(s) + 0.0025 * wave(0.111, 0.0) * normal +
                                     0.002 * wave(0.078, 1.0) * binormal;
    const Eigen::Vector3d ahead = centreline_.position(s + 0.015) - position;
    Eigen::Matrix3d R = look_rotation(ahead, Eigen::Vector3d::UnitZ());
    R = R * axis_rotation(Eigen::Vector3d::UnitY(), 0.10 * wave(0.144, 0.0)) *
        axis_rotation(Eigen::Vector3d::UnitX(), 0.07 * wave(0.1, 2.0)) *
        axis_rotation(Eigen::Vector3d::UnitZ(), 0.15 * wave(0.056, 0.0));
    return SE3d(R, position);
  }

  std::unique_ptr<FrameScene> build_scene(double t, const SE3d& T_world_camera, double reach) const override {
    const double s_camera = start_s_ + speed_ * camera_time(t);
    std::vector<int> visible;
    for (std::size_t k = 0; k < spheres_.size(); ++k) {
      double ds = spheres_[k].s - s_camera;
      if (centreline_.closed()) ds -= centreline_.length() * std::round(ds / centreline_.length());
      if (std::abs(ds) < kViewRange) visible.push_back(static_cast<int>(k));
    }
    auto scene = std::make_unique<EndoscopeScene>(*this, std::move(visible));
    if (options().moving_objects) add_instruments(t, T_world_camera, reach, scene->solids);
    return scene;
  }

  const std::vector<LumenSphere>& spheres() const { return spheres_; }
  const std::vector<Material>& materials() const { return materials_; }
  const MipTexture& mucus() const { return mucus_; }

 private:
  // Instruments leave working channels beside the lens, aim at a wandering point ahead and open their jaws.
  // The first half of `reach` is the insertion depth, the second half swaps in thicker instruments (3 to
  // 5.4 mm radius at object_size 1), as close laparoscopic tools look.
  void add_instruments(double time, const SE3d& T_world_camera, double reach, std::vector<Solid>& solids) const {
    if (reach <= 0.0) return;
    const double insertion = 0.005 + 0.08 * std::min(1.0, 2.0 * reach);
    const double t = time * options().object_speed;
    const double radius = 0.003 * options().object_size * (1.0 + 1.6 * std::max(0.0, reach - 0.5));
    // Ports wide of the lens and behind it, so that a short instrument stays out of view and a long one
    // enters from the image border; the aims stay inside the lumen (radius about 20 mm).
    static const Eigen::Vector3d kChannels[kMaxInstruments] = {
        {0.012, 0.008, -0.01}, {-0.012, 0.008, -0.01}, {0.012, -0.008, -0.01}};
    static const Eigen::Vector2d kAims[kMaxInstruments] = {{0.003, 0.003}, {-0.003, 0.003}, {0.003, -0.004}};
    const Eigen::Matrix3d R_wc = T_world_camera.rotation();
    for (int i = 0; i < instrument_count_; ++i) {
      const auto& phase = phases_[static_cast<std::size_t>(i)];
      // The tip sweeps some 30 degrees across the view and back in about eight seconds.
      const Eigen::Vector3d aim(kAims[i].x() + kSweep * std::sin(2 * kPi * 0.12 * t + phase[0]),
                                kAims[i].y() + 0.5 * kSweep * std::sin(2 * kPi * 0.08 * t + phase[1]), 0.045);
      const Eigen::Vector3d axis_camera = (aim - kChannels[i]).normalized();
      const Eigen::Vector3d base_world = T_world_camera * kChannels[i];
      const Eigen::Vector3d axis_world = R_wc * axis_camera;
      const Eigen::Matrix3d R_shaft = look_rotation(axis_world, R_wc * Eigen::Vector3d(0, -1, 0));
      const int id = i + 1;
      Solid shaft;
      shaft.shape = Shape::Cylinder;
      shaft.R_world_local = R_shaft;
      shaft.center = base_world + 0.5 * insertion * axis_world;
      shaft.half = Eigen::Vector3d(radius, radius, 0.5 * insertion);
      shaft.instance = id;
      shaft.material = kShaftMaterial;
      solids.push_back(shaft);
      const Eigen::Vector3d tip = base_world + insertion * axis_world;
      const double opening = 0.15 + 0.2 * (1.0 + std::sin(2 * kPi * 0.4 * t + phase[2]));
      const double jaw_length = 3.2 * radius;
      const double jaw_thickness = 0.45 * radius;
      for (const double side : {-1.0, 1.0}) {
        Solid jaw;
        jaw.shape = Shape::Box;
        jaw.R_world_local = R_shaft * axis_rotation(Eigen::Vector3d::UnitX(), side * opening);
        jaw.center = tip + jaw.R_world_local * Eigen::Vector3d(0.0, -side * 0.5 * jaw_thickness, 0.5 * jaw_length);
        jaw.half = Eigen::Vector3d(0.7 * radius, 0.5 * jaw_thickness, 0.5 * jaw_length);
        jaw.instance = id;
        jaw.material = kJawMaterial;
        solids.push_back(jaw);
      }
    }
  }

  SplinePath centreline_;
  double start_s_ = 0.0;
  double speed_ = kCameraSpeed;
  std::vector<LumenSphere> spheres_;
  MipTexture tissue_;
  MipTexture shaft_;
  MipTexture jaw_;
  MipTexture mucus_;  // only with wet_specular
  std::vector<Material> materials_;
  int instrument_count_ = 2;
  std::array<std::array<double, 3>, kMaxInstruments> phases_{};
};

// The lumen is the union of the spheres; seen from inside, the wall is where the ray's union of
// overlapping sphere intervals that contains the camera ends.
void EndoscopeScene::trace_environment(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                       SurfaceHit& hit) const {
  constexpr int kMaxIntervals = 64;
  double t0[kMaxIntervals], t1[kMaxIntervals];
  int owner[kMaxIntervals];
  int n = 0;
  const auto& spheres = model_.spheres();
  for (const int k : spheres_) {
    if (n == kMaxIntervals) break;
    const LumenSphere& sphere = spheres[static_cast<std::size_t>(k)];
    const Eigen::Vector3d oc = origin - sphere.center;
    const double b = oc.dot(direction);
    const double disc = b * b - (oc.squaredNorm() - sphere.radius * sphere.radius);
    if (disc <= 0) continue;
    const double root = std::sqrt(disc);
    if (-b + root <= 0) continue;
    t0[n] = -b - root;
    t1[n] = -b + root;
    owner[n] = k;
    ++n;
  }
  double end = 0.0;
  int wall = -1;
  for (bool grew = true; grew;) {
    grew = false;
    for (int i = 0; i < n; ++i) {
      if (t0[i] <= end && t1[i] > end) {
        end = t1[i];
        wall = owner[i];
        grew = true;
      }
    }
  }
  if (wall < 0 || end >= hit.t) return;
  const LumenSphere& sphere = spheres[static_cast<std::size_t>(wall)];
  const Eigen::Vector3d radial = (origin + end * direction - sphere.center) / sphere.radius;
  hit.t = end;
  hit.instance = kStaticInstance;
  hit.normal = -radial;
  const double around = fast_atan2(radial.dot(sphere.binormal), radial.dot(sphere.normal));
  hit.uv = Eigen::Vector2d(around * kTissueTile / (2 * kPi), sphere.s + sphere.radius * radial.dot(sphere.tangent));
  hit.material = kTissueMaterial;
}

// A lamp at the lens: Lambertian with inverse-square falloff plus a Blinn-Phong highlight whose half vector
// is the view direction; a soft shoulder keeps the near wall from clipping.
cv::Vec3f EndoscopeScene::shade(const Eigen::Vector3d&, const Eigen::Vector3d& direction, SurfaceHit& hit,
                                double footprint) const {
  if (hit.material < 0) return {0.0f, 0.0f, 0.0f};
  const Material& material = model_.materials()[static_cast<std::size_t>(hit.material)];
  cv::Vec3f albedo = material.texture->sample(hit.uv.x(), hit.uv.y(), footprint);
  for (int k = 0; k < 3; ++k) albedo[k] *= material.tint[k];
  const double cos_incidence = std::max(0.0, -hit.normal.dot(direction));
  const double distance = std::max(hit.t, 0.004);
  const auto falloff = static_cast<float>(kLightReference * kLightReference / (distance * distance));
  const auto diffuse = static_cast<float>(0.06 + cos_incidence) * falloff;
  auto highlight = static_cast<float>(material.specular * std::pow(cos_incidence, material.shininess)) * falloff;
  const double wet = model_.options().wet_specular;
  if (wet > 0 && hit.material == kTissueMaterial && cos_incidence > kGlintIncidence) {
    // Far away the mip levels average the bumps flat, and the glints merge into the broad highlight.
    const cv::Vec3f bump = model_.mucus().sample(hit.uv.x(), hit.uv.y(), footprint);
    const Eigen::Vector3d tilted =
        (hit.normal + 2.0 * kMucusTilt * Eigen::Vector3d(bump[0] - 0.5, bump[1] - 0.5, bump[2] - 0.5)).normalized();
    const double glint = -tilted.dot(direction);
    if (glint > kGlintCosine) highlight += static_cast<float>(wet * std::pow(glint, kGlintShininess)) * falloff;
  }
  cv::Vec3f out;
  for (int k = 0; k < 3; ++k) out[k] = 255.0f * (1.0f - std::exp(-1.6f * (albedo[k] * diffuse + highlight)));
  return out;
}

}  // namespace

std::shared_ptr<const SceneModel> make_endoscope_model(const WorldOptions& options) {
  return std::make_shared<EndoscopeModel>(options);
}

}  // namespace maskslam::detail
