#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/imgproc.hpp>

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
constexpr double kRockCell = 4.0;
constexpr int kParticleCount = 240;
constexpr int kCloudCount = 2;
constexpr int kPuffsPerCloud = 5;

enum MaterialId : int { kSeabed = 0, kRock = 1, kFish0 = 2, kDust = 5, kParticle = 6, kMaterialCount = 7 };

const cv::Vec3f kBeta(0.12f, 0.15f, 0.35f);      // attenuation per metre, B G R
const cv::Vec3f kVeiling(0.30f, 0.22f, 0.04f);    // water colour A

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

cv::Mat fish_texture(std::mt19937& rng) {
  const int n = 128;  // 0.5 m per tile
  const cv::Mat tone = tileable_fractal(n, 8, 4, rng);
  cv::Mat out(n, n, CV_8UC3);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const bool stripe = (x / 16) % 2 == 0;
      const float v = (stripe ? 0.9f : 0.45f) * (0.8f + 0.4f * tone.at<float>(y, x));
      out.at<cv::Vec3b>(y, x) = cv::Vec3b::all(cv::saturate_cast<uchar>(v * 255));
    }
  }
  return out;
}

cv::Mat mottled_texture(int n, std::mt19937& rng) {
  const cv::Mat tone = tileable_fractal(n, 8, 5, rng);
  cv::Mat out(n, n, CV_8UC3);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) out.at<cv::Vec3b>(y, x) = cv::Vec3b::all(cv::saturate_cast<uchar>((0.5f + 0.5f * tone.at<float>(y, x)) * 255));
  }
  return out;
}

class UnderwaterModel;

class UnderwaterScene : public FrameScene {
 public:
  // The lamp shines along the camera's optical axis `beam_axis` (world frame).
  UnderwaterScene(const UnderwaterModel& model, const Eigen::Vector3d& beam_axis) : model_(model), beam_axis_(beam_axis) {}
  void trace_environment(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                         SurfaceHit& hit) const override;
  cv::Vec3f shade(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, SurfaceHit& hit,
                  double footprint) const override;

 private:
  const UnderwaterModel& model_;
  Eigen::Vector3d beam_axis_;
};

