#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "photo_textures.hpp"
#include "render_core.hpp"

namespace maskslam::detail {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTerrainTile = 64.0;     // the height field repeats every 64 m
constexpr int kTerrainCells = 512;
constexpr double kMaxSlope = 0.2;
constexpr double kAltitude = 2.0;
constexpr double kCameraSpeed = 0.5;
constexpr double kPitch = 0.8;            // radians below the horizon
// Beyond this even a head-on surface in the lamp's centre returns less than kVisibleStructure.
constexpr double kMaxRange = 7.5;
constexpr double kSeabedTile = 4.0;
constexpr double kLampReference = 3.0;    // distance of unit irradiance
constexpr double kLampCone = 0.6;         // radians, Gaussian width of the lamp beam
// Below this share of lamp light reaching the camera the seabed shows no usable structure: it is water.
constexpr double kVisibleStructure = 0.05;
constexpr double kRockCell = 2.5;
constexpr double kFishLane = 8.0;         // fish cross a lane this wide, centred on the camera's heading
constexpr int kParticleCount = 240;
constexpr int kCloudCount = 2;
constexpr int kPuffsPerCloud = 5;

enum MaterialId : int { kSeabed = 0, kRock = 1, kFish0 = 2, kDust = 5, kParticle = 6, kSnow = 7, kMaterialCount = 8 };

const cv::Vec3f kBeta(0.12f, 0.15f, 0.35f);      // attenuation per metre, B G R
const cv::Vec3f kVeiling(0.30f, 0.22f, 0.04f);    // water colour A
// Caustics: a web of sunlight 1.5 m per tile, and a second one at 1/1.37 of its scale, drifting apart.
constexpr double kCausticTile = 1.5;
constexpr int kCausticSize = 256;
constexpr int kCausticCells = 8;
const Eigen::Vector2d kCausticDrift[2] = {{0.11, 0.05}, {-0.06, 0.09}};  // metres per second

cv::Mat seabed_texture(std::mt19937& rng) {
  const int n = 1024;
  const cv::Mat tone = tileable_fractal(n, 8, 6, rng);
  const cv::Mat algae_field = tileable_fractal(n, 4, 5, rng);
  const cv::Vec3f sand(0.50f, 0.60f, 0.66f);
  const cv::Vec3f rock(0.36f, 0.38f, 0.40f);
  const cv::Vec3f algae(0.18f, 0.46f, 0.30f);
  cv::Mat out(n, n, CV_32FC3);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const float a = tone.at<float>(y, x);
      cv::Vec3f c = rock + a * (sand - rock);
      const float g = std::clamp((algae_field.at<float>(y, x) - 0.55f) * 6.0f, 0.0f, 1.0f);
      out.at<cv::Vec3f>(y, x) = c + g * (algae - c);
    }
  }
  // Pebbles with dark rims: the corners and blobs that make the seabed trackable.
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int i = 0; i < 5000; ++i) {
    const cv::Point c(static_cast<int>(uniform(rng) * n), static_cast<int>(uniform(rng) * n));
    const cv::Size axes(3 + static_cast<int>(uniform(rng) * 9), 3 + static_cast<int>(uniform(rng) * 7));
    const double angle = uniform(rng) * 180.0;
    const double shade = 0.2 + 0.6 * uniform(rng);
    const int extent = std::max(axes.width, axes.height) + 2;
    draw_wrapped(out, cv::Rect(c.x - extent, c.y - extent, 2 * extent + 1, 2 * extent + 1), [&](cv::Point offset) {
      cv::ellipse(out, c + offset, axes, angle, 0, 360, cv::Scalar(shade * 0.9, shade, shade * 0.95), cv::FILLED, cv::LINE_AA);
      cv::ellipse(out, c + offset, axes, angle, 0, 360, cv::Scalar(0.1, 0.1, 0.1), 1, cv::LINE_AA);
    });
  }
  const cv::Mat grain = tileable_noise(n, 256, rng);
  cv::Mat bgr8(n, n, CV_8UC3);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const cv::Vec3f c = out.at<cv::Vec3f>(y, x) * (0.85f + 0.3f * grain.at<float>(y, x));
      bgr8.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(c[0] * 255), cv::saturate_cast<uchar>(c[1] * 255),
                                            cv::saturate_cast<uchar>(c[2] * 255));
    }
  }
  return bgr8;
}

// Scatters `count` discs over a tileable CV_32F tile, wrapping at its edges: radius min_radius plus up to
// radius_range, each as dark as `dark` or fully bright at even odds.
void scatter_spots(cv::Mat& out, std::mt19937& rng, int count, int min_radius, int radius_range, double dark) {
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int i = 0; i < count; ++i) {
    const cv::Point c(static_cast<int>(uniform(rng) * out.cols), static_cast<int>(uniform(rng) * out.rows));
    const int r = min_radius + static_cast<int>(uniform(rng) * radius_range);
    const double value = uniform(rng) < 0.5 ? dark : 1.0;
    draw_wrapped(out, cv::Rect(c.x - r, c.y - r, 2 * r + 1, 2 * r + 1),
                 [&](cv::Point offset) { cv::circle(out, c + offset, r, cv::Scalar(value), cv::FILLED, cv::LINE_AA); });
  }
}

