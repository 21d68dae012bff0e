#include "maskslam/slam/local_mapper.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <utility>
#include <vector>

#include "maskslam/slam/map_bundle.hpp"
#include "maskslam/geometry/band_grid.hpp"
#include "maskslam/geometry/triangulation.hpp"
#include "point_fusion.hpp"
#include "maskslam/slam/projection.hpp"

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
  std::unique_lock lock(map_.mutex());
  if (!map_.has_keyframe(keyframe)) return;
  cull_recent_points(keyframe);
  triangulate_new_points(keyframe, lock);
  if (map_.has_keyframe(keyframe)) fuse_duplicates(keyframe);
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

// One keyframe pair's epipolar search, copied out of the map so that it runs with the map released: the
// keypoints, descriptors and poses of existing keyframes change only on the mapper's own thread.
struct LocalMapper::EpipolarPair {
  struct Keypoint {
    int index = 0;
    Eigen::Vector2d x;  // normalized image coordinates
    int octave = 0;
    double sigma = 1.0;  // scale_factor^octave, for the epipolar test on kf2's side
  };
  KeyFrameId neighbour = 0;
  SE3d T1_camera_world;
  SE3d T2_camera_world;
  Eigen::Vector3d c1;
  Eigen::Vector3d c2;
  // The keypoints of each keyframe that observe no point yet; cv::Mat headers share the descriptors.
  std::vector<Keypoint> free1;
  std::vector<Keypoint> free2;
  cv::Mat descriptors1;
  cv::Mat descriptors2;
  std::size_t keypoints2 = 0;
};

// The best match of each kf2 keypoint: the kf1 keypoint, its distance, the point they triangulate to.
struct LocalMapper::PairMatch {
  int keypoint1 = -1;
  int distance = std::numeric_limits<int>::max();
  Eigen::Vector3d p_world;
};

void LocalMapper::triangulate_new_points(KeyFrameId current, std::unique_lock<std::mutex>& lock) {
  const std::uint64_t generation = map_.generation();
  for (KeyFrameId neighbour : map_.best_covisible(current, std::size_t(options_.triangulation_neighbours))) {
    const std::optional<EpipolarPair> pair = epipolar_pair(current, neighbour);
    if (!pair) continue;
    // The search is the costly part of mapping (kf1 x kf2 keypoints): the tracker goes on meanwhile.
    lock.unlock();
    const std::vector<PairMatch> matches = match_epipolar(*pair);
    lock.lock();
    // Cleared meanwhile (the tracker reset or set aside the map): its keyframes are gone.
    if (map_.generation() != generation) return;
    add_triangulated(current, *pair, matches);
  }
}

std::optional<LocalMapper::EpipolarPair> LocalMapper::epipolar_pair(KeyFrameId current, KeyFrameId neighbour) const {
  const KeyFrame& kf1 = map_.keyframe(current);
  const KeyFrame& kf2 = map_.keyframe(neighbour);
  EpipolarPair pair;
  pair.neighbour = neighbour;
  pair.T1_camera_world = kf1.T_camera_world;
  pair.T2_camera_world = kf2.T_camera_world;
  pair.c1 = kf1.camera_centre_world();
  pair.c2 = kf2.camera_centre_world();
  const double depth2 = map_.median_depth(neighbour);
  if (!(depth2 > 0) || (pair.c2 - pair.c1).norm() / depth2 < options_.min_baseline_depth_ratio) return std::nullopt;
  const double scale_factor = map_.scale_factor();
  const double focal = 0.5 * (camera_.fx + camera_.fy);
  // A keypoint next to the epipole has no depth information: ORB-SLAM never triangulates one for a
  // monocular map.
  const Eigen::Vector3d epipole = kf2.T_camera_world * pair.c1;
  for (std::size_t j = 0; j < kf2.keypoints.size(); ++j) {
    if (kf2.map_points[j] != kNoMapPoint && map_.has_point(kf2.map_points[j])) continue;
    const int octave = kf2.keypoints[j].octave;
    const EpipolarPair::Keypoint free{int(j), normalized_of(camera_, kf2.undistorted[j]), octave,
                                      std::pow(scale_factor, octave)};
    if (epipole.z() > 0 && (free.x - epipole.hnormalized()).norm() * focal < 10.0 * free.sigma) continue;
    pair.free2.push_back(free);
  }
  for (std::size_t i = 0; i < kf1.keypoints.size(); ++i) {
    if (kf1.map_points[i] != kNoMapPoint && map_.has_point(kf1.map_points[i])) continue;
    pair.free1.push_back({int(i), normalized_of(camera_, kf1.undistorted[i]), kf1.keypoints[i].octave});
  }
  pair.descriptors1 = kf1.descriptors;
  pair.descriptors2 = kf2.descriptors;
  pair.keypoints2 = kf2.keypoints.size();
  return pair;
}

