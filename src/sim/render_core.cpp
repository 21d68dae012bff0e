#include "render_core.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "../parallel_for.hpp"

namespace maskslam::detail {

namespace {

constexpr double kHitEpsilon = 1e-9;
constexpr int kTileSize = 16;
constexpr int kSamplesPerSegment = 32;
// Rotated-grid offsets: four samples whose x and y projections are all distinct.
constexpr double kSubsamples[4][2] = {{-0.125, -0.375}, {0.375, -0.125}, {0.125, 0.375}, {-0.375, 0.125}};

bool is_power_of_two(int n) { return n > 0 && (n & (n - 1)) == 0; }

cv::Vec3f bilinear(const cv::Mat& level, double x, double y) {
  const double fx = std::floor(x);
  const double fy = std::floor(y);
  const auto ax = static_cast<float>(x - fx);
  const auto ay = static_cast<float>(y - fy);
  const int mask_x = level.cols - 1;
  const int mask_y = level.rows - 1;
  const auto x0 = static_cast<std::int64_t>(fx);
  const auto y0 = static_cast<std::int64_t>(fy);
  const int c0 = static_cast<int>(x0 & mask_x);
  const int c1 = static_cast<int>((x0 + 1) & mask_x);
  const auto* row0 = level.ptr<cv::Vec3b>(static_cast<int>(y0 & mask_y));
  const auto* row1 = level.ptr<cv::Vec3b>(static_cast<int>((y0 + 1) & mask_y));
  cv::Vec3f out;
  for (int k = 0; k < 3; ++k) {
    const float top = row0[c0][k] + ax * (row0[c1][k] - row0[c0][k]);
    const float bottom = row1[c0][k] + ax * (row1[c1][k] - row1[c0][k]);
    out[k] = top + ay * (bottom - top);
  }
  return out;
}

// log2 to within 0.005: the exponent, plus a quadratic in the mantissa. Enough to pick and blend mip levels.
double approximate_log2(double x) {
  int exponent = 0;
  const double m = 2.0 * std::frexp(x, &exponent) - 1.0;  // mantissa - 1, in [0, 1)
  return exponent - 1 + m * (1.3465 - 0.3465 * m);
}

}  // namespace

bool moving_instance(int instance) { return instance > 0; }

MipTexture::MipTexture(const cv::Mat& bgr, double metres_per_texel) : texels_per_metre_(1.0 / metres_per_texel) {
  CV_Assert(bgr.type() == CV_8UC3 && is_power_of_two(bgr.cols) && is_power_of_two(bgr.rows));
  levels_.push_back(bgr.clone());
  while (levels_.back().cols > 4 && levels_.back().rows > 4) {
    cv::Mat half;
    cv::resize(levels_.back(), half, cv::Size(levels_.back().cols / 2, levels_.back().rows / 2), 0, 0,
               cv::INTER_AREA);
    levels_.push_back(half);
  }
}

cv::Vec3f MipTexture::sample(double u, double v, double footprint) const {
  const double level = std::clamp(approximate_log2(std::max(footprint * texels_per_metre_, 1e-6)), 0.0,
                                  static_cast<double>(levels_.size() - 1));
  const int l0 = static_cast<int>(level);
  const auto blend = static_cast<float>(level - l0);
  const auto at = [&](int l) {
    const double scale = texels_per_metre_ / static_cast<double>(1 << l);
    return bilinear(levels_[l], u * scale - 0.5, v * scale - 0.5);
  };
  cv::Vec3f colour = at(l0);
  if (blend > 0.0f && l0 + 1 < static_cast<int>(levels_.size())) colour += blend * (at(l0 + 1) - colour);
  return colour * (1.0f / 255.0f);
}

cv::Mat tileable_noise(int size, int cells, std::mt19937& rng) {
  CV_Assert(size % cells == 0);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  cv::Mat grid(cells, cells, CV_32F);
  for (int y = 0; y < cells; ++y) {
    for (int x = 0; x < cells; ++x) grid.at<float>(y, x) = uniform(rng);
  }
  constexpr int kPad = 2;
  cv::Mat padded;
  cv::copyMakeBorder(grid, padded, kPad, kPad, kPad, kPad, cv::BORDER_WRAP);
  const int scale = size / cells;
  cv::Mat up;
  cv::resize(padded, up, cv::Size(padded.cols * scale, padded.rows * scale), 0, 0, cv::INTER_CUBIC);
  // A view, not a copy: the textures' octaves are up to 2048x2048 floats, and copying each was a quarter of a
  // world's construction (most of it page faults under ASan).
  return up(cv::Rect(kPad * scale, kPad * scale, size, size));
}

cv::Mat tileable_fractal(int size, int base_cells, int octaves, std::mt19937& rng) {
  cv::Mat sum = cv::Mat::zeros(size, size, CV_32F);
  float weight = 1.0f;
  int cells = base_cells;
  for (int octave = 0; octave < octaves && cells <= size; ++octave) {
    sum += weight * tileable_noise(size, cells, rng);
    weight *= 0.5f;
    cells *= 2;
  }
  cv::normalize(sum, sum, 0.0, 1.0, cv::NORM_MINMAX);
  return sum;
}

cv::Mat wrap_blur(const cv::Mat& image, double sigma) {
  const int pad = static_cast<int>(std::ceil(3.0 * sigma)) + 1;
  cv::Mat padded;
  cv::copyMakeBorder(image, padded, pad, pad, pad, pad, cv::BORDER_WRAP);
  cv::GaussianBlur(padded, padded, cv::Size(), sigma);
  return padded(cv::Rect(pad, pad, image.cols, image.rows));  // a view, as tileable_noise's
}

void intersect_solid(const Solid& solid, const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                     SurfaceHit& hit) {
  const Eigen::Vector3d o = solid.R_world_local.transpose() * (origin - solid.center);
  const Eigen::Vector3d d = solid.R_world_local.transpose() * direction;
  const Eigen::Vector3d& h = solid.half;
  double t = kInfinity;
  Eigen::Vector3d n_local = Eigen::Vector3d::UnitZ();
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  switch (solid.shape) {
    case Shape::Box: {
      double t_near = -kInfinity;
      double t_far = kInfinity;
      int axis = -1;
      for (int i = 0; i < 3; ++i) {
        if (std::abs(d[i]) < 1e-15) {
          if (std::abs(o[i]) > h[i]) return;
          continue;
        }
        double t0 = (-h[i] - o[i]) / d[i];
        double t1 = (h[i] - o[i]) / d[i];
        if (t0 > t1) std::swap(t0, t1);
        if (t0 > t_near) {
          t_near = t0;
          axis = i;
        }
        t_far = std::min(t_far, t1);
      }
      if (axis < 0 || t_near > t_far || t_near <= kHitEpsilon) return;
      t = t_near;
      n_local = Eigen::Vector3d::Zero();
      n_local[axis] = d[axis] > 0 ? -1.0 : 1.0;
      const Eigen::Vector3d p = o + t * d + h;
      uv = axis == 0 ? Eigen::Vector2d(p.y(), p.z()) : axis == 1 ? Eigen::Vector2d(p.x(), p.z()) : p.head<2>();
      break;
    }
    case Shape::Ellipsoid: {
      const Eigen::Vector3d os = o.cwiseQuotient(h);
      const Eigen::Vector3d ds = d.cwiseQuotient(h);
      const double a = ds.squaredNorm();
      const double b = os.dot(ds);
      const double disc = b * b - a * (os.squaredNorm() - 1.0);
      if (disc < 0) return;
      t = (-b - std::sqrt(disc)) / a;
      if (t <= kHitEpsilon) return;
      const Eigen::Vector3d p = o + t * d;
      n_local = p.cwiseQuotient(h.cwiseProduct(h)).normalized();
      uv = Eigen::Vector2d(fast_atan2(p.z(), p.y()) * 0.5 * (h.y() + h.z()), p.x());
      break;
    }
    case Shape::Cylinder: {
      const double r = h.x();
      const double a = d.x() * d.x() + d.y() * d.y();
      if (a > 1e-18) {
        const double b = o.x() * d.x() + o.y() * d.y();
        const double disc = b * b - a * (o.x() * o.x() + o.y() * o.y() - r * r);
        if (disc >= 0) {
          const double ts = (-b - std::sqrt(disc)) / a;
          const double z = o.z() + ts * d.z();
          if (ts > kHitEpsilon && std::abs(z) <= h.z()) {
            t = ts;
            const Eigen::Vector3d p = o + t * d;
            n_local = Eigen::Vector3d(p.x() / r, p.y() / r, 0.0);
            uv = Eigen::Vector2d(fast_atan2(p.y(), p.x()) * r, p.z() + h.z());
          }
        }
      }
      if (std::abs(d.z()) > 1e-15) {
        const double z_cap = d.z() > 0 ? -h.z() : h.z();
        const double tc = (z_cap - o.z()) / d.z();
        if (tc > kHitEpsilon && tc < t) {
          const Eigen::Vector3d p = o + tc * d;
          if (p.x() * p.x() + p.y() * p.y() <= r * r) {
            t = tc;
            n_local = Eigen::Vector3d(0.0, 0.0, z_cap > 0 ? 1.0 : -1.0);
            uv = p.head<2>();
          }
        }
      }
      if (!std::isfinite(t)) return;
      break;
    }
  }
  if (t >= hit.t) return;
  hit.t = t;
  hit.instance = solid.instance;
  hit.normal = solid.R_world_local * n_local;
  if (hit.normal.dot(direction) > 0) hit.normal = -hit.normal;
  hit.uv = uv;
  hit.material = solid.material;
  hit.extra = 0.0f;
}

namespace {

struct Sample {
  cv::Vec3f colour;
  float depth = 0.0f;
  int instance = kNoSurfaceInstance;
  double environment = 0.0;  // ray distance to the environment, 0 if it was not hit
};

// Solids listed per 16x16 tile (compressed rows), so a ray tests only what can project onto its pixel.
class TileBins {
 public:
  // Each tile lists its solids nearest first, so a ray stops testing once the next solid's bounding sphere
  // lies beyond its current hit.
  TileBins(const std::vector<Solid>& solids, const PinholeCamera& camera, const SE3d& T_camera_world)
      : tiles_x_((camera.width + kTileSize - 1) / kTileSize), tiles_y_((camera.height + kTileSize - 1) / kTileSize) {
    const Eigen::Vector3d eye = T_camera_world.inverse().translation();
    near_.resize(solids.size());
    std::vector<int> order(solids.size());
    for (std::size_t i = 0; i < solids.size(); ++i) {
      near_[i] = std::max(0.0, (solids[i].center - eye).norm() - solids[i].half.norm());
      order[i] = static_cast<int>(i);
    }
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return near_[static_cast<std::size_t>(a)] < near_[static_cast<std::size_t>(b)];
    });
    std::vector<cv::Rect> rects(solids.size());
    std::vector<int> counts(static_cast<std::size_t>(tiles_x_ * tiles_y_) + 1, 0);
    for (const int i : order) {
      rects[static_cast<std::size_t>(i)] = tile_rect(solids[static_cast<std::size_t>(i)], camera, T_camera_world);
      const cv::Rect& r = rects[static_cast<std::size_t>(i)];
      for (int ty = r.y; ty < r.y + r.height; ++ty) {
        for (int tx = r.x; tx < r.x + r.width; ++tx) ++counts[ty * tiles_x_ + tx + 1];
      }
    }
    for (std::size_t k = 1; k < counts.size(); ++k) counts[k] += counts[k - 1];
    offsets_ = counts;
    indices_.resize(static_cast<std::size_t>(counts.back()));
    std::vector<int> cursor(counts.begin(), counts.end() - 1);
    for (const int i : order) {
      const cv::Rect& r = rects[static_cast<std::size_t>(i)];
      for (int ty = r.y; ty < r.y + r.height; ++ty) {
        for (int tx = r.x; tx < r.x + r.width; ++tx) indices_[static_cast<std::size_t>(cursor[ty * tiles_x_ + tx]++)] = i;
      }
    }
  }

