#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "photo_textures.hpp"
#include "render_core.hpp"

namespace maskslam::detail {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kBlock = 48.0;          // road centre lines at multiples of this, metres
constexpr double kRoadHalfWidth = 6.0;
constexpr double kSidewalkWidth = 4.0;
constexpr double kLaneOffset = 1.8;      // lane centre from the road centre line
constexpr double kParkingOffset = 4.7;
constexpr double kLaneLine = 3.5;
constexpr double kCameraHeight = 1.4;
constexpr double kCameraSpeed = 9.0;
constexpr double kCornerControl = 8.0;   // route control points this far before and after an intersection
constexpr double kCellRange = 140.0;     // cells further than this are not built into a frame
constexpr double kSunElevation = 0.85;
// Cloud shadows: a fractal cover, 320 m per tile, thresholded to clouds some 30 to 80 m across with soft
// edges, blown across the city at about 4 m/s.
constexpr double kCloudTile = 320.0;
constexpr int kCloudSize = 256;
const Eigen::Vector2d kWind(3.2, 2.4);

enum MaterialId : int {
  kGround = 0,
  kFacade0 = 1,  // three façade styles follow
  kPole = 4,
  kCarBody0 = 5,  // five paint colours follow
  kCabin = 10,
  kVan = 11,
  kCloth0 = 12,  // three cloth colours follow
  kSkin = 15,
  kMovingCar0 = 16,  // five two-tone paints follow
  kMovingCabin = 21,
  kWheel = 22,
  kMaterialCount = 23
};

const cv::Vec3f kPaints[5] = {{0.2f, 0.2f, 0.8f}, {0.75f, 0.75f, 0.75f}, {0.7f, 0.35f, 0.15f}, {0.15f, 0.15f, 0.15f}, {0.2f, 0.65f, 0.8f}};

cv::Mat to_bgr8(const cv::Mat& bgr_float) {
  cv::Mat out;
  bgr_float.convertTo(out, CV_8UC3, 255.0);
  return out;
}

cv::Mat gray_noise_texture(int size, int cells, cv::Vec3f base, float contrast, std::mt19937& rng) {
  const cv::Mat noise = tileable_fractal(size, cells, 5, rng);
  cv::Mat out(size, size, CV_32FC3);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) out.at<cv::Vec3f>(y, x) = base * (1.0f - contrast + 2.0f * contrast * noise.at<float>(y, x));
  }
  return out;
}

void speckle(cv::Mat& bgr, int count, int max_radius, float strength, std::mt19937& rng) {
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int i = 0; i < count; ++i) {
    const cv::Point c(static_cast<int>(uniform(rng) * bgr.cols), static_cast<int>(uniform(rng) * bgr.rows));
    const int r = 1 + static_cast<int>(uniform(rng) * max_radius);
    const float f = 1.0f + strength * static_cast<float>(uniform(rng) < 0.5 ? -1.0 : 1.0);
    const cv::Rect box(c - cv::Point(r, r), cv::Size(2 * r + 1, 2 * r + 1));
    draw_wrapped(bgr, box, [&](cv::Point offset) { bgr((box + offset) & cv::Rect(0, 0, bgr.cols, bgr.rows)) *= f; });
  }
}

// 12 m x 12 m of façade: four window columns per tile and four storeys.
cv::Mat facade_texture(int style, std::mt19937& rng) {
  const int n = 1024;
  const double texel = 12.0 / n;
  static const cv::Vec3f kWalls[3] = {{0.30f, 0.36f, 0.62f}, {0.58f, 0.58f, 0.56f}, {0.55f, 0.70f, 0.78f}};
  cv::Mat wall = gray_noise_texture(n, 16, kWalls[style], 0.12f, rng);
  const cv::Scalar mortar(0.55 * kWalls[style][0], 0.55 * kWalls[style][1], 0.55 * kWalls[style][2]);
  if (style == 0) {
    const int course = static_cast<int>(0.25 / texel + 0.5);
    for (int row = 0; row * course < n; ++row) {
      cv::line(wall, {0, row * course}, {n, row * course}, mortar, 2);
      for (int x = (row % 2) * course; x < n; x += 2 * course) cv::line(wall, {x, row * course}, {x, (row + 1) * course}, mortar, 2);
    }
  } else {
    const int panel = n / 8;
    for (int k = 0; k <= 8; ++k) {
      cv::line(wall, {0, k * panel}, {n, k * panel}, mortar, 3);
      if (style == 1) cv::line(wall, {k * panel, 0}, {k * panel, n}, mortar, 3);
    }
  }
  speckle(wall, 3000, 3, 0.15f, rng);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const int cell = n / 4;
  for (int floor = 0; floor < 4; ++floor) {
    for (int column = 0; column < 4; ++column) {
      const int x0 = column * cell + cell / 4;
      const int y0 = floor * cell + cell / 4;
      const cv::Rect window(x0, y0, cell / 2, cell * 9 / 16);
      const double light = 0.15 + 0.35 * uniform(rng);
      cv::rectangle(wall, window, cv::Scalar(0.92, 0.92, 0.9), cv::FILLED);
      const cv::Rect glass(window.x + 8, window.y + 8, window.width - 16, window.height - 16);
      cv::rectangle(wall, glass, cv::Scalar(light * 1.2, light, light * 0.8), cv::FILLED);
      cv::line(wall, {glass.x + glass.width / 2, glass.y}, {glass.x + glass.width / 2, glass.y + glass.height},
               cv::Scalar(0.9, 0.9, 0.88), 5);
      cv::line(wall, {glass.x, glass.y + glass.height / 3}, {glass.x + glass.width, glass.y + glass.height / 3},
               cv::Scalar(0.9, 0.9, 0.88), 5);
      if (uniform(rng) < 0.5) {
        cv::rectangle(wall, cv::Rect(glass.x + 6, glass.y + glass.height / 3 + 6, glass.width / 2 - 10, glass.height / 3),
                      cv::Scalar(0.2 + 0.5 * uniform(rng), 0.3 + 0.5 * uniform(rng), 0.5 + 0.4 * uniform(rng)), cv::FILLED);
      }
    }
  }
  return to_bgr8(wrap_blur(wall, 0.7));
}