std::vector<LocalMapper::PairMatch> LocalMapper::match_epipolar(const EpipolarPair& pair) const {
  const double scale_factor = map_.scale_factor();
  const double focal = 0.5 * (camera_.fx + camera_.fy);
  const double ratio_factor = 1.5 * scale_factor;
  // Essential matrix of the pair in normalized coordinates: x2^T E x1 = 0.
  const SE3d T_21 = pair.T2_camera_world * pair.T1_camera_world.inverse();
  const Eigen::Matrix3d E = hat(T_21.translation()) * T_21.rotation();
  // The geometric checks run on every candidate that would improve the match, not only on the final one:
  // under forward motion a repeated texture offers matches on the epipolar line behind the camera, and
  // those must not displace the true match.
  const auto reconstruct = [&](const EpipolarPair::Keypoint& k1,
                               const EpipolarPair::Keypoint& k2) -> std::optional<Eigen::Vector3d> {
    const double sigma = std::pow(scale_factor, std::max(k1.octave, k2.octave)) / focal;
    TriangulationChecks checks;
    checks.max_reprojection_error_sq = kChi2TwoDof95 * sigma * sigma;
    checks.max_parallax_cosine = options_.max_parallax_cosine;
    const std::optional<Eigen::Vector3d> p_world =
        triangulate_checked(pair.T1_camera_world, k1.x, pair.T2_camera_world, k2.x, checks);
    if (!p_world) return std::nullopt;
    // The distance ratio must agree with the octave ratio, else the match is between different scales.
    const double ratio_distance = (*p_world - pair.c2).norm() / (*p_world - pair.c1).norm();
    const double ratio_octave = std::pow(scale_factor, k1.octave - k2.octave);
    if (ratio_distance * ratio_factor < ratio_octave || ratio_distance > ratio_octave * ratio_factor) {
      return std::nullopt;
    }
    return p_world;
  };
  // kf2's keypoints near each epipolar line come from a grid: the band is as wide as the test below lets the
  // coarsest keypoint lie off the line, plus a pixel, so the grid only skips keypoints the test would refuse.
  std::vector<Eigen::Vector2d> positions2;
  positions2.reserve(pair.free2.size());
  double max_sigma2 = 0;
  for (const EpipolarPair::Keypoint& k2 : pair.free2) {
    positions2.push_back(k2.x * focal);
    max_sigma2 = std::max(max_sigma2, k2.sigma);
  }
  const BandGrid grid2(positions2, 16.0);
  const double band_half_width = std::sqrt(kChi2OneDof95) * max_sigma2 + 1.0;
  std::vector<PairMatch> best_for2(pair.keypoints2);
  std::vector<std::size_t> near_line;
  std::vector<std::pair<int, std::size_t>> candidates;  // (distance, entry of free2)
  for (const EpipolarPair::Keypoint& k1 : pair.free1) {
    const Eigen::Vector3d line = E * k1.x.homogeneous();
    const double line_norm = line.head<2>().norm();
    if (!(line_norm > 0)) continue;
    const std::uint8_t* d1 = pair.descriptors1.ptr<std::uint8_t>(k1.index);
    near_line.clear();
    grid2.collect({line.x(), line.y(), line.z() * focal}, band_half_width, near_line);
    // Candidates in order of descriptor distance, ties in keypoint order; the nearest the geometry accepts wins.
    candidates.clear();
    for (const std::size_t f : near_line) {
      const EpipolarPair::Keypoint& k2 = pair.free2[f];
      const int distance = hamming_distance(d1, pair.descriptors2.ptr<std::uint8_t>(k2.index));
      if (distance > detail::kStrictDistance) continue;
      const double epipolar_pixels = std::abs(line.dot(k2.x.homogeneous())) / line_norm * focal;
      if (epipolar_pixels * epipolar_pixels > kChi2OneDof95 * k2.sigma * k2.sigma) continue;
      candidates.emplace_back(distance, f);
    }
    std::sort(candidates.begin(), candidates.end());
    for (const auto& [distance, f] : candidates) {
      const EpipolarPair::Keypoint& k2 = pair.free2[f];
      if (const std::optional<Eigen::Vector3d> p_world = reconstruct(k1, k2)) {
        PairMatch& slot = best_for2[std::size_t(k2.index)];
        if (distance < slot.distance) slot = {k1.index, distance, *p_world};
        break;
      }
    }
  }
  return best_for2;
}

void LocalMapper::add_triangulated(KeyFrameId current, const EpipolarPair& pair,
                                   const std::vector<PairMatch>& matches) {
  if (!map_.has_keyframe(current) || !map_.has_keyframe(pair.neighbour)) return;
  for (std::size_t j = 0; j < matches.size(); ++j) {
    const PairMatch& match = matches[j];
    if (match.keypoint1 < 0) continue;
    // Only this thread links existing keyframes' keypoints, so both are still free; checked all the same.
    const MapPointId linked1 = map_.keyframe(current).map_points[std::size_t(match.keypoint1)];
    const MapPointId linked2 = map_.keyframe(pair.neighbour).map_points[j];
    if ((linked1 != kNoMapPoint && map_.has_point(linked1)) || (linked2 != kNoMapPoint && map_.has_point(linked2))) {
      continue;
    }
    const MapPointId point = map_.add_map_point(match.p_world, current);
    map_.add_observation(point, current, match.keypoint1);
    map_.add_observation(point, pair.neighbour, int(j));
    map_.update_descriptor(point);
    map_.update_normal_and_depth(point);
    recent_points_.push_back(point);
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
      redundant += map_.seen_at_scale(map_.point(point), kf.keypoints[i].octave, id);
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