  // Lower bound on the distance from the eye to solid i.
  double near(int i) const { return near_[static_cast<std::size_t>(i)]; }

  // Indices of the solids that may cover pixel (x, y) or a subsample within half a pixel of it.
  std::pair<const int*, const int*> at(int x, int y) const {
    const int tile = (y / kTileSize) * tiles_x_ + x / kTileSize;
    return {indices_.data() + offsets_[tile], indices_.data() + offsets_[tile + 1]};
  }

 private:
  cv::Rect tile_rect(const Solid& solid, const PinholeCamera& camera, const SE3d& T_camera_world) const {
    constexpr double kNear = 1e-4;
    double u_min = kInfinity, u_max = -kInfinity, v_min = kInfinity, v_max = -kInfinity;
    int in_front = 0;
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d local((corner & 1 ? 1 : -1) * solid.half.x(), (corner & 2 ? 1 : -1) * solid.half.y(),
                                  (corner & 4 ? 1 : -1) * solid.half.z());
      const Eigen::Vector3d p = T_camera_world * (solid.center + solid.R_world_local * local);
      if (p.z() <= kNear) continue;
      ++in_front;
      const double u = camera.fx * p.x() / p.z() + camera.cx;
      const double v = camera.fy * p.y() / p.z() + camera.cy;
      u_min = std::min(u_min, u);
      u_max = std::max(u_max, u);
      v_min = std::min(v_min, v);
      v_max = std::max(v_max, v);
    }
    if (in_front == 0) return {};
    if (in_front < 8) {
      u_min = v_min = -kInfinity;
      u_max = v_max = kInfinity;
    }
    const auto clamp_tile = [](double pixel, int tiles) {
      return std::clamp(static_cast<int>(std::floor(pixel / kTileSize)), 0, tiles - 1);
    };
    const double limit_u = camera.width - 0.5;
    const double limit_v = camera.height - 0.5;
    if (u_max < -1.0 || v_max < -1.0 || u_min > limit_u + 1.0 || v_min > limit_v + 1.0) return {};
    const int tx0 = clamp_tile(std::max(u_min - 1.0, 0.0), tiles_x_);
    const int tx1 = clamp_tile(std::min(u_max + 1.0, limit_u), tiles_x_);
    const int ty0 = clamp_tile(std::max(v_min - 1.0, 0.0), tiles_y_);
    const int ty1 = clamp_tile(std::min(v_max + 1.0, limit_v), tiles_y_);
    return {tx0, ty0, tx1 - tx0 + 1, ty1 - ty0 + 1};
  }

  int tiles_x_;
  int tiles_y_;
  std::vector<double> near_;
  std::vector<int> offsets_;
  std::vector<int> indices_;
};