class UnderwaterModel : public SceneModel {
 public:
  explicit UnderwaterModel(const WorldOptions& options) : SceneModel("underwater", options, 0.8) {
    seed_ = options.seed;
    std::mt19937 rng(static_cast<std::uint32_t>(options.seed * 3266489917u + 5));
    build_terrain(rng);
    build_path(rng);
    seabed_ = MipTexture(seabed_texture(rng), kSeabedTile / 1024);
    fish_ = MipTexture(fish_texture(rng), 0.5 / 128);
    mottled_ = MipTexture(mottled_texture(256, rng), 1.0 / 256);
    materials_.resize(kMaterialCount);
    materials_[kSeabed] = {&seabed_, {1, 1, 1}, 0, 1};
    materials_[kRock] = {&mottled_, {0.42f, 0.45f, 0.48f}, 0.1f, 8};
    materials_[kFish0] = {&fish_, {0.55f, 0.75f, 0.95f}, 0.3f, 20};
    materials_[kFish0 + 1] = {&fish_, {0.75f, 0.75f, 0.7f}, 0.3f, 20};
    materials_[kFish0 + 2] = {&fish_, {0.35f, 0.6f, 0.8f}, 0.3f, 20};
    materials_[kDust] = {&mottled_, {0.55f, 0.65f, 0.7f}, 0, 1};
    materials_[kParticle] = {&mottled_, {1.2f, 1.2f, 1.2f}, 0, 1};
    fish_count_ = options.object_count == 0 ? 6 : options.object_count;
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    for (int k = 0; k < fish_count_ + kCloudCount * kPuffsPerCloud; ++k) {
      phases_.push_back({uniform(rng), uniform(rng), uniform(rng), uniform(rng)});
    }
    for (int k = 0; k < kParticleCount; ++k) {
      particles_.push_back({Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng)),
                            Eigen::Vector3d(uniform(rng) - 0.5, uniform(rng) - 0.5, uniform(rng) - 0.5),
                            0.002 + 0.004 * uniform(rng)});
    }
  }

  double height(double x, double y) const {
    const double scale = kTerrainCells / kTerrainTile;
    const double gx = x * scale;
    const double gy = y * scale;
    const double fx = std::floor(gx);
    const double fy = std::floor(gy);
    const double ax = gx - fx;
    const double ay = gy - fy;
    const int mask = kTerrainCells - 1;
    const int x0 = static_cast<int>(static_cast<std::int64_t>(fx) & mask);
    const int y0 = static_cast<int>(static_cast<std::int64_t>(fy) & mask);
    const int x1 = (x0 + 1) & mask;
    const int y1 = (y0 + 1) & mask;
    const float* r0 = heights_.ptr<float>(y0);
    const float* r1 = heights_.ptr<float>(y1);
    const double top = r0[x0] + ax * (r0[x1] - r0[x0]);
    const double bottom = r1[x0] + ax * (r1[x1] - r1[x0]);
    return top + ay * (bottom - top);
  }

  Eigen::Vector3d height_normal(double x, double y) const {
    const double h = 0.5 * kTerrainTile / kTerrainCells;
    const double dx = (height(x + h, y) - height(x - h, y)) / (2 * h);
    const double dy = (height(x, y + h) - height(x, y - h)) / (2 * h);
    return Eigen::Vector3d(-dx, -dy, 1.0).normalized();
  }

  double height_min() const { return height_min_; }
  double height_max() const { return height_max_; }
  const std::vector<Material>& materials() const { return materials_; }

  SE3d T_world_camera(int frame) const override {
    const double t = time(frame);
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

  std::unique_ptr<FrameScene> build_scene(int frame, const SE3d& T_world_camera, double reach) const override {
    auto scene = std::make_unique<UnderwaterScene>(*this, T_world_camera.rotation().col(2));
    add_rocks(T_world_camera.translation(), scene->solids);
    if (options().moving_objects) add_life(frame, T_world_camera, reach, scene->solids);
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
        if (cell_uniform(seed_, i, j, 0) > 0.45) continue;
        Solid rock;
        rock.shape = Shape::Ellipsoid;
        const double x = (i + cell_uniform(seed_, i, j, 1)) * kRockCell;
        const double y = (j + cell_uniform(seed_, i, j, 2)) * kRockCell;
        rock.half = Eigen::Vector3d(0.25 + 0.4 * cell_uniform(seed_, i, j, 3), 0.2 + 0.3 * cell_uniform(seed_, i, j, 4),
                                    0.15 + 0.25 * cell_uniform(seed_, i, j, 5));
        rock.center = Eigen::Vector3d(x, y, height(x, y) - 0.3 * rock.half.z());
        rock.R_world_local = axis_rotation(Eigen::Vector3d::UnitZ(), 2 * kPi * cell_uniform(seed_, i, j, 6));
        rock.material = kRock;
        solids.push_back(rock);
      }
    }
  }

  // Fish cross the view in front of the camera (reach scales them), dust clouds drift near the seabed
  // ahead, particles fill a box that travels with the camera.
  void add_life(int frame, const SE3d& T_world_camera, double reach, std::vector<Solid>& solids) const {
    const double t = time(frame);
    const double v = options().object_speed;
    const Eigen::Vector3d eye = T_world_camera.translation();
    Eigen::Vector3d forward = T_world_camera.rotation().col(2);
    forward.z() = 0.0;
    forward.normalize();
    const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ());
    const double size = options().object_size * 8.0 * reach;
    int id = 1;
    for (int k = 0; k < fish_count_; ++k, ++id) {
      const auto& ph = phases_[static_cast<std::size_t>(k)];
      const double direction = ph[0] < 0.5 ? 1.0 : -1.0;
      const double across = std::fmod(6.0 * ph[1] + 0.35 * v * t * (0.7 + 0.6 * ph[2]), 6.0) - 3.0;
      const double length = size * (0.28 + 0.2 * ph[3]);
      if (length <= 0.0) continue;
      Eigen::Vector3d centre = eye + forward * (1.6 + 2.0 * ph[2]) + right * (direction * across) -
                               Eigen::Vector3d::UnitZ() * (0.9 + 0.5 * ph[3]);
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
      speck.material = kParticle;
      solids.push_back(speck);
    }
  }

  std::uint64_t seed_ = 1;
  cv::Mat heights_;
  double height_min_ = 0.0;
  double height_max_ = 0.0;
  SplinePath path_;
  double start_s_ = 0.0;
  double speed_ = kCameraSpeed;
  MipTexture seabed_, fish_, mottled_;
  std::vector<Material> materials_;
  int fish_count_ = 5;
  std::vector<std::array<double, 4>> phases_;
  std::vector<Particle> particles_;
};

// Lipschitz ray marching: above the seabed, the ray cannot meet it sooner than (height above ground) / L,
// L = |d_z| + kMaxSlope |d_xy|; the last two samples then give the crossing by the secant rule.
void UnderwaterScene::trace_environment(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                        SurfaceHit& hit) const {
  if (direction.z() >= -1e-6) return;
  const double descent = -direction.z();
  const double lipschitz = descent + kMaxSlope * std::hypot(direction.x(), direction.y());
  double t = std::max(0.0, (origin.z() - model_.height_max()) / descent);
  const double t_end = std::min({kMaxRange, hit.t, (origin.z() - model_.height_min()) / descent + 1e-6});
  const auto above = [&](double s) {
    const Eigen::Vector3d p = origin + s * direction;
    return p.z() - model_.height(p.x(), p.y());
  };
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
  for (int k = 0; k < 5 && std::abs(f) > 1e-7 && f_prev != f; ++k) {
    const double t_next = t - f * (t - t_prev) / (f - f_prev);
    t_prev = t;
    f_prev = f;
    t = t_next;
    f = above(t);
  }
  if (t >= hit.t || t > t_end) return;
  const Eigen::Vector3d p = origin + t * direction;
  hit.t = t;
  hit.instance = kStaticInstance;
  hit.normal = model_.height_normal(p.x(), p.y());
  hit.uv = p.head<2>();
  hit.material = kSeabed;
}

// I = J t + A (1 - t) per channel, J lit by the lamp at the camera (Gaussian beam, inverse square).
cv::Vec3f UnderwaterScene::shade(const Eigen::Vector3d&, const Eigen::Vector3d& direction, SurfaceHit& hit,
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
  cv::Vec3f out;
  double transmitted = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double transmission = std::exp(-kBeta[k] * hit.t);
    transmitted += transmission / 3.0;
    const double radiance = std::min(1.0, (1.1 * albedo[k] + highlight) * irradiance);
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