cv::Mat asphalt_texture(std::mt19937& rng) {
  cv::Mat a = gray_noise_texture(1024, 32, {0.24f, 0.24f, 0.25f}, 0.2f, rng);
  speckle(a, 30000, 2, 0.45f, rng);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int crack = 0; crack < 25; ++crack) {
    std::vector<cv::Point> line{{static_cast<int>(uniform(rng) * 1024), static_cast<int>(uniform(rng) * 1024)}};
    double heading = uniform(rng) * 2 * kPi;
    for (int step = 0; step < 12; ++step) {
      heading += 0.8 * (uniform(rng) - 0.5);
      line.push_back(line.back() + cv::Point(static_cast<int>(20 * std::cos(heading)), static_cast<int>(20 * std::sin(heading))));
    }
    draw_wrapped(a, cv::boundingRect(line) + cv::Size(4, 4) - cv::Point(2, 2), [&](cv::Point offset) {
      std::vector<cv::Point> shifted(line);
      for (auto& p : shifted) p += offset;
      cv::polylines(a, shifted, false, cv::Scalar(0.08, 0.08, 0.08), 2, cv::LINE_AA);
    });
  }
  return to_bgr8(wrap_blur(a, 0.6));
}

// Paving slabs of 0.5 m with dark joints, 2 m per tile.
cv::Mat paving_texture(std::mt19937& rng) {
  const int n = 512;
  cv::Mat p = gray_noise_texture(n, 16, {0.55f, 0.57f, 0.6f}, 0.1f, rng);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const int slab = n / 4;
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 4; ++x) p(cv::Rect(x * slab, y * slab, slab, slab)) *= 0.8 + 0.4 * uniform(rng);
  }
  for (int k = 0; k < 4; ++k) {
    cv::line(p, {k * slab, 0}, {k * slab, n}, cv::Scalar(0.15, 0.15, 0.15), 4);
    cv::line(p, {0, k * slab}, {n, k * slab}, cv::Scalar(0.15, 0.15, 0.15), 4);
  }
  speckle(p, 4000, 2, 0.25f, rng);
  return to_bgr8(wrap_blur(p, 0.7));
}

cv::Mat lawn_texture(std::mt19937& rng) {
  cv::Mat g = gray_noise_texture(512, 32, {0.18f, 0.45f, 0.30f}, 0.3f, rng);
  speckle(g, 8000, 2, 0.4f, rng);
  return to_bgr8(wrap_blur(g, 0.6));
}

// Car paint with panel seams and a dark window band; the tint gives the colour.
cv::Mat car_texture(std::mt19937& rng) {
  const int n = 256;  // 4 m per tile
  cv::Mat c = gray_noise_texture(n, 8, {0.85f, 0.85f, 0.85f}, 0.05f, rng);
  for (int x = 0; x < n; x += n / 4) cv::line(c, {x, 0}, {x, n}, cv::Scalar(0.2, 0.2, 0.2), 2);
  cv::line(c, {0, 30}, {n, 30}, cv::Scalar(0.2, 0.2, 0.2), 2);
  for (int x = n / 8; x < n; x += n / 4) cv::rectangle(c, cv::Rect(x - 6, 40, 12, 4), cv::Scalar(0.1, 0.1, 0.1), cv::FILLED);
  cv::rectangle(c, cv::Rect(0, 0, n, 8), cv::Scalar(0.12, 0.12, 0.12), cv::FILLED);
  return to_bgr8(wrap_blur(c, 0.6));
}

cv::Mat glass_texture(std::mt19937& rng) {
  const int n = 128;  // 2 m per tile
  cv::Mat g = gray_noise_texture(n, 8, {0.25f, 0.2f, 0.18f}, 0.3f, rng);
  for (int x = 0; x < n; x += n / 2) cv::line(g, {x, 0}, {x, n}, cv::Scalar(0.6, 0.6, 0.6), 3);
  return to_bgr8(wrap_blur(g, 0.6));
}

// Plaid with stitched seams and buttons, 1 m per tile; the tint gives the colour.
cv::Mat cloth_texture(std::mt19937& rng) {
  const int n = 128;
  cv::Mat c = gray_noise_texture(n, 8, {0.8f, 0.8f, 0.8f}, 0.15f, rng);
  for (int k = 0; k < n; k += 16) {
    cv::line(c, {0, k}, {n, k}, cv::Scalar::all(0.3), 3);
    cv::line(c, {k + 8, 0}, {k + 8, n}, cv::Scalar::all(0.45), 2);
  }
  for (int y = 6; y < n; y += 32) cv::circle(c, {n / 2, y}, 2, cv::Scalar::all(0.05), cv::FILLED);
  cv::line(c, {n / 2 - 4, 0}, {n / 2 - 4, n}, cv::Scalar::all(1.0), 1);
  return to_bgr8(wrap_blur(c, 0.5));
}