class Tracer {
 public:
  Tracer(const FrameScene& scene, const PinholeCamera& camera, const SE3d& T_world_camera,
         const RenderOptions& settings)
      : scene_(scene),
        camera_(camera),
        R_world_camera_(T_world_camera.rotation()),
        origin_(T_world_camera.translation()),
        settings_(settings),
        bins_(scene.solids, camera, T_world_camera.inverse()),
        inv_half_diagonal_sq_(settings.vignetting_half_diagonal > 0
                                  ? 1.0 / (settings.vignetting_half_diagonal * settings.vignetting_half_diagonal)
                                  : 4.0 / (static_cast<double>(camera.width) * camera.width +
                                           static_cast<double>(camera.height) * camera.height)) {}

  // The pixel (px, py) decides the solids tested; (x, y) is the sample position; `hint` is a nearby ray's
  // environment distance (0: none).
  Sample trace(int px, int py, double x, double y, double hint) const {
    const Eigen::Vector3d ray_camera((x - camera_.cx) / camera_.fx, (y - camera_.cy) / camera_.fy, 1.0);
    const double inv_norm = 1.0 / ray_camera.norm();
    const Eigen::Vector3d direction = R_world_camera_ * (ray_camera * inv_norm);
    SurfaceHit hit;
    if (settings_.environment != nullptr) {
      const double cached = settings_.environment->at<double>(py, px);
      if (cached > 0) {
        hit.t = cached;
        hit.instance = kStaticInstance;
      }
    } else {
      hit.hint = hint;
      scene_.trace_environment(origin_, direction, hit);
    }
    const double environment = std::isfinite(hit.t) ? hit.t : 0.0;
    const auto [begin, end] = bins_.at(px, py);
    for (const int* i = begin; i != end && bins_.near(*i) < hit.t; ++i) {
      intersect_solid(scene_.solids[static_cast<std::size_t>(*i)], origin_, direction, hit);
    }
    Sample sample;
    if (settings_.shade) {
      const double cos_incidence = std::isfinite(hit.t) ? std::max(std::abs(hit.normal.dot(direction)), 0.25) : 1.0;
      const double footprint = std::isfinite(hit.t) ? hit.t * inv_norm / (camera_.fx * cos_incidence) : 0.0;
      sample.colour = scene_.shade(origin_, direction, hit, footprint);
      if (settings_.vignetting) {
        const double dx = x - camera_.cx;
        const double dy = y - camera_.cy;
        sample.colour *= static_cast<float>(1.0 - 0.3 * (dx * dx + dy * dy) * inv_half_diagonal_sq_);
      }
    }
    sample.instance = hit.instance;
    sample.depth = hit.instance >= kStaticInstance ? static_cast<float>(hit.t * inv_norm) : 0.0f;
    sample.environment = environment;
    return sample;
  }

