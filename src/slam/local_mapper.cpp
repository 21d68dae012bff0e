#include "maskslam/slam/local_mapper.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "map_bundle.hpp"
#include "maskslam/geometry/triangulation.hpp"
#include "point_fusion.hpp"
#include "projection.hpp"

namespace maskslam {
namespace {

constexpr double kChi2OneDof95 = 3.841;

Eigen::Vector2d normalized_of(const PinholeCamera& camera, const Eigen::Vector2d& undistorted_pixel) {
  return {(undistorted_pixel.x() - camera.cx) / camera.fx, (undistorted_pixel.y() - camera.cy) / camera.fy};
}

}  // namespace

LocalMapper::LocalMapper(Map& map, const PinholeCamera& camera, const MapperOptions& options, BackendRef backend)
    : map_(map), camera_(camera), options_(options), backend_(backend) {}

KeyFrameId LocalMapper::insert_keyframe(const Frame& frame) {
  const KeyFrameId id = map_.add_keyframe(make_keyframe(frame));
  for (MapPointId point : map_.keyframe(id).map_points) {
    if (point == kNoMapPoint || !map_.has_point(point)) continue;
    map_.update_normal_and_depth(point);
    map_.update_descriptor(point);
  }
  map_.update_covisibility(id);
  return id;
}

void LocalMapper::map_keyframe(KeyFrameId keyframe) {
  add_new_points(keyframe);
  refine_around(keyframe);
}

void LocalMapper::add_new_points(KeyFrameId keyframe) {
  std::lock_guard lock(map_.mutex());
  if (!map_.has_keyframe(keyframe)) return;
  cull_recent_points(keyframe);
  triangulate_new_points(keyframe);
  fuse_duplicates(keyframe);
}

void LocalMapper::refine_around(KeyFrameId keyframe, const std::stop_token& stop) {
  local_bundle_adjustment(keyframe, stop);
  std::lock_guard lock(map_.mutex());
  if (map_.has_keyframe(keyframe)) cull_redundant_keyframes(keyframe);
}

void LocalMapper::cull_recent_points(KeyFrameId current) {
  std::vector<MapPointId> still_recent;
  for (MapPointId id : recent_points_) {
    if (!map_.has_point(id)) continue;
    const MapPoint& point = map_.point(id);
    const KeyFrameId age = current - point.first_keyframe;
    if (point.found_ratio() < options_.min_found_ratio || (age >= 2 && point.observations.size() <= 2)) {
      map_.erase_map_point(id);
      ++culled_points_;
    } else if (age < 3) {
      still_recent.push_back(id);
    }
  }
  recent_points_ = std::move(still_recent);
}

void LocalMapper::triangulate_new_points(KeyFrameId current) {
  const double scale_factor = map_.scale_factor();
  const double focal = 0.5 * (camera_.fx + camera_.fy);
  const double ratio_factor = 1.5 * scale_factor;
  for (KeyFrameId neighbour_id : map_.best_covisible(current, std::size_t(options_.triangulation_neighbours))) {
    const KeyFrame& kf1 = map_.keyframe(current);
    const KeyFrame& kf2 = map_.keyframe(neighbour_id);
    const Eigen::Vector3d c1 = kf1.camera_centre_world();
    const Eigen::Vector3d c2 = kf2.camera_centre_world();
    const double depth2 = map_.median_depth(neighbour_id);
    if (!(depth2 > 0) || (c2 - c1).norm() / depth2 < options_.min_baseline_depth_ratio) continue;

    // Essential matrix of the pair in normalized coordinates: x2^T E x1 = 0.
    const SE3d T_21 = kf2.T_camera_world * kf1.T_camera_world.inverse();
    const Eigen::Matrix3d E = hat(T_21.translation()) * T_21.rotation();
    const Eigen::Vector3d epipole = kf2.T_camera_world * c1;

    // kf2's unassociated keypoints with what the epipolar test needs of them, computed once per pair rather
    // than once per keypoint of kf1. A keypoint next to the epipole has no depth information: ORB-SLAM never
    // triangulates one for a monocular map.
    struct Free {
      int index;
      Eigen::Vector2d x2;
      double sigma;
    };
    std::vector<Free> free2;
    for (std::size_t j = 0; j < kf2.keypoints.size(); ++j) {
      if (kf2.map_points[j] != kNoMapPoint && map_.has_point(kf2.map_points[j])) continue;
      const Free free{int(j), normalized_of(camera_, kf2.undistorted[j]),
                      std::pow(scale_factor, kf2.keypoints[j].octave)};
      if (epipole.z() > 0 && (free.x2 - epipole.hnormalized()).norm() * focal < 10.0 * free.sigma) continue;
      free2.push_back(free);
    }
    // The geometric checks run on every candidate that would improve the match, not only on the final one:
    // under forward motion a repeated texture offers matches on the epipolar line behind the camera, and
    // those must not displace the true match.
    const auto reconstruct = [&](std::size_t i, std::size_t j) -> std::optional<Eigen::Vector3d> {
      const int octave1 = kf1.keypoints[i].octave;
      const int octave2 = kf2.keypoints[j].octave;
      const double sigma = std::pow(scale_factor, std::max(octave1, octave2)) / focal;
      TriangulationChecks checks;
      checks.max_reprojection_error_sq = kChi2TwoDof95 * sigma * sigma;
      checks.max_parallax_cosine = options_.max_parallax_cosine;
      const std::optional<Eigen::Vector3d> p_world =
          triangulate_checked(kf1.T_camera_world, normalized_of(camera_, kf1.undistorted[i]), kf2.T_camera_world,
                              normalized_of(camera_, kf2.undistorted[j]), checks);
      if (!p_world) return std::nullopt;
      // The distance ratio must agree with the octave ratio, else the match is between different scales.
      const double ratio_distance = (*p_world - c2).norm() / (*p_world - c1).norm();
      const double ratio_octave = std::pow(scale_factor, octave1 - octave2);
      if (ratio_distance * ratio_factor < ratio_octave || ratio_distance > ratio_octave * ratio_factor) {
        return std::nullopt;
      }
      return p_world;
    };
    struct Match {
      int keypoint1 = -1;
      int distance = std::numeric_limits<int>::max();
      Eigen::Vector3d p_world;
    };
    std::vector<Match> best_for2(kf2.keypoints.size());
    std::vector<std::pair<int, int>> candidates;  // (distance, keypoint of kf2)
    for (std::size_t i = 0; i < kf1.keypoints.size(); ++i) {
      if (kf1.map_points[i] != kNoMapPoint && map_.has_point(kf1.map_points[i])) continue;
      const Eigen::Vector2d x1 = normalized_of(camera_, kf1.undistorted[i]);
      const Eigen::Vector3d line = E * x1.homogeneous();
      const double line_norm = line.head<2>().norm();
      if (!(line_norm > 0)) continue;
      const std::uint8_t* d1 = kf1.descriptors.ptr<std::uint8_t>(int(i));
      // Candidates in order of descriptor distance; the nearest that the geometry accepts wins.
      candidates.clear();
      for (const Free& free : free2) {
        const int distance = hamming_distance(d1, kf2.descriptors.ptr<std::uint8_t>(free.index));
        if (distance > detail::kStrictDistance) continue;
        const double epipolar_pixels = std::abs(line.dot(free.x2.homogeneous())) / line_norm * focal;
        if (epipolar_pixels * epipolar_pixels > kChi2OneDof95 * free.sigma * free.sigma) continue;
        candidates.emplace_back(distance, free.index);
      }
      std::stable_sort(candidates.begin(), candidates.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      int best_j = -1;
      int best_distance = 0;
      Eigen::Vector3d best_point;
      for (const auto& [distance, j] : candidates) {
        if (const std::optional<Eigen::Vector3d> p_world = reconstruct(i, std::size_t(j))) {
          best_j = j;
          best_distance = distance;
          best_point = *p_world;
          break;
        }
      }
      if (best_j < 0) continue;
      Match& slot = best_for2[std::size_t(best_j)];
      if (best_distance < slot.distance) slot = {int(i), best_distance, best_point};
    }

    for (std::size_t j = 0; j < best_for2.size(); ++j) {
      const Match& match = best_for2[j];
      if (match.keypoint1 < 0) continue;
      const MapPointId point = map_.add_map_point(match.p_world, current);
      map_.add_observation(point, current, match.keypoint1);
      map_.add_observation(point, neighbour_id, int(j));
      map_.update_descriptor(point);
      map_.update_normal_and_depth(point);
      recent_points_.push_back(point);
    }
  }
}


void LocalMapper::fuse_duplicates(KeyFrameId current) {
  const std::vector<KeyFrameId> neighbours = map_.best_covisible(current, std::size_t(options_.fusion_neighbours));
  for (KeyFrameId neighbour : neighbours) {
    if (map_.has_keyframe(neighbour)) detail::fuse_into(map_, camera_, neighbour, detail::points_of(map_, current));
  }
  std::set<MapPointId> candidates;
  for (KeyFrameId neighbour : neighbours) {
    if (!map_.has_keyframe(neighbour)) continue;
    for (MapPointId point : detail::points_of(map_, neighbour)) candidates.insert(point);
  }
  detail::fuse_into(map_, camera_, current, std::vector<MapPointId>(candidates.begin(), candidates.end()));
  for (MapPointId point : detail::points_of(map_, current)) {
    map_.update_descriptor(point);
    map_.update_normal_and_depth(point);
  }
  map_.update_covisibility(current);
}

void LocalMapper::local_bundle_adjustment(KeyFrameId current, const std::stop_token& stop) {
  if (stop.stop_requested()) return;
  detail::MapBundle bundle;
  {
    std::lock_guard lock(map_.mutex());
    if (!map_.has_keyframe(current)) return;
    std::vector<KeyFrameId> window{current};
    for (KeyFrameId id : map_.best_covisible(current, std::size_t(std::max(0, options_.local_window - 1)))) {
      window.push_back(id);
    }
    // The oldest keyframe pins the gauge whenever it takes part.
    const KeyFrameId oldest = map_.keyframes().begin()->first;
    bundle = detail::build_bundle(map_, camera_, window, {oldest});
  }
  if (bundle.problem.observations.empty()) return;
  bundle.problem.stop = stop;
  const BundleSummary summary = backend_.optimize_local(bundle.problem);
  std::lock_guard lock(map_.mutex());
  detail::apply_bundle(map_, bundle, summary);
}

void LocalMapper::cull_redundant_keyframes(KeyFrameId current) {
  const KeyFrameId oldest = map_.keyframes().begin()->first;
  const std::vector<KeyFrameId> neighbours =
      map_.best_covisible(current, map_.keyframe(current).covisibility.size());
  for (KeyFrameId id : neighbours) {
    if (id == oldest || id == current || !map_.has_keyframe(id)) continue;
    const KeyFrame& kf = map_.keyframe(id);
    if (!kf.has_parent) continue;
    int points = 0;
    int redundant = 0;
    for (std::size_t i = 0; i < kf.map_points.size(); ++i) {
      const MapPointId point = kf.map_points[i];
      if (point == kNoMapPoint || !map_.has_point(point)) continue;
      ++points;
      const int octave = kf.keypoints[i].octave;
      int observers = 0;
      for (const auto& [other, index] : map_.point(point).observations) {
        if (other == id || !map_.has_keyframe(other)) continue;
        // Only observers at the same or a finer scale make this one redundant.
        if (map_.keyframe(other).keypoints[std::size_t(index)].octave <= octave + 1) ++observers;
        if (observers >= 3) break;
      }
      redundant += observers >= 3;
    }
    if (points > 0 && redundant > options_.redundant_keyframe_ratio * points) {
      if (on_cull_) on_cull_(kf, map_);
      map_.erase_keyframe(id);
      ++culled_keyframes_;
    }
  }
}

void LocalMapper::optimize_global() {
  std::lock_guard lock(map_.mutex());
  if (map_.keyframe_count() < 2) return;
  detail::MapBundle bundle = detail::build_global_bundle(map_, camera_);
  const std::map<KeyFrameId, double> depths_before = map_.median_depths();
  detail::apply_bundle(map_, bundle, backend_.optimize_global(bundle.problem));
  map_.follow_scale_change(depths_before);
}

}  // namespace maskslam