// Paint of a moving car, 4 m per tile in the car's local frame (u along the car or across its ends, v up
// from the sill; above 0.8 m the rows are the roof and bonnet). Two tones split by a chrome strip, door
// seams and handles, lamps at the corners and a number plate at the ends: what ORB finds on real traffic.
cv::Mat moving_car_texture(const cv::Vec3f& paint, int plate_seed, std::mt19937& rng) {
  const int n = 512;
  const double texels = n / 4.0;  // per metre
  const auto px = [&](double metres) { return static_cast<int>(std::lround(metres * texels)); };
  const cv::Vec3f lower = paint * 0.55f;
  cv::Mat c = gray_noise_texture(n, 16, {1.0f, 1.0f, 1.0f}, 0.04f, rng);
  for (int y = 0; y < n; ++y) {
    const double v = y / texels;
    const cv::Vec3f tone = v < 0.22 ? cv::Vec3f(0.1f, 0.1f, 0.1f) : v < 0.45 ? lower : paint;
    for (int x = 0; x < n; ++x) {
      cv::Vec3f& texel = c.at<cv::Vec3f>(y, x);
      for (int k = 0; k < 3; ++k) texel[k] *= tone[k];
    }
  }
  cv::rectangle(c, cv::Rect(0, px(0.45), n, px(0.05)), cv::Scalar::all(0.95), cv::FILLED);
  const cv::Scalar seam(0.08, 0.08, 0.08);
  for (const double u : {1.8, 2.9, 3.9}) cv::line(c, {px(u), px(0.22)}, {px(u), px(0.8)}, seam, 2);
  for (const double u : {2.3, 3.4}) cv::rectangle(c, cv::Rect(px(u), px(0.6), px(0.18), px(0.04)), seam, cv::FILLED);
  for (int x = 0; x < n; x += px(0.15)) cv::line(c, {x, px(0.04)}, {x, px(0.18)}, cv::Scalar::all(0.3), 2);
  for (const double u : {0.05, 1.45}) {
    const cv::Rect lamp(px(u), px(0.52), px(0.3), px(0.16));
    cv::rectangle(c, lamp, cv::Scalar(0.15, 0.15, 0.85), cv::FILLED);
    cv::rectangle(c, cv::Rect(lamp.x + px(0.18), lamp.y + 2, px(0.1), lamp.height - 4), cv::Scalar(0.3, 0.75, 1.0), cv::FILLED);
    cv::rectangle(c, lamp, seam, 1);
  }
  const cv::Rect plate(px(0.65), px(0.26), px(0.5), px(0.14));
  cv::rectangle(c, plate, cv::Scalar::all(0.95), cv::FILLED);
  cv::rectangle(c, plate, seam, 1);
  char number[16];
  std::snprintf(number, sizeof number, "M %03d KS", 100 + plate_seed % 900);
  cv::putText(c, number, plate.tl() + cv::Point(3, plate.height - 4), cv::FONT_HERSHEY_SIMPLEX, 0.42, seam, 1, cv::LINE_AA);
  for (double u = 0.6; u < 4.0; u += 1.1) cv::line(c, {px(u), px(0.8)}, {px(u), n}, seam, 2);
  cv::rectangle(c, cv::Rect(px(1.4), px(1.05), px(1.0), px(0.55)), cv::Scalar::all(0.12), cv::FILLED);
  return to_bgr8(wrap_blur(c, 0.6));
}

// Windows of a moving car, 2 m per tile: tinted glass between pillars, headrests behind it, sky reflections.
cv::Mat moving_glass_texture(std::mt19937& rng) {
  const int n = 256;
  const double texels = n / 2.0;
  cv::Mat g = gray_noise_texture(n, 8, {0.22f, 0.2f, 0.18f}, 0.25f, rng);
  for (int k = 0; k < 3; ++k) {
    const int x = static_cast<int>((0.1 + 0.65 * k) * texels);
    cv::rectangle(g, cv::Rect(x, 0, 10, n), cv::Scalar::all(0.12), cv::FILLED);
    cv::ellipse(g, cv::Point(x + 45, static_cast<int>(0.3 * texels)), cv::Size(12, 16), 0, 0, 360, cv::Scalar::all(0.06), cv::FILLED, cv::LINE_AA);
    cv::line(g, {x + 20, n}, {x + 70, 0}, cv::Scalar(0.75, 0.7, 0.65), 4, cv::LINE_AA);
  }
  cv::rectangle(g, cv::Rect(0, 0, n, 5), cv::Scalar::all(0.85), cv::FILLED);
  return to_bgr8(wrap_blur(g, 0.6));
}

// Tyre and rim, 0.8 m per tile, centred on the tile corner where a wheel cap's texture origin lies.
cv::Mat wheel_texture() {
  const int n = 128;
  const double texels = n / 0.8;
  cv::Mat w(n, n, CV_32FC3, cv::Scalar::all(0.08));
  const cv::Rect bounds(-n / 2, -n / 2, n, n);
  draw_wrapped(w, bounds, [&](cv::Point offset) {
    const cv::Point hub = offset;
    cv::circle(w, hub, static_cast<int>(0.22 * texels), cv::Scalar::all(0.75), cv::FILLED, cv::LINE_AA);
    for (int spoke = 0; spoke < 5; ++spoke) {
      const double a = 2 * kPi * spoke / 5;
      const cv::Point hole = hub + cv::Point(static_cast<int>(0.13 * texels * std::cos(a)), static_cast<int>(0.13 * texels * std::sin(a)));
      cv::circle(w, hole, static_cast<int>(0.05 * texels), cv::Scalar::all(0.1), cv::FILLED, cv::LINE_AA);
    }
    cv::circle(w, hub, static_cast<int>(0.04 * texels), cv::Scalar::all(0.3), cv::FILLED, cv::LINE_AA);
  });
  for (int y = 0; y < n; y += 8) cv::line(w, {0, y}, {n, y}, cv::Scalar::all(0.18), 2);
  return to_bgr8(wrap_blur(w, 0.5));
}