 private:
  const FrameScene& scene_;
  const PinholeCamera& camera_;
  Eigen::Matrix3d R_world_camera_;
  Eigen::Vector3d origin_;
  const RenderOptions& settings_;
  TileBins bins_;
  double inv_half_diagonal_sq_;
};

bool needs_supersampling(const RenderBuffers& primary, int x, int y) {
  const int id = primary.instances.at<int>(y, x);
  const float depth = primary.depth.at<float>(y, x);
  const int neighbours[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
  for (const auto& n : neighbours) {
    if (n[0] < 0 || n[1] < 0 || n[0] >= primary.instances.cols || n[1] >= primary.instances.rows) continue;
    if (primary.instances.at<int>(n[1], n[0]) != id) return true;
    if (std::abs(primary.depth.at<float>(n[1], n[0]) - depth) > 0.04f * depth) return true;
  }
  return false;
}

}  // namespace

RenderBuffers render_scene(const FrameScene& scene, const PinholeCamera& camera, const SE3d& T_world_camera,
                           const RenderOptions& settings) {
  const Tracer tracer(scene, camera, T_world_camera, settings);
  CV_Assert(settings.environment == nullptr || (!settings.antialias && !settings.shade &&
                                                settings.environment->size() == cv::Size(camera.width, camera.height)));
  RenderBuffers primary{cv::Mat(camera.height, camera.width, CV_32FC3, cv::Scalar::all(0)),
                        cv::Mat(camera.height, camera.width, CV_32FC1), cv::Mat(camera.height, camera.width, CV_32SC1),
                        cv::Mat(camera.height, camera.width, CV_64FC1)};
  // Each row is traced left to right by one thread, so the hint a pixel gets from its left neighbour, and
  // with it the output, does not depend on the thread count.
  cv::Mat& environment = primary.environment;
  parallel_for(cv::Range(0, camera.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      auto* colour = primary.image.ptr<cv::Vec3f>(y);
      auto* depth = primary.depth.ptr<float>(y);
      auto* ids = primary.instances.ptr<int>(y);
      auto* reached = environment.ptr<double>(y);
      double hint = 0.0;
      for (int x = 0; x < camera.width; ++x) {
        const Sample s = tracer.trace(x, y, x, y, hint);
        colour[x] = s.colour;
        depth[x] = s.depth;
        ids[x] = s.instance;
        reached[x] = hint = s.environment;
      }
    }
  });
  if (!settings.antialias) return primary;

  // Supersampling reads the neighbours' first-pass ids and depths, so those are copied; each pixel's colour
  // is only read by itself and is updated in place.
  RenderBuffers out{primary.image, primary.depth.clone(), primary.instances.clone(), primary.environment};
  parallel_for(cv::Range(0, camera.height), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      for (int x = 0; x < camera.width; ++x) {
        if (!needs_supersampling(primary, x, y)) continue;
        cv::Vec3f sum = primary.image.at<cv::Vec3f>(y, x);
        const bool centre_trusted = !settings.untrusted(primary.instances.at<int>(y, x));
        bool adopted = false;
        for (const auto& offset : kSubsamples) {
          const Sample s = tracer.trace(x, y, x + offset[0], y + offset[1], environment.at<double>(y, x));
          sum += s.colour;
          if (centre_trusted && !adopted && settings.untrusted(s.instance)) {
            out.instances.at<int>(y, x) = s.instance;
            out.depth.at<float>(y, x) = s.depth;
            adopted = true;
          }
        }
        out.image.at<cv::Vec3f>(y, x) = sum * (1.0f / 5.0f);
      }
    }
  });
  return out;
}