// 0.5 m per tile: bold bands along the body, dark and pale spots, a lateral line; the tint gives the colour.
cv::Mat fish_texture(std::mt19937& rng) {
  const int n = 128;
  const cv::Mat tone = tileable_fractal(n, 8, 4, rng);
  cv::Mat out(n, n, CV_32F);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const bool stripe = (x / 16) % 2 == 0;
      out.at<float>(y, x) = (stripe ? 0.9f : 0.4f) * (0.8f + 0.4f * tone.at<float>(y, x));
    }
  }
  scatter_spots(out, rng, 60, 2, 4, 0.08);
  cv::line(out, {0, n / 2}, {n, n / 2}, cv::Scalar(0.15), 2);
  cv::Mat bgr;
  cv::cvtColor(wrap_blur(out, 0.5), bgr, cv::COLOR_GRAY2BGR);
  bgr.convertTo(bgr, CV_8UC3, 255.0);
  return bgr;
}

cv::Mat mottled_texture(int n, std::mt19937& rng) {
  const cv::Mat tone = tileable_fractal(n, 8, 5, rng);
  cv::Mat out(n, n, CV_8UC3);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) out.at<cv::Vec3b>(y, x) = cv::Vec3b::all(cv::saturate_cast<uchar>((0.5f + 0.5f * tone.at<float>(y, x)) * 255));
  }
  return out;
}

// Stirred-up sediment, 1 m per tile: mottled base with clumps of brighter and darker silt.
cv::Mat dust_texture(std::mt19937& rng) {
  const int n = 256;
  cv::Mat out(n, n, CV_32F);
  tileable_fractal(n, 8, 5, rng).convertTo(out, CV_32F, 0.4, 0.4);
  scatter_spots(out, rng, 220, 3, 9, 0.15);
  cv::Mat bgr;
  cv::cvtColor(wrap_blur(out, 1.0), bgr, cv::COLOR_GRAY2BGR);
  bgr.convertTo(bgr, CV_8UC3, 255.0);
  return bgr;
}

// The caustic web: bright where a texel is nearly as close to its second-nearest jittered grid point as to
// its nearest (the edges of a Voronoi diagram, wrapping at the tile's borders), as light focused by ripples is.
// Hashed from the seed rather than drawn, so the world's other random streams stay as they were.
cv::Mat caustic_texture(std::uint64_t seed) {
  const int cell = kCausticSize / kCausticCells;
  std::vector<cv::Point2d> points;
  for (int j = 0; j < kCausticCells; ++j) {
    for (int i = 0; i < kCausticCells; ++i) {
      points.emplace_back((i + cell_uniform(seed, i, j, 0x0c4)) * cell, (j + cell_uniform(seed, i, j, 0x0c5)) * cell);
    }
  }
  cv::Mat web(kCausticSize, kCausticSize, CV_32F);
  for (int y = 0; y < kCausticSize; ++y) {
    for (int x = 0; x < kCausticSize; ++x) {
      double first = kInfinity, second = kInfinity;
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const int i = x / cell + di, j = y / cell + dj;
          const int wi = (i + kCausticCells) % kCausticCells, wj = (j + kCausticCells) % kCausticCells;
          const cv::Point2d p = points[static_cast<std::size_t>(wj * kCausticCells + wi)] +
                                cv::Point2d((i - wi) * cell, (j - wj) * cell);
          const double d = std::hypot(p.x - x, p.y - y);
          if (d < first) {
            second = first;
            first = d;
          } else {
            second = std::min(second, d);
          }
        }
      }
      web.at<float>(y, x) = static_cast<float>(std::exp(-(second - first) / 2.5));
    }
  }
  cv::Mat bgr;
  cv::cvtColor(wrap_blur(web, 1.0), bgr, cv::COLOR_GRAY2BGR);
  bgr.convertTo(bgr, CV_8UC3, 255.0);
  return bgr;
}

class UnderwaterModel;

class UnderwaterScene : public FrameScene {
 public:
  // The lamp shines along the camera's optical axis `beam_axis` (world frame); t is the scene's time.
  UnderwaterScene(const UnderwaterModel& model, const Eigen::Vector3d& beam_axis, double t)
      : model_(model), beam_axis_(beam_axis), time_(t) {}
  void trace_environment(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                         SurfaceHit& hit) const override;
  cv::Vec3f shade(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, SurfaceHit& hit,
                  double footprint) const override;

 private:
  void set_seabed_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t, SurfaceHit& hit) const;

  const UnderwaterModel& model_;
  Eigen::Vector3d beam_axis_;
  double time_;
};