// The van's rear doors in u, v in [0, 2] m (windows, split line, handles, plate, lamps, bumper and a
// sticker), its sides beyond u = 2 m lettered with the firm's name; 8 m per tile.
cv::Mat van_texture(std::mt19937& rng) {
  const int n = 1024;
  const double texels = n / 8.0;
  const auto px = [&](double metres) { return static_cast<int>(std::lround(metres * texels)); };
  const auto box = [&](double u0, double v0, double u1, double v1) { return cv::Rect(px(u0), px(v0), px(u1 - u0), px(v1 - v0)); };
  cv::Mat c = gray_noise_texture(n, 32, {0.88f, 0.88f, 0.86f}, 0.05f, rng);
  const cv::Scalar dark(0.08, 0.08, 0.08);
  cv::rectangle(c, box(0, 0, 8, 0.25), dark, cv::FILLED);
  for (double u = 0.1; u < 8; u += 0.2) cv::rectangle(c, box(u, 0.05, u + 0.08, 0.2), cv::Scalar::all(0.35), cv::FILLED);
  cv::line(c, {px(1.0), px(0.25)}, {px(1.0), px(1.95)}, dark, 3);
  for (const double u : {0.15, 1.1}) {
    cv::rectangle(c, box(u, 1.25, u + 0.75, 1.8), cv::Scalar(0.2, 0.18, 0.16), cv::FILLED);
    cv::line(c, {px(u + 0.1), px(1.78)}, {px(u + 0.5), px(1.27)}, cv::Scalar(0.7, 0.68, 0.65), 4, cv::LINE_AA);
  }
  for (const double u : {0.88, 1.05}) cv::rectangle(c, box(u, 0.88, u + 0.07, 0.95), dark, cv::FILLED);
  for (const double u : {0.02, 1.83}) {
    cv::rectangle(c, box(u, 0.4, u + 0.15, 1.1), cv::Scalar(0.12, 0.12, 0.8), cv::FILLED);
    cv::rectangle(c, box(u + 0.03, 0.75, u + 0.12, 0.9), cv::Scalar(0.3, 0.75, 1.0), cv::FILLED);
  }
  const cv::Rect plate = box(0.75, 0.3, 1.25, 0.42);
  cv::rectangle(c, plate, cv::Scalar(0.35, 0.85, 0.95), cv::FILLED);
  cv::putText(c, "B 4072 VK", plate.tl() + cv::Point(4, plate.height - 3), cv::FONT_HERSHEY_SIMPLEX, 0.45, dark, 1, cv::LINE_AA);
  cv::putText(c, "HOW IS MY DRIVING?", cv::Point(px(0.2), px(0.62)), cv::FONT_HERSHEY_SIMPLEX, 0.5, dark, 1, cv::LINE_AA);
  cv::putText(c, "0800 31 77 52", cv::Point(px(1.1), px(0.75)), cv::FONT_HERSHEY_SIMPLEX, 0.45, dark, 1, cv::LINE_AA);
  cv::rectangle(c, box(2.2, 0.3, 7.8, 0.4), cv::Scalar(0.7, 0.3, 0.1), cv::FILLED);
  cv::putText(c, "NORDFRACHT", cv::Point(px(2.4), px(1.0)), cv::FONT_HERSHEY_DUPLEX, 2.4, cv::Scalar(0.6, 0.25, 0.05), 5, cv::LINE_AA);
  cv::putText(c, "express 24h  logistics", cv::Point(px(2.5), px(1.5)), cv::FONT_HERSHEY_SIMPLEX, 1.0, dark, 2, cv::LINE_AA);
  for (double u = 2.0; u < 8; u += 1.5) cv::line(c, {px(u), px(0.25)}, {px(u), px(2.0)}, dark, 2);
  // Rows above 2 m are the roof: ribs and vents.
  for (double u = 0.3; u < 8; u += 0.4) cv::rectangle(c, box(u, 2.1, u + 0.1, 7.9), cv::Scalar::all(0.6), cv::FILLED);
  return to_bgr8(wrap_blur(c, 0.6));
}

// Coverage of a paint band of half width `half` at distance `distance`, filtered over the pixel footprint.
double band(double distance, double half, double footprint) {
  return std::clamp((half - distance) / std::max(footprint, 1e-4) + 0.5, 0.0, 1.0);
}

// Lane and crossing paint on a road running along x at offset `across` from its centre line.
double road_paint(double along, double across, double to_crossing, double footprint) {
  if (to_crossing < kRoadHalfWidth) return 0.0;  // inside the intersection
  if (to_crossing < kRoadHalfWidth + 3.0) {
    const double phase = across - std::floor(across);
    return std::abs(across) < kRoadHalfWidth - 0.3 ? band(std::abs(phase - 0.25), 0.25, footprint) : 0.0;
  }
  const double dash = along / 6.0 - std::floor(along / 6.0) < 0.5 ? 1.0 : 0.0;
  return std::max(dash * band(std::abs(across), 0.08, footprint),
                  band(std::abs(std::abs(across) - kLaneLine), 0.06, footprint));
}

struct CarPose {
  Eigen::Vector3d position;  // on the road, centre of the footprint
  Eigen::Vector3d heading;   // unit, horizontal
};

// Local x along `heading`, z up.
Eigen::Matrix3d upright_frame(const Eigen::Vector3d& heading) {
  Eigen::Matrix3d R;
  R.col(0) = heading;
  R.col(2) = Eigen::Vector3d::UnitZ();
  R.col(1) = R.col(2).cross(R.col(0));
  return R;
}