SplinePath::SplinePath(std::vector<Eigen::Vector3d> points, bool closed) : points_(std::move(points)), closed_(closed) {
  CV_Assert(points_.size() >= (closed_ ? 3u : 2u));
  const int segments = static_cast<int>(closed_ ? points_.size() : points_.size() - 1);
  arc_.resize(static_cast<std::size_t>(segments * kSamplesPerSegment) + 1);
  arc_[0] = 0.0;
  Eigen::Vector3d previous = evaluate(0.0);
  for (std::size_t i = 1; i < arc_.size(); ++i) {
    const Eigen::Vector3d p = evaluate(static_cast<double>(i) / kSamplesPerSegment);
    arc_[i] = arc_[i - 1] + (p - previous).norm();
    previous = p;
  }
  length_ = arc_.back();
}

Eigen::Vector3d SplinePath::evaluate(double u) const {
  const int n = static_cast<int>(points_.size());
  const int segments = closed_ ? n : n - 1;
  const int i = std::clamp(static_cast<int>(std::floor(u)), 0, segments - 1);
  const double t = u - i;
  const auto point = [&](int k) -> Eigen::Vector3d {
    if (closed_) return points_[static_cast<std::size_t>(((k % n) + n) % n)];
    if (k < 0) return 2.0 * points_[0] - points_[1];
    if (k >= n) return 2.0 * points_[static_cast<std::size_t>(n - 1)] - points_[static_cast<std::size_t>(n - 2)];
    return points_[static_cast<std::size_t>(k)];
  };
  const Eigen::Vector3d p0 = point(i - 1), p1 = point(i), p2 = point(i + 1), p3 = point(i + 2);
  return 0.5 * (2.0 * p1 + (p2 - p0) * t + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t * t +
                (3.0 * p1 - p0 - 3.0 * p2 + p3) * t * t * t);
}