class UnderwaterModel : public SceneModel {
 public:
  explicit UnderwaterModel(const WorldOptions& options) : SceneModel("underwater", options, 0.8) {
    seed_ = options.seed;
    std::mt19937 rng(static_cast<std::uint32_t>(options.seed * 3266489917u + 5));
    build_terrain(rng);
    build_path(rng);
    PhotoTextures photos(options);  // slots: seabed 0, fish 1, particles and snow 2, silt 3
    seabed_ = MipTexture(photos.apply(seabed_texture(rng), 0), kSeabedTile / 1024);
    fish_ = MipTexture(photos.apply(fish_texture(rng), 1), 0.5 / 128);
    mottled_ = MipTexture(photos.apply(mottled_texture(256, rng), 2), 1.0 / 256);
    dust_ = MipTexture(photos.apply(dust_texture(rng), 3), 1.0 / 256);
    materials_.resize(kMaterialCount);
    materials_[kSeabed] = {&seabed_, {1, 1, 1}, 0, 1};
    // Rocks are crusted with the same pebbles and algae as the seabed, so they are as trackable.
    materials_[kRock] = {&seabed_, {0.8f, 0.85f, 0.9f}, 0.1f, 8};
    // Fish swim close to the lamp: darker tints keep their patterns from saturating.
    materials_[kFish0] = {&fish_, {0.25f, 0.35f, 0.45f}, 0.15f, 20};
    materials_[kFish0 + 1] = {&fish_, {0.35f, 0.35f, 0.33f}, 0.15f, 20};
    materials_[kFish0 + 2] = {&fish_, {0.16f, 0.28f, 0.38f}, 0.15f, 20};
    materials_[kDust] = {&dust_, {0.55f, 0.65f, 0.7f}, 0, 1};
    materials_[kParticle] = {&mottled_, {1.2f, 1.2f, 1.2f}, 0, 1};
    // Marine snow: pale flakes that the lamp lights brightly near the lens.
    materials_[kSnow] = {&mottled_, {2.5f, 2.5f, 2.5f}, 0, 1};
    if (options.caustics > 0) caustics_ = MipTexture(caustic_texture(options.seed), kCausticTile / kCausticSize);
    fish_count_ = options.object_count == 0 ? 6 : options.object_count;
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    for (int k = 0; k < fish_count_ + kCloudCount * kPuffsPerCloud; ++k) {
      phases_.push_back({uniform(rng), uniform(rng), uniform(rng), uniform(rng)});
    }
    for (int k = 0; k < kParticleCount; ++k) {
      particles_.push_back({Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng)),
                            Eigen::Vector3d(uniform(rng) - 0.5, uniform(rng) - 0.5, uniform(rng) - 0.5),
                            0.002 + 0.004 * uniform(rng), kParticle});
    }
    // Hashed, not drawn from rng, so the snow leaves everything else of the seed as it was; flakes sink.
    for (int k = 0; k < options.marine_snow; ++k) {
      const auto u = [&](int slot) { return cell_uniform(seed_, k, slot, 0x5a0); };
      particles_.push_back({Eigen::Vector3d(u(0), u(1), u(2)), Eigen::Vector3d(u(3) - 0.5, u(4) - 0.5, -0.25 - 0.25 * u(5)),
                            0.0015 + 0.0025 * u(6), kSnow});
    }
  }

  // The terrain grid cell around (x, y) (the grid repeats every kTerrainTile) and the position inside it,
  // for the bilinear lookups of heights and normals.
  struct TerrainCell {
    const cv::Vec4f* r0;
    const cv::Vec4f* r1;
    int x0, x1;
    double ax, ay;
  };
  TerrainCell terrain_cell(double x, double y) const {
    const double scale = kTerrainCells / kTerrainTile;
    const double gx = x * scale;
    const double gy = y * scale;
    const double fx = std::floor(gx);
    const double fy = std::floor(gy);
    const int mask = kTerrainCells - 1;
    const int x0 = static_cast<int>(static_cast<std::int64_t>(fx) & mask);
    const int y0 = static_cast<int>(static_cast<std::int64_t>(fy) & mask);
    return {terrain_.ptr<cv::Vec4f>(y0), terrain_.ptr<cv::Vec4f>((y0 + 1) & mask), x0, (x0 + 1) & mask, gx - fx,
            gy - fy};
  }

  double height(double x, double y) const {
    const TerrainCell c = terrain_cell(x, y);
    const double top = c.r0[c.x0][0] + c.ax * (c.r0[c.x1][0] - c.r0[c.x0][0]);
    const double bottom = c.r1[c.x0][0] + c.ax * (c.r1[c.x1][0] - c.r1[c.x0][0]);
    return top + c.ay * (bottom - top);
  }

  // Where the ray o + t d meets the bilinear patch of the grid cell under o + t_guess d, if it does within
  // that cell: along the ray the patch height is quadratic in t, so the crossing is a root of a quadratic.
  bool crossing_in_cell(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_guess, double& t) const {
    const double scale = kTerrainCells / kTerrainTile;
    const double gx = (o.x() + t_guess * d.x()) * scale;
    const double gy = (o.y() + t_guess * d.y()) * scale;
    const double fx = std::floor(gx);
    const double fy = std::floor(gy);
    const int mask = kTerrainCells - 1;
    const int x0 = static_cast<int>(static_cast<std::int64_t>(fx) & mask);
    const int y0 = static_cast<int>(static_cast<std::int64_t>(fy) & mask);
    const auto* r0 = terrain_.ptr<cv::Vec4f>(y0);
    const auto* r1 = terrain_.ptr<cv::Vec4f>((y0 + 1) & mask);
    const double h00 = r0[x0][0], h10 = r0[(x0 + 1) & mask][0], h01 = r1[x0][0], h11 = r1[(x0 + 1) & mask][0];
    // Cell coordinates u = u0 + t du, v = v0 + t dv.
    const double du = d.x() * scale;
    const double dv = d.y() * scale;
    const double u0 = o.x() * scale - fx;
    const double v0 = o.y() * scale - fy;
    const double e = h10 - h00, g = h01 - h00, k = h00 - h10 - h01 + h11;
    // f(t) = o_z + t d_z - h(u(t), v(t)) = a t^2 + b t + c.
    const double a = -k * du * dv;
    const double b = d.z() - (e * du + g * dv + k * (u0 * dv + v0 * du));
    const double c = o.z() - (h00 + e * u0 + g * v0 + k * u0 * v0);
    double roots[2];
    int count = 0;
    if (std::abs(a) < 1e-12 * std::abs(b)) {
      roots[count++] = -c / b;
    } else {
      const double disc = b * b - 4 * a * c;
      if (disc < 0) return false;
      const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
      roots[count++] = q / a;
      if (q != 0) roots[count++] = c / q;
    }
    constexpr double kEdge = 1e-9;
    for (int i = 0; i < count; ++i) {
      const double r = roots[i];
      const double u = u0 + r * du;
      const double v = v0 + r * dv;
      if (r > 0 && u >= -kEdge && u <= 1 + kEdge && v >= -kEdge && v <= 1 + kEdge) {
        t = r;
        return true;
      }
    }
    return false;
  }

  // Normals at the grid points (central differences), interpolated like the heights.
  Eigen::Vector3d height_normal(double x, double y) const {
    const TerrainCell c = terrain_cell(x, y);
    const auto ax = static_cast<float>(c.ax);
    const auto ay = static_cast<float>(c.ay);
    const cv::Vec4f top = c.r0[c.x0] + ax * (c.r0[c.x1] - c.r0[c.x0]);
    const cv::Vec4f n = top + ay * (c.r1[c.x0] + ax * (c.r1[c.x1] - c.r1[c.x0]) - top);
    return Eigen::Vector3d(n[1], n[2], n[3]).normalized();
  }

  double height_min() const { return height_min_; }
  double height_max() const { return height_max_; }
  const std::vector<Material>& materials() const { return materials_; }

  // Sunlight the caustics (options().caustics > 0) bring to a static surface at p with normal n at time t, in
  // units of the lamp's irradiance at kLampReference; `footprint` picks the web's mip level.
  double caustic_light(const Eigen::Vector3d& p, const Eigen::Vector3d& n, double t, double footprint) const {
    if (n.z() <= 0) return 0.0;
    const Eigen::Vector2d a = p.head<2>() + kCausticDrift[0] * t;
    const Eigen::Vector2d b = 1.37 * Eigen::Vector2d(p.y(), -p.x()) + kCausticDrift[1] * t;
    const double web = 0.5 * (caustics_.sample(a.x(), a.y(), footprint)[0] + caustics_.sample(b.x(), b.y(), footprint)[0]);
    return options().caustics * web * n.z();
  }

  SE3d path_pose_at(double object_time) const override {
    const double t = camera_time(object_time);
    const double s = start_s_ + speed_ * t;
    const Eigen::Vector3d ground = path_.position(s);
    Eigen::Vector3d ahead = path_.position(s + 1.0) - ground;
    ahead.z() = 0.0;
    const Eigen::Vector3d position(ground.x(), ground.y(), altitude_reference(ground.x(), ground.y()) + kAltitude);
    Eigen::Matrix3d R = look_rotation(ahead, Eigen::Vector3d::UnitZ());
    R = R * axis_rotation(Eigen::Vector3d::UnitX(), -kPitch + 0.03 * std::sin(2 * kPi * cycle_frequency(0.11) * t)) *
        axis_rotation(Eigen::Vector3d::UnitY(), 0.05 * std::sin(2 * kPi * cycle_frequency(0.07) * t)) *
        axis_rotation(Eigen::Vector3d::UnitZ(), 0.03 * std::sin(2 * kPi * cycle_frequency(0.13) * t));
    return SE3d(R, position);
  }

  std::unique_ptr<FrameScene> build_scene(double t, const SE3d& T_world_camera, double reach) const override {
    auto scene = std::make_unique<UnderwaterScene>(*this, T_world_camera.rotation().col(2), t);
    add_rocks(T_world_camera.translation(), scene->solids);
    if (options().moving_objects) add_life(t, T_world_camera, reach, scene->solids);
    return scene;
  }

  UntrustedPredicate untrusted() const override {
    return [](int instance) { return instance != kStaticInstance; };
  }

  // Telemetry in two corners, as ROV footage has it; its pixels become kOverlayInstance.
  void decorate(int frame, const SE3d& T_world_camera, cv::Mat& image, cv::Mat& instances) const override {
    if (!options().overlay_text) return;
    const double t = time(frame);
    const Eigen::Vector3d p = T_world_camera.translation();
    const Eigen::Vector3d forward = T_world_camera.rotation().col(2);
    double heading = std::atan2(forward.x(), forward.y()) * 180.0 / kPi;
    if (heading < 0) heading += 360.0;
    char top[96];
    char bottom[96];
    std::snprintf(top, sizeof top, "ROV-2 DEPTH %6.1f m HDG %03d", 112.0 - p.z(), static_cast<int>(heading));
    const int seconds = static_cast<int>(t);
    std::snprintf(bottom, sizeof bottom, "2026-12-12 14:%02d:%02d.%02d", 3 + seconds / 60, seconds % 60,
                  static_cast<int>(100 * (t - seconds)));
    const double scale = 0.45 * image.cols / 640.0;
    const int thickness = std::max(1, image.cols / 640);
    cv::Mat ink = cv::Mat::zeros(image.size(), CV_8UC1);
    int baseline = 0;
    const cv::Size size = cv::getTextSize(bottom, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &baseline);
    const int margin = std::max(4, image.cols / 80);
    const cv::Point corners[2] = {{margin, margin + size.height},
                                  {image.cols - margin - size.width, image.rows - margin - baseline}};
    const char* texts[2] = {top, bottom};
    for (int k = 0; k < 2; ++k) {
      cv::putText(image, texts[k], corners[k], cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), thickness + 2, cv::LINE_AA);
      cv::putText(image, texts[k], corners[k], cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255, 255, 255), thickness, cv::LINE_AA);
      cv::putText(ink, texts[k], corners[k], cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255), thickness + 2, cv::LINE_AA);
    }
    cv::dilate(ink, ink, cv::Mat());
    instances.setTo(kOverlayInstance, ink);
  }

 private:
  struct Particle {
    Eigen::Vector3d unit_position;  // in the unit cube, scaled to the particle volume
    Eigen::Vector3d drift;          // in [-0.5, 0.5]^3, scaled to metres per second
    double radius;
    int material;  // kParticle or kSnow
  };

  // Fractal heights rescaled so that no slope exceeds kMaxSlope: rays steeper than that cross the seabed
  // once, which the marcher relies on.
  void build_terrain(std::mt19937& rng) {
    heights_ = tileable_fractal(kTerrainCells, 4, 6, rng);
    double max_slope = 0.0;
    const double cell = kTerrainTile / kTerrainCells;
    for (int y = 0; y < kTerrainCells; ++y) {
      for (int x = 0; x < kTerrainCells; ++x) {
        const float h = heights_.at<float>(y, x);
        max_slope = std::max({max_slope, std::abs(heights_.at<float>(y, (x + 1) % kTerrainCells) - h) / cell,
                              std::abs(heights_.at<float>((y + 1) % kTerrainCells, x) - h) / cell});
      }
    }
    const double amplitude = std::min(1.6, kMaxSlope / max_slope);
    heights_ = (heights_ - 0.5) * amplitude;
    // The grid-point extremes bound the bilinear surface, so the marcher's bracket is exact.
    cv::minMaxLoc(heights_, &height_min_, &height_max_);
    terrain_ = cv::Mat(kTerrainCells, kTerrainCells, CV_32FC4);
    for (int y = 0; y < kTerrainCells; ++y) {
      for (int x = 0; x < kTerrainCells; ++x) {
        const auto at = [&](int yy, int xx) { return heights_.at<float>((yy + kTerrainCells) % kTerrainCells, (xx + kTerrainCells) % kTerrainCells); };
        const double dx = (at(y, x + 1) - at(y, x - 1)) / (2 * cell);
        const double dy = (at(y + 1, x) - at(y - 1, x)) / (2 * cell);
        const Eigen::Vector3d n = Eigen::Vector3d(-dx, -dy, 1.0).normalized();
        terrain_.at<cv::Vec4f>(y, x) =
            cv::Vec4f(heights_.at<float>(y, x), static_cast<float>(n.x()), static_cast<float>(n.y()), static_cast<float>(n.z()));
      }
    }
  }

  // The camera keeps its altitude over a smoothed seabed, so it glides rather than following every bump.
  double altitude_reference(double x, double y) const {
    double sum = 0.0;
    for (int i = -2; i <= 2; ++i) {
      for (int j = -2; j <= 2; ++j) sum += height(x + 1.5 * i, y + 1.5 * j);
    }
    return sum / 25.0;
  }

  void build_path(std::mt19937& rng) {
    const bool loop = options().path == CameraPath::Loop;
    const double duration = options().frames / options().fps;
    std::vector<Eigen::Vector3d> points;
    if (loop) {
      for (int k = 0; k < 12; ++k) {
        const double a = 2 * kPi * k / 12;
        points.emplace_back(4.5 * std::cos(a), 3.5 * std::sin(a), 0.0);
      }
    } else {
      std::uniform_real_distribution<double> uniform(-1.0, 1.0);
      const double length = kCameraSpeed * duration + 10.0;
      const double phase = kPi * uniform(rng);
      for (int k = 0; k * 3.0 <= length + 3.0; ++k) {
        points.emplace_back(3.0 * k, 2.5 * std::sin(0.35 * k + phase) + 0.3 * uniform(rng), 0.0);
      }
    }
    path_ = SplinePath(points, loop);
    start_s_ = loop ? 0.0 : 3.0;
    speed_ = loop ? path_.length() / duration : kCameraSpeed;
  }

  void add_rocks(const Eigen::Vector3d& eye, std::vector<Solid>& solids) const {
    const int range = static_cast<int>(std::ceil(kMaxRange / kRockCell));
    const int ci = static_cast<int>(std::floor(eye.x() / kRockCell));
    const int cj = static_cast<int>(std::floor(eye.y() / kRockCell));
    for (int i = ci - range; i <= ci + range; ++i) {
      for (int j = cj - range; j <= cj + range; ++j) {
        // Boulders up to about a metre high give the seabed relief, and a monocular initialiser parallax.
        if (cell_uniform(seed_, i, j, 0) > 0.6) continue;
        Solid rock;
        rock.shape = Shape::Ellipsoid;
        const double x = (i + cell_uniform(seed_, i, j, 1)) * kRockCell;
        const double y = (j + cell_uniform(seed_, i, j, 2)) * kRockCell;
        rock.half = Eigen::Vector3d(0.3 + 0.6 * cell_uniform(seed_, i, j, 3), 0.25 + 0.45 * cell_uniform(seed_, i, j, 4),
                                    0.2 + 0.45 * cell_uniform(seed_, i, j, 5));
        rock.center = Eigen::Vector3d(x, y, height(x, y) - 0.2 * rock.half.z());
        rock.R_world_local = axis_rotation(Eigen::Vector3d::UnitZ(), 2 * kPi * cell_uniform(seed_, i, j, 6));
        rock.material = kRock;
        solids.push_back(rock);
      }
    }
  }

  // Fish cross the view in front of the camera (reach scales them), dust clouds drift near the seabed
  // ahead, particles fill a box that travels with the camera.
  void add_life(double t, const SE3d& T_world_camera, double reach, std::vector<Solid>& solids) const {
    const double v = options().object_speed;
    const Eigen::Vector3d eye = T_world_camera.translation();
    Eigen::Vector3d forward = T_world_camera.rotation().col(2);
    forward.z() = 0.0;
    forward.normalize();
    const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ());
    const Eigen::Vector3d view_axis = T_world_camera.rotation().col(2);
    const double size = options().object_size * 8.0 * reach;
    int id = 1;
    for (int k = 0; k < fish_count_; ++k, ++id) {
      const auto& ph = phases_[static_cast<std::size_t>(k)];
      // Two schools cross the lane in opposite directions at one speed, their fish evenly spaced along it,
      // so that some fish are always in view and each stays in view for seconds.
      const double direction = k % 2 == 0 ? 1.0 : -1.0;
      const int school = (fish_count_ + 1 - k % 2) / 2;
      const double spacing = kFishLane / school;
      const double across = std::fmod(spacing * (k / 2 + 0.3 * ph[1]) + 0.35 * v * t, kFishLane) - 0.5 * kFishLane;
      const double length = size * (0.28 + 0.2 * ph[3]);
      if (length <= 0.0) continue;
      // Along the optical axis, so that the schools pass through the middle of the view.
      Eigen::Vector3d centre = eye + view_axis * (1.2 + 1.0 * ph[2]) + right * (direction * across);
      // Fish swim over rising ground rather than through it.
      centre.z() = std::max(centre.z(), height(centre.x(), centre.y()) + 0.2 * length + 0.15);
      const double wiggle = 0.25 * std::sin(2 * kPi * 1.5 * t * v + 6 * ph[0]);
      Eigen::Matrix3d R;
      R.col(0) = axis_rotation(Eigen::Vector3d::UnitZ(), wiggle) * (direction * right);
      R.col(2) = Eigen::Vector3d::UnitZ();
      R.col(1) = R.col(2).cross(R.col(0));
      Solid body;
      body.shape = Shape::Ellipsoid;
      body.R_world_local = R;
      body.center = centre;
      body.half = Eigen::Vector3d(0.5 * length, 0.09 * length, 0.18 * length);
      body.instance = id;
      body.material = kFish0 + k % 3;
      solids.push_back(body);
      Solid tail;
      tail.shape = Shape::Box;
      tail.R_world_local = R * axis_rotation(Eigen::Vector3d::UnitZ(), -2.5 * wiggle);
      tail.center = centre - R.col(0) * (0.5 * length) - tail.R_world_local.col(0) * (0.1 * length);
      tail.half = Eigen::Vector3d(0.1 * length, 0.01 * length, 0.14 * length);
      tail.instance = id;
      tail.material = kFish0 + k % 3;
      solids.push_back(tail);
    }
    for (int c = 0; c < kCloudCount; ++c, ++id) {
      for (int p = 0; p < kPuffsPerCloud; ++p) {
        const auto& ph = phases_[static_cast<std::size_t>(fish_count_ + c * kPuffsPerCloud + p)];
        const double drift = std::fmod(8.0 * ph[0] + 0.15 * v * t + 4.0 * c, 8.0) - 4.0;
        const double radius = (0.12 + 0.1 * ph[1]) * options().object_size * (0.5 + 2.0 * reach);
        Solid puff;
        puff.shape = Shape::Ellipsoid;
        puff.center = eye + forward * (2.6 + 1.2 * c + 0.5 * ph[2]) + right * (drift + 0.5 * ph[3]);
        puff.center.z() = height(puff.center.x(), puff.center.y()) + 0.5 * radius + 0.1 * ph[1];
        puff.half = Eigen::Vector3d(radius * 1.3, radius, radius * 0.7);
        puff.instance = id;
        puff.material = kDust;
        solids.push_back(puff);
      }
    }
    const Eigen::Vector3d box(6.0, 6.0, 3.0);
    for (const Particle& particle : particles_) {
      Solid speck;
      speck.shape = Shape::Ellipsoid;
      Eigen::Vector3d p = particle.unit_position.cwiseProduct(box) + particle.drift * (0.1 * v * t) +
                          Eigen::Vector3d(0.02, 0.01, -0.02) * (v * t);
      // Wrap into the box centred on the camera: particles leaving at the far side re-enter at the other.
      for (int k = 0; k < 3; ++k) p[k] -= box[k] * std::floor((p[k] - eye[k]) / box[k] + 0.5);
      speck.center = p;
      speck.half = Eigen::Vector3d::Constant(particle.radius);
      speck.instance = id++;
      speck.material = particle.material;
      solids.push_back(speck);
    }
  }

  std::uint64_t seed_ = 1;
  cv::Mat heights_;
  // CV_32FC4 per grid point: height and unit normal side by side, so a ray's lookups share cache lines.
  cv::Mat terrain_;
  double height_min_ = 0.0;
  double height_max_ = 0.0;
  SplinePath path_;
  double start_s_ = 0.0;
  double speed_ = kCameraSpeed;
  MipTexture seabed_, fish_, mottled_, dust_;
  MipTexture caustics_;  // only with options().caustics
  std::vector<Material> materials_;
  int fish_count_ = 5;
  std::vector<std::array<double, 4>> phases_;
  std::vector<Particle> particles_;
};