// Parked cars are plain boxes (part of the static world the SLAM tests know); moving ones get detailed
// paint and glass, and wheels with rims.
void add_car(const CarPose& pose, int instance, int paint, std::vector<Solid>& solids) {
  const bool moving = instance != kStaticInstance;
  const Eigen::Matrix3d R_local = upright_frame(pose.heading);
  Solid body;
  body.shape = Shape::Box;
  body.R_world_local = R_local;
  body.center = pose.position + Eigen::Vector3d(0, 0, 0.75);
  body.half = Eigen::Vector3d(2.15, 0.9, 0.4);
  body.instance = instance;
  body.material = (moving ? kMovingCar0 : kCarBody0) + paint;
  solids.push_back(body);
  Solid cabin = body;
  cabin.center = pose.position + Eigen::Vector3d(0, 0, 1.42) - 0.2 * pose.heading;
  cabin.half = Eigen::Vector3d(1.2, 0.8, 0.27);
  cabin.material = moving ? kMovingCabin : kCabin;
  solids.push_back(cabin);
  if (!moving) return;
  for (const double along : {-1.35, 1.35}) {
    for (const double side : {-1.0, 1.0}) {
      Solid wheel;
      wheel.shape = Shape::Cylinder;
      wheel.R_world_local = R_local * axis_rotation(Eigen::Vector3d::UnitX(), 0.5 * kPi);
      wheel.center = pose.position + R_local * Eigen::Vector3d(along, side * 0.82, 0.33);
      wheel.half = Eigen::Vector3d(0.33, 0.33, 0.1);
      wheel.instance = instance;
      wheel.material = kWheel;
      solids.push_back(wheel);
    }
  }
}

class DrivingModel;

class DrivingScene : public FrameScene {
 public:
  // t is the scene's time.
  DrivingScene(const DrivingModel& model, double t) : model_(model), time_(t) {}
  void trace_environment(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                         SurfaceHit& hit) const override {
    if (direction.z() >= -1e-9) return;
    const double t = -origin.z() / direction.z();
    if (t >= hit.t) return;
    const Eigen::Vector3d p = origin + t * direction;
    hit.t = t;
    hit.instance = kStaticInstance;
    hit.normal = Eigen::Vector3d::UnitZ();
    hit.uv = p.head<2>();
    hit.material = kGround;
  }
  cv::Vec3f shade(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, SurfaceHit& hit,
                  double footprint) const override;

 private:
  const DrivingModel& model_;
  double time_;
};

class DrivingModel : public SceneModel {
 public:
  explicit DrivingModel(const WorldOptions& options) : SceneModel("driving", options, 0.75) {
    seed_ = options.seed;
    std::mt19937 rng(static_cast<std::uint32_t>(options.seed * 2246822519u + 3));
    build_route(rng);
    // Slots: facades 0-2, asphalt 3, paving 4, lawn 5, parked cars 6, glass and poles 7, pedestrians 8,
    // moving cars 9-13, their glass 14, wheels 15, the van 16.
    PhotoTextures photos(options);
    for (int style = 0; style < 3; ++style) {
      facades_[static_cast<std::size_t>(style)] = MipTexture(photos.apply(facade_texture(style, rng), style), 12.0 / 1024);
    }
    asphalt_ = MipTexture(photos.apply(asphalt_texture(rng), 3), 4.0 / 1024);
    paving_ = MipTexture(photos.apply(paving_texture(rng), 4), 2.0 / 512);
    lawn_ = MipTexture(photos.apply(lawn_texture(rng), 5), 4.0 / 512);
    car_ = MipTexture(photos.apply(car_texture(rng), 6), 4.0 / 256);
    glass_ = MipTexture(photos.apply(glass_texture(rng), 7), 2.0 / 128);
    cloth_ = MipTexture(photos.apply(cloth_texture(rng), 8), 1.0 / 128);
    for (int paint = 0; paint < 5; ++paint) {
      const cv::Mat paintwork = moving_car_texture(kPaints[paint], static_cast<int>(options.seed) * 7 + 131 * paint, rng);
      moving_cars_[static_cast<std::size_t>(paint)] = MipTexture(photos.apply(paintwork, 9 + paint), 4.0 / 512);
    }
    moving_glass_ = MipTexture(photos.apply(moving_glass_texture(rng), 14), 2.0 / 256);
    wheel_ = MipTexture(photos.apply(wheel_texture(), 15), 0.8 / 128);
    van_ = MipTexture(photos.apply(van_texture(rng), 16), 8.0 / 1024);
    if (options.cloud_shadows > 0) {
      // Its own generator, so that the clouds leave every other texture of the seed as it was.
      std::mt19937 cloud_rng(static_cast<std::uint32_t>(options.seed * 2246822519u + 29));
      cv::Mat cover = tileable_fractal(kCloudSize, 4, 5, cloud_rng);
      for (float& c : cv::Mat_<float>(cover)) c = std::clamp((c - 0.45f) / 0.2f, 0.0f, 1.0f);
      cv::Mat bgr;
      cv::cvtColor(cover, bgr, cv::COLOR_GRAY2BGR);
      bgr.convertTo(bgr, CV_8UC3, 255.0);
      clouds_ = MipTexture(bgr, kCloudTile / kCloudSize);
    }
    materials_.resize(kMaterialCount);
    materials_[kGround] = {&asphalt_, {1, 1, 1}, 0, 1};
    static const cv::Vec3f kFacadeTints[3] = {{1.0f, 1.0f, 1.0f}, {0.95f, 1.0f, 1.05f}, {1.0f, 0.95f, 0.9f}};
    for (int style = 0; style < 3; ++style) materials_[kFacade0 + style] = {&facades_[static_cast<std::size_t>(style)], kFacadeTints[style], 0, 1};
    materials_[kPole] = {&glass_, {1.6f, 1.6f, 1.7f}, 0, 1};
    for (int paint = 0; paint < 5; ++paint) materials_[kCarBody0 + paint] = {&car_, kPaints[paint], 0, 1};
    materials_[kCabin] = {&glass_, {1, 1, 1}, 0, 1};
    materials_[kVan] = {&van_, {1, 1, 1}, 0, 1};
    static const cv::Vec3f kCloths[3] = {{0.6f, 0.3f, 0.2f}, {0.2f, 0.25f, 0.6f}, {0.3f, 0.55f, 0.35f}};
    for (int cloth = 0; cloth < 3; ++cloth) materials_[kCloth0 + cloth] = {&cloth_, kCloths[cloth], 0, 1};
    materials_[kSkin] = {&cloth_, {0.55f, 0.65f, 0.85f}, 0, 1};
    for (int paint = 0; paint < 5; ++paint) materials_[kMovingCar0 + paint] = {&moving_cars_[static_cast<std::size_t>(paint)], {1, 1, 1}, 0, 1};
    materials_[kMovingCabin] = {&moving_glass_, {1, 1, 1}, 0, 1};
    materials_[kWheel] = {&wheel_, {1, 1, 1}, 0, 1};
    moving_count_ = options.object_count == 0 ? 6 : options.object_count;
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    for (int k = 0; k < moving_count_; ++k) phases_.push_back(uniform(rng));
  }