double SplinePath::parameter(double s) const {
  const auto it = std::upper_bound(arc_.begin(), arc_.end(), s);
  const auto i = static_cast<std::size_t>(std::clamp<std::ptrdiff_t>(it - arc_.begin() - 1, 0,
                                                                      static_cast<std::ptrdiff_t>(arc_.size()) - 2));
  const double span = arc_[i + 1] - arc_[i];
  const double fraction = span > 0 ? (s - arc_[i]) / span : 0.0;
  return (static_cast<double>(i) + fraction) / kSamplesPerSegment;
}

Eigen::Vector3d SplinePath::position(double s) const {
  if (closed_) return evaluate(parameter(s - length_ * std::floor(s / length_)));
  if (s < 0) return evaluate(0.0) + s * tangent(0.0);
  if (s > length_) return evaluate(parameter(length_)) + (s - length_) * tangent(length_);
  return evaluate(parameter(s));
}

Eigen::Vector3d SplinePath::tangent(double s) const {
  const double h = 1e-4 * length_;
  if (closed_) return (position(s + h) - position(s - h)).normalized();
  const double a = std::clamp(s - h, 0.0, length_);
  const double b = std::clamp(s + h, 0.0, length_);
  return (evaluate(parameter(b)) - evaluate(parameter(a))).normalized();
}

Eigen::Matrix3d look_rotation(const Eigen::Vector3d& forward, const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = forward.normalized();
  const Eigen::Vector3d y = -(up - up.dot(z) * z).normalized();
  Eigen::Matrix3d R;
  R.col(0) = y.cross(z);
  R.col(1) = y;
  R.col(2) = z;
  return R;
}

Eigen::Matrix3d axis_rotation(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

SceneModel::SceneModel(std::string name, const WorldOptions& options, double focal_ratio)
    : name_(std::move(name)), options_(options) {
  camera_.fx = camera_.fy = focal_ratio * options.width;
  camera_.cx = (options.width - 1) / 2.0;
  camera_.cy = (options.height - 1) / 2.0;
  camera_.width = options.width;
  camera_.height = options.height;
}

double SceneModel::cycle_frequency(double hertz) const {
  if (options_.path != CameraPath::Loop) return hertz;
  const double duration = options_.frames / options_.fps;
  return std::max(1.0, std::round(hertz * duration)) / duration;
}

UntrustedPredicate SceneModel::untrusted() const { return moving_instance; }

void SceneModel::decorate(int, const SE3d&, cv::Mat&, cv::Mat&) const {}

}  // namespace maskslam::detail