// The height above the seabed along a ray, f(t), changes no faster than L = |d_z| + kMaxSlope |d_xy|. A
// ray descending more steeply than the steepest slope (all rays of the default camera) sees f fall strictly,
// so the one crossing is bracketed between the planes of the highest and lowest ground and found by the
// Illinois variant of regula falsi in a dozen evaluations. Shallower rays march: they cannot meet the seabed
// sooner than f / L, and the last two samples give the crossing by the secant rule.
void UnderwaterScene::trace_environment(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                        SurfaceHit& hit) const {
  if (direction.z() >= -1e-6) return;
  const double descent = -direction.z();
  const double horizontal = std::sqrt(direction.x() * direction.x() + direction.y() * direction.y());
  double t = std::max(0.0, (origin.z() - model_.height_max()) / descent);
  const double t_end = std::min({kMaxRange, hit.t, (origin.z() - model_.height_min()) / descent + 1e-6});
  const auto above = [&](double s) {
    const Eigen::Vector3d p = origin + s * direction;
    return p.z() - model_.height(p.x(), p.y());
  };
  constexpr double kTolerance = 1e-5;
  if (descent > kMaxSlope * horizontal) {
    double lo = t;
    double hi = t_end;
    double f_lo = kInfinity;
    double f_hi = kInfinity;
    // A neighbouring ray's crossing usually lies in the grid cell of this one: then it is exact in one step.
    double exact = 0.0;
    if (hit.hint > lo && hit.hint < hi && model_.crossing_in_cell(origin, direction, hit.hint, exact)) {
      if (exact > t_end) return;
      set_seabed_hit(origin, direction, exact, hit);
      return;
    }
    // Failing that, it usually lies within a percent of the neighbour's distance.
    if (hit.hint > lo && hit.hint < hi) {
      const double a = std::max(lo, 0.99 * hit.hint);
      const double b = std::min(hi, 1.01 * hit.hint);
      const double f_a = above(a);
      const double f_b = f_a > 0 ? above(b) : kInfinity;
      if (f_a <= 0) {
        hi = a;
        f_hi = f_a;
      } else if (f_b <= 0) {
        lo = a;
        f_lo = f_a;
        hi = b;
        f_hi = f_b;
      } else {
        lo = b;
        f_lo = f_b;
      }
    }
    if (f_lo == kInfinity) f_lo = above(lo);
    if (f_hi == kInfinity) f_hi = above(hi);
    if (f_hi > 0) return;
    t = lo;
    double f = f_lo;
    int side = 0;
    for (int k = 0; k < 60 && f_lo > 0 && std::abs(f) > kTolerance && hi - lo > kTolerance; ++k) {
      t = hi - f_hi * (hi - lo) / (f_hi - f_lo);
      f = above(t);
      if (f > 0) {
        lo = t;
        f_lo = f;
        if (side == 1) f_hi *= 0.5;
        side = 1;
      } else {
        hi = t;
        f_hi = f;
        if (side == -1) f_lo *= 0.5;
        side = -1;
      }
    }
  } else {
    const double lipschitz = descent + kMaxSlope * horizontal;
    double f = above(t);
    double t_prev = t;
    double f_prev = f;
    // Safe steps until 2 cm above the seabed, where it is planar enough for the secant rule to finish.
    constexpr double kNear = 0.02;
    for (int step = 0; step < 200 && f > kNear; ++step) {
      t_prev = t;
      f_prev = f;
      t += std::max(f / lipschitz, 1e-4);
      if (t > t_end) return;
      f = above(t);
    }
    if (f > kNear) return;
    for (int k = 0; k < 5 && std::abs(f) > kTolerance && f_prev != f; ++k) {
      const double t_next = t - f * (t - t_prev) / (f - f_prev);
      t_prev = t;
      f_prev = f;
      t = t_next;
      f = above(t);
    }
  }
  if (t >= hit.t || t > t_end) return;
  set_seabed_hit(origin, direction, t, hit);
}