  SE3d path_pose_at(double object_time) const override {
    const double t = camera_time(object_time);
    const double s = start_s_ + speed_ * t;
    const Eigen::Vector3d ground = route_.position(s);
    const Eigen::Vector3d ahead = route_.position(s + 5.0) - ground;
    const Eigen::Vector3d position = ground + Eigen::Vector3d(0, 0, kCameraHeight + 0.02 * std::sin(2 * kPi * cycle_frequency(1.3) * t));
    Eigen::Matrix3d R = look_rotation(Eigen::Vector3d(ahead.x(), ahead.y(), 0.0), Eigen::Vector3d::UnitZ());
    R = R * axis_rotation(Eigen::Vector3d::UnitX(), -0.04 + 0.01 * std::sin(2 * kPi * cycle_frequency(0.7) * t));
    return SE3d(R, position);
  }

  std::unique_ptr<FrameScene> build_scene(double t, const SE3d& T_world_camera, double reach) const override {
    auto scene = std::make_unique<DrivingScene>(*this, t);
    const Eigen::Vector3d eye = T_world_camera.translation();
    const int i0 = static_cast<int>(std::floor((eye.x() - kCellRange) / kBlock));
    const int i1 = static_cast<int>(std::floor((eye.x() + kCellRange) / kBlock));
    const int j0 = static_cast<int>(std::floor((eye.y() - kCellRange) / kBlock));
    const int j1 = static_cast<int>(std::floor((eye.y() + kCellRange) / kBlock));
    for (int i = i0; i <= i1; ++i) {
      for (int j = j0; j <= j1; ++j) add_cell(i, j, scene->solids);
    }
    if (options().moving_objects) add_traffic(t, reach, scene->solids);
    return scene;
  }

  const std::vector<Material>& materials() const { return materials_; }
  const MipTexture& paving() const { return paving_; }
  const MipTexture& lawn() const { return lawn_; }
  // Share of the sunlight that clouds hold back at ground point (x, y) at time t (with cloud_shadows > 0).
  double cloud_shade(double x, double y, double t) const {
    const Eigen::Vector2d p = Eigen::Vector2d(x, y) - kWind * t;
    // A footprint of 1 m: the cover has no detail finer than a texel, and one level is cheaper than a blend.
    return options().cloud_shadows * clouds_.sample(p.x(), p.y(), kCloudTile / kCloudSize)[0];
  }

 private:
  // A random walk over the street grid (or one block round for a loop), with control points just before
  // and after every intersection so the spline runs straight along blocks and rounds the corners.
  void build_route(std::mt19937& rng) {
    const bool loop = options().path == CameraPath::Loop;
    const double duration = options().frames / options().fps;
    std::vector<Eigen::Vector2d> nodes{{0, 0}};
    Eigen::Vector2d heading(1, 0);
    if (loop) {
      nodes = {{0, 0}, {kBlock, 0}, {kBlock, kBlock}, {0, kBlock}};
    } else {
      std::uniform_real_distribution<double> uniform(0.0, 1.0);
      const int blocks = static_cast<int>(std::ceil((kCameraSpeed * duration + 80.0) / kBlock)) + 2;
      for (int k = 0; k < blocks; ++k) {
        nodes.push_back(nodes.back() + kBlock * heading);
        const double u = uniform(rng);
        if (k > 0 && u < 0.25) heading = Eigen::Vector2d(-heading.y(), heading.x());
        else if (k > 0 && u < 0.5) heading = Eigen::Vector2d(heading.y(), -heading.x());
      }
    }
    const auto lane = [](const Eigen::Vector2d& from, const Eigen::Vector2d& to) -> Eigen::Vector2d {
      const Eigen::Vector2d d = (to - from).normalized();
      return Eigen::Vector2d(d.y(), -d.x()) * kLaneOffset;  // right of the direction of travel
    };
    std::vector<Eigen::Vector3d> points;
    const std::size_t legs = loop ? nodes.size() : nodes.size() - 1;
    for (std::size_t k = 0; k < legs; ++k) {
      const Eigen::Vector2d& a = nodes[k];
      const Eigen::Vector2d& b = nodes[(k + 1) % nodes.size()];
      const Eigen::Vector2d d = (b - a).normalized();
      const Eigen::Vector2d offset = lane(a, b);
      for (const double f : {kCornerControl, kBlock / 2, kBlock - kCornerControl}) {
        const Eigen::Vector2d p = a + f * d + offset;
        points.emplace_back(p.x(), p.y(), 0.0);
      }
    }
    route_ = SplinePath(points, loop);
    start_s_ = loop ? 0.0 : 20.0;
    speed_ = loop ? route_.length() / duration : kCameraSpeed;
  }

  void add_cell(int i, int j, std::vector<Solid>& solids) const {
    const double x0 = i * kBlock + kRoadHalfWidth + kSidewalkWidth;
    const double y0 = j * kBlock + kRoadHalfWidth + kSidewalkWidth;
    const double side = kBlock - 2 * (kRoadHalfWidth + kSidewalkWidth);
    // Two or three buildings side by side along x, with alleys between them.
    const int count = 2 + (cell_uniform(seed_, i, j, 0) < 0.5 ? 1 : 0);
    const double gap = 2.5;
    const double width = (side - gap * (count - 1)) / count;
    for (int b = 0; b < count; ++b) {
      Solid building;
      building.shape = Shape::Box;
      const double height = 9.0 + 24.0 * cell_uniform(seed_, i, j, 1 + b);
      building.center = Eigen::Vector3d(x0 + b * (width + gap) + width / 2, y0 + side / 2, height / 2);
      building.half = Eigen::Vector3d(width / 2, side / 2, height / 2);
      building.material = kFacade0 + static_cast<int>(3 * cell_uniform(seed_, i, j, 10 + b));
      solids.push_back(building);
    }
    // Poles at the four corners of the block, on the sidewalk.
    for (int corner = 0; corner < 4; ++corner) {
      Solid pole;
      pole.shape = Shape::Cylinder;
      const double margin = kRoadHalfWidth + 0.6;
      pole.center = Eigen::Vector3d(i * kBlock + (corner & 1 ? kBlock - margin : margin),
                                    j * kBlock + (corner & 2 ? kBlock - margin : margin), 3.5);
      pole.half = Eigen::Vector3d(0.12, 0.12, 3.5);
      pole.material = kPole;
      solids.push_back(pole);
    }
    // Parked cars in the parking lanes along the block's four sides.
    for (int edge = 0; edge < 4; ++edge) {
      for (int slot = 0; slot < 3; ++slot) {
        if (cell_uniform(seed_, i, j, 20 + edge * 3 + slot) < 0.45) continue;
        const double along = 14.0 + slot * 10.0;
        CarPose pose;
        const bool along_x = edge < 2;
        const double lateral = edge % 2 == 0 ? kParkingOffset : kBlock - kParkingOffset;
        pose.position = along_x ? Eigen::Vector3d(i * kBlock + along, j * kBlock + lateral, 0.0)
                                : Eigen::Vector3d(i * kBlock + lateral, j * kBlock + along, 0.0);
        pose.heading = along_x ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
        add_car(pose, kStaticInstance, static_cast<int>(5 * cell_uniform(seed_, i, j, 40 + edge * 3 + slot)), solids);
      }
    }
  }

  // Whether the route turns at the intersection `node`, on its pass nearest to the camera at s_camera: the
  // directions of travel a corner's length before and after the route's closest approach to the node.
  bool turns_at(const Eigen::Vector3d& node, double s_camera) const {
    double s_node = s_camera;
    double nearest = std::numeric_limits<double>::infinity();
    for (double s = s_camera - kBlock; s <= s_camera + kBlock; s += 0.5) {
      const double d = (route_.position(s) - node).head<2>().squaredNorm();
      if (d < nearest) {
        nearest = d;
        s_node = s;
      }
    }
    const Eigen::Vector3d before = route_.tangent(s_node - 1.5 * kCornerControl);
    const Eigen::Vector3d after = route_.tangent(s_node + 1.5 * kCornerControl);
    return before.head<2>().dot(after.head<2>()) < 0.5;
  }

  CarPose on_route(double s, double lateral) const {
    const Eigen::Vector3d p = route_.position(s);
    Eigen::Vector3d heading = route_.tangent(s);
    heading.z() = 0.0;
    heading.normalize();
    return {p + lateral * heading.cross(Eigen::Vector3d::UnitZ()), heading};
  }

  // Object 1 is the van ahead in the camera's lane, `reach` bringing it from 45 m to 3 m. Then in turn:
  // oncoming cars, pedestrians on the sidewalks, cars crossing ahead on the cross streets.
  void add_traffic(double t, double reach, std::vector<Solid>& solids) const {
    const double v = options().object_speed;
    const double s_camera = start_s_ + speed_ * camera_time(t);
    const double scale = options().object_size;
    {
      const double gap = 45.0 - 42.0 * reach;
      const CarPose pose = on_route(s_camera + gap + 2.5 * scale, 0.0);
      Solid van;
      van.shape = Shape::Box;
      van.R_world_local = upright_frame(pose.heading);
      van.center = pose.position + Eigen::Vector3d(0, 0, 0.3 + 1.0 * scale);
      van.half = scale * Eigen::Vector3d(2.5, 1.0, 1.0);
      van.instance = 1;
      van.material = kVan;
      solids.push_back(van);
    }
    for (int k = 1; k < moving_count_; ++k) {
      const double phase = phases_[static_cast<std::size_t>(k)];
      const int id = k + 1;
      switch (k % 3) {
        case 1: {  // oncoming, 10 m/s, from 90 m ahead to 10 m behind
          const double ahead = 90.0 - std::fmod(100.0 * phase + speed_ * camera_time(t) + 10.0 * v * t, 100.0);
          CarPose pose = on_route(s_camera + ahead, -2 * kLaneOffset);
          pose.heading = -pose.heading;
          add_car(pose, id, k % 5, solids);
          break;
        }
        case 2: {  // pedestrian walking against the traffic on the right sidewalk, 1.4 m/s
          const double ahead = 60.0 - std::fmod(65.0 * phase + speed_ * camera_time(t) + 1.4 * v * t, 65.0);
          CarPose pose = on_route(s_camera + ahead, kRoadHalfWidth + 0.5 * kSidewalkWidth - kLaneOffset);
          pose.heading = -pose.heading;
          add_pedestrian(pose, t * v + 10 * phase, id, k % 3, solids);
          break;
        }
        default: {  // crossing at the intersection nearest to 8 m ahead (it changes while behind us), 8 m/s
          const CarPose at = on_route(s_camera + 8.0, 0.0);
          const Eigen::Vector3d node(kBlock * std::round(at.position.x() / kBlock),
                                     kBlock * std::round(at.position.y() / kBlock), 0.0);
          // Where the route turns, both streets the car could cross on carry the camera (one before the
          // corner, one after), and the camera drove through it there; only a straight crossing has a
          // street of its own.
          if (turns_at(node, s_camera)) break;
          const Eigen::Vector3d across = std::abs(at.heading.x()) > std::abs(at.heading.y())
                                             ? Eigen::Vector3d(0, phase < 0.5 ? 1 : -1, 0)
                                             : Eigen::Vector3d(phase < 0.5 ? 1 : -1, 0, 0);
          const double u = std::fmod(80.0 * phase + 8.0 * v * t, 80.0) - 40.0;
          CarPose pose{node + u * across + kLaneOffset * across.cross(Eigen::Vector3d::UnitZ()), across};
          add_car(pose, id, (k + 2) % 5, solids);
          break;
        }
      }
    }
  }