void UnderwaterScene::set_seabed_hit(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t,
                                     SurfaceHit& hit) const {
  const Eigen::Vector3d p = origin + t * direction;
  hit.t = t;
  hit.instance = kStaticInstance;
  hit.normal = model_.height_normal(p.x(), p.y());
  hit.uv = p.head<2>();
  hit.material = kSeabed;
}

// I = J t + A (1 - t) per channel, t = exp(-beta_c turbidity d), J lit by the lamp at the camera (Gaussian
// beam, inverse square) and by any caustics. Whether the seabed shows structure is the lamp's alone, so
// caustics do not change the mask.
cv::Vec3f UnderwaterScene::shade(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, SurfaceHit& hit,
                                 double footprint) const {
  if (hit.material < 0) return kVeiling * 255.0f;
  const Material& material = model_.materials()[static_cast<std::size_t>(hit.material)];
  cv::Vec3f albedo = material.texture->sample(hit.uv.x(), hit.uv.y(), footprint);
  for (int k = 0; k < 3; ++k) albedo[k] *= material.tint[k];
  const double cos_incidence = std::max(0.0, -hit.normal.dot(direction));
  // Gaussian in the off-axis angle, with angle^2 ~ 2 (1 - cos angle).
  const double beam = std::exp(-2.0 * (1.0 - direction.dot(beam_axis_)) / (kLampCone * kLampCone));
  const double distance = std::max(hit.t, 0.2);
  const double irradiance = beam * kLampReference * kLampReference / (distance * distance) * (0.15 + 0.85 * cos_incidence);
  const double highlight = material.specular > 0 ? material.specular * std::pow(cos_incidence, material.shininess) : 0.0;
  double lit = irradiance;
  if (model_.options().caustics > 0 && hit.instance == kStaticInstance) {
    lit += model_.caustic_light(origin + hit.t * direction, hit.normal, time_, footprint);
  }
  const double turbidity = model_.options().water_turbidity;
  cv::Vec3f out;
  double transmitted = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double transmission = std::exp(-(kBeta[k] * turbidity) * hit.t);
    transmitted += transmission / 3.0;
    const double radiance = std::min(1.0, (1.1 * albedo[k] + highlight) * lit);
    out[k] = static_cast<float>(255.0 * (radiance * transmission + kVeiling[k] * (1.0 - transmission)));
  }
  if (hit.instance == kStaticInstance && transmitted * irradiance < kVisibleStructure) hit.instance = kNoSurfaceInstance;
  return out;
}

}  // namespace

std::shared_ptr<const SceneModel> make_underwater_model(const WorldOptions& options) {
  return std::make_shared<UnderwaterModel>(options);
}

}  // namespace maskslam::detail