  void add_pedestrian(const CarPose& pose, double walk, int id, int cloth, std::vector<Solid>& solids) const {
    const Eigen::Matrix3d R = upright_frame(pose.heading);
    Solid torso;
    torso.shape = Shape::Box;
    torso.R_world_local = R;
    torso.center = pose.position + Eigen::Vector3d(0, 0, 1.2);
    torso.half = Eigen::Vector3d(0.14, 0.23, 0.32);
    torso.instance = id;
    torso.material = kCloth0 + cloth;
    solids.push_back(torso);
    Solid head;
    head.shape = Shape::Ellipsoid;
    head.R_world_local = R;
    head.center = pose.position + Eigen::Vector3d(0, 0, 1.66);
    head.half = Eigen::Vector3d(0.11, 0.1, 0.13);
    head.instance = id;
    head.material = kSkin;
    solids.push_back(head);
    const double swing = 0.45 * std::sin(2 * kPi * 0.9 * walk);
    for (const double side : {-1.0, 1.0}) {
      Solid leg;
      leg.shape = Shape::Cylinder;
      leg.R_world_local = R * axis_rotation(Eigen::Vector3d::UnitY(), side * swing);
      const Eigen::Vector3d hip = pose.position + Eigen::Vector3d(0, 0, 0.88) + side * 0.11 * R.col(1);
      leg.center = hip - leg.R_world_local * Eigen::Vector3d(0, 0, 0.44);
      leg.half = Eigen::Vector3d(0.075, 0.075, 0.44);
      leg.instance = id;
      leg.material = kCloth0 + (cloth + 1) % 3;
      solids.push_back(leg);
    }
  }

  std::uint64_t seed_ = 1;
  SplinePath route_;
  double start_s_ = 0.0;
  double speed_ = kCameraSpeed;
  std::array<MipTexture, 3> facades_;
  MipTexture asphalt_, paving_, lawn_, car_, glass_, cloth_, moving_glass_, wheel_, van_;
  MipTexture clouds_;  // only with options().cloud_shadows
  std::array<MipTexture, 5> moving_cars_;
  std::vector<Material> materials_;
  int moving_count_ = 6;
  std::vector<double> phases_;
};

// Sun and sky light (no cast shadows; clouds' shadows with cloud_shadows) and a distance haze towards the
// horizon colour.
cv::Vec3f DrivingScene::shade(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, SurfaceHit& hit,
                              double footprint) const {
  const cv::Vec3f horizon(235.0f, 225.0f, 215.0f);
  const cv::Vec3f zenith(215.0f, 160.0f, 110.0f);
  const auto up = static_cast<float>(std::clamp(direction.z(), 0.0, 1.0));
  const cv::Vec3f sky = horizon + std::sqrt(up) * (zenith - horizon);
  if (hit.material < 0) return sky;
  cv::Vec3f albedo;
  if (hit.material == kGround) {
    const double x = hit.uv.x();
    const double y = hit.uv.y();
    const double ax = x - kBlock * std::round(x / kBlock);
    const double ay = y - kBlock * std::round(y / kBlock);
    const double dx = std::abs(ax);
    const double dy = std::abs(ay);
    if (dx < kRoadHalfWidth || dy < kRoadHalfWidth) {
      albedo = model_.materials()[kGround].texture->sample(x, y, footprint);
      const double paint = dy < kRoadHalfWidth ? road_paint(x, ay, dx, footprint) : road_paint(y, ax, dy, footprint);
      albedo += static_cast<float>(paint) * (cv::Vec3f(0.9f, 0.9f, 0.9f) - albedo);
    } else if (dx < kRoadHalfWidth + kSidewalkWidth || dy < kRoadHalfWidth + kSidewalkWidth) {
      albedo = model_.paving().sample(x, y, footprint);
    } else {
      albedo = model_.lawn().sample(x, y, footprint);
    }
  } else {
    const Material& material = model_.materials()[static_cast<std::size_t>(hit.material)];
    albedo = material.texture->sample(hit.uv.x(), hit.uv.y(), footprint);
    for (int k = 0; k < 3; ++k) albedo[k] *= material.tint[k];
  }
  const Eigen::Vector3d sun = Eigen::Vector3d(0.4, 0.3, kSunElevation).normalized();
  double sunlit = 0.6 * std::max(0.0, hit.normal.dot(sun));
  if (model_.options().cloud_shadows > 0) {
    const Eigen::Vector3d p = origin + hit.t * direction;
    sunlit *= 1.0 - model_.cloud_shade(p.x(), p.y(), time_);
  }
  const auto light = static_cast<float>(0.5 + sunlit);
  const auto haze = static_cast<float>(1.0 - std::exp(-hit.t / 350.0));
  const cv::Vec3f lit = albedo * (255.0f * light);
  return lit + haze * (horizon - lit);
}

}  // namespace

std::shared_ptr<const SceneModel> make_driving_model(const WorldOptions& options) {
  return std::make_shared<DrivingModel>(options);
}

}  // namespace maskslam::detail
