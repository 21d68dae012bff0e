#include "maskslam/slam/map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <set>
#include <string>

#include "maskslam/error.hpp"
#include "maskslam/features/orb_extractor.hpp"

namespace maskslam {
namespace {

template <class Container>
auto& find_or_throw(Container& container, std::uint32_t id, const char* what) {
  const auto it = container.find(id);
  if (it == container.end()) throw InputError(std::string("Map: no ") + what + " with id " + std::to_string(id));
  return it->second;
}

std::vector<KeyFrameId> sorted_by_weight(const std::map<KeyFrameId, int>& edges, int min_weight, std::size_t n) {
  std::vector<std::pair<int, KeyFrameId>> ranked;
  for (const auto& [id, weight] : edges) {
    if (weight >= min_weight) ranked.emplace_back(weight, id);
  }
  std::sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  std::vector<KeyFrameId> ids;
  for (std::size_t i = 0; i < ranked.size() && i < n; ++i) ids.push_back(ranked[i].second);
  return ids;
}

}  // namespace

Map::Map(double scale_factor, int n_levels, const Vocabulary* vocabulary)
    : vocabulary_(vocabulary), scale_factor_(scale_factor), n_levels_(n_levels) {
  if (!(scale_factor > 1.0) || n_levels < 1) {
    throw InputError("Map: scale_factor must exceed 1 and n_levels be positive, got " + std::to_string(scale_factor) +
                     " and " + std::to_string(n_levels));
  }
}

KeyFrame& Map::keyframe(KeyFrameId id) { return find_or_throw(keyframes_, id, "keyframe"); }
const KeyFrame& Map::keyframe(KeyFrameId id) const { return find_or_throw(keyframes_, id, "keyframe"); }
MapPoint& Map::point(MapPointId id) { return find_or_throw(points_, id, "map point"); }
const MapPoint& Map::point(MapPointId id) const { return find_or_throw(points_, id, "map point"); }

KeyFrameId Map::add_keyframe(KeyFrame keyframe) {
  const std::size_t n = keyframe.keypoints.size();
  if (keyframe.map_points.size() != n || std::size_t(keyframe.descriptors.rows) != n ||
      (!keyframe.undistorted.empty() && keyframe.undistorted.size() != n)) {
    throw InputError("Map::add_keyframe: keypoints, descriptors, undistorted and map_points differ in length");
  }
  const KeyFrameId id = next_keyframe_id_++;
  keyframe.id = id;
  if (vocabulary_ != nullptr) {
    keyframe.bow = vocabulary_->transform(keyframe.descriptors);
    database_.add(id, keyframe.bow);
  }
  KeyFrame& stored = keyframes_.emplace(id, std::move(keyframe)).first->second;
  for (std::size_t i = 0; i < n; ++i) {
    const MapPointId point_id = stored.map_points[i];
    if (point_id == kNoMapPoint) continue;
    if (!has_point(point_id)) {
      stored.map_points[i] = kNoMapPoint;
      continue;
    }
    add_observation(point_id, id, int(i));
  }
  return id;
}

MapPointId Map::add_map_point(const Eigen::Vector3d& position_world, KeyFrameId reference) {
  if (!position_world.allFinite()) throw InputError("Map::add_map_point: position is not finite");
  keyframe(reference);
  const MapPointId id = next_point_id_++;
  MapPoint& point = points_[id];
  point.id = id;
  point.position_world = position_world;
  point.first_keyframe = reference;
  return id;
}

void Map::add_observation(MapPointId point_id, KeyFrameId keyframe_id, int keypoint_index) {
  MapPoint& p = point(point_id);
  KeyFrame& kf = keyframe(keyframe_id);
  if (keypoint_index < 0 || std::size_t(keypoint_index) >= kf.map_points.size()) {
    throw InputError("Map::add_observation: keypoint index " + std::to_string(keypoint_index) + " out of range");
  }
  const MapPointId previous = kf.map_points[std::size_t(keypoint_index)];
  if (previous != kNoMapPoint && previous != point_id && has_point(previous)) {
    MapPoint& old = point(previous);
    old.observations.erase(keyframe_id);
  }
  // A point observed twice in one keyframe keeps its newer keypoint: the older one is freed.
  if (const auto it = p.observations.find(keyframe_id); it != p.observations.end() && it->second != keypoint_index) {
    kf.map_points[std::size_t(it->second)] = kNoMapPoint;
  }
  p.observations[keyframe_id] = keypoint_index;
  kf.map_points[std::size_t(keypoint_index)] = point_id;
  if (kf.colours_bgr.size() == kf.map_points.size() && p.observations.size() == 1) {
    p.colour_bgr = kf.colours_bgr[std::size_t(keypoint_index)];
  }
  if (previous != kNoMapPoint && previous != point_id && has_point(previous) && point(previous).observations.size() < 2) {
    erase_map_point(previous);
  }
}

void Map::erase_observation(MapPointId point_id, KeyFrameId keyframe_id) {
  MapPoint& p = point(point_id);
  const auto it = p.observations.find(keyframe_id);
  if (it == p.observations.end()) return;
  if (has_keyframe(keyframe_id)) keyframe(keyframe_id).map_points[std::size_t(it->second)] = kNoMapPoint;
  p.observations.erase(it);
  if (p.observations.size() < 2) {
    erase_map_point(point_id);
    return;
  }
  if (p.first_keyframe == keyframe_id) p.first_keyframe = p.observations.begin()->first;
}

void Map::erase_map_point(MapPointId point_id) {
  const auto it = points_.find(point_id);
  if (it == points_.end()) return;
  for (const auto& [keyframe_id, index] : it->second.observations) {
    if (!has_keyframe(keyframe_id)) continue;
    MapPointId& slot = keyframe(keyframe_id).map_points[std::size_t(index)];
    if (slot == point_id) slot = kNoMapPoint;
  }
  points_.erase(it);
}

void Map::replace_map_point(MapPointId old_point, MapPointId new_point) {
  if (old_point == new_point) return;
  MapPoint& target = point(new_point);
  const MapPoint& source = point(old_point);
  const auto observations = source.observations;
  target.visible += source.visible;
  target.found += source.found;
  for (const auto& [keyframe_id, index] : observations) {
    if (!has_keyframe(keyframe_id)) continue;
    if (target.observations.count(keyframe_id)) {
      // The keyframe already sees the surviving point through another keypoint: drop this link.
      keyframe(keyframe_id).map_points[std::size_t(index)] = kNoMapPoint;
    } else {
      target.observations[keyframe_id] = index;
      keyframe(keyframe_id).map_points[std::size_t(index)] = new_point;
    }
  }
  points_.erase(old_point);
  update_descriptor(new_point);
}

void Map::erase_keyframe(KeyFrameId keyframe_id) {
  KeyFrame& kf = keyframe(keyframe_id);
  database_.erase(keyframe_id);
  for (const auto& [other, weight] : kf.covisibility) {
    if (has_keyframe(other)) keyframe(other).covisibility.erase(keyframe_id);
  }
  const std::vector<MapPointId> observed = kf.map_points;
  for (MapPointId point_id : observed) {
    if (point_id != kNoMapPoint && has_point(point_id)) erase_observation(point_id, keyframe_id);
  }

  // Each child is re-attached to the candidate it shares most points with; adopted children become
  // candidates in turn, so a whole subtree can hang off its best-connected member.
  std::vector<KeyFrameId> orphans = children(keyframe_id);
  std::set<KeyFrameId> candidates;
  if (kf.has_parent && has_keyframe(kf.parent)) candidates.insert(kf.parent);
  while (!orphans.empty()) {
    int best_weight = -1;
    std::size_t best_child = 0;
    KeyFrameId best_parent = 0;
    for (std::size_t i = 0; i < orphans.size(); ++i) {
      for (const auto& [other, weight] : keyframe(orphans[i]).covisibility) {
        if (candidates.count(other) && weight > best_weight) {
          best_weight = weight;
          best_child = i;
          best_parent = other;
        }
      }
    }
    if (best_weight < 0) break;
    KeyFrame& child = keyframe(orphans[best_child]);
    child.parent = best_parent;
    child.has_parent = true;
    candidates.insert(child.id);
    orphans.erase(orphans.begin() + std::ptrdiff_t(best_child));
  }
  for (KeyFrameId orphan : orphans) {
    KeyFrame& child = keyframe(orphan);
    child.has_parent = kf.has_parent && has_keyframe(kf.parent);
    child.parent = child.has_parent ? kf.parent : 0;
  }
  keyframes_.erase(keyframe_id);
}

void Map::update_covisibility(KeyFrameId keyframe_id, int min_shared) {
  KeyFrame& kf = keyframe(keyframe_id);
  std::map<KeyFrameId, int> counts;
  for (MapPointId point_id : kf.map_points) {
    if (point_id == kNoMapPoint || !has_point(point_id)) continue;
    for (const auto& [other, index] : point(point_id).observations) {
      if (other != keyframe_id) ++counts[other];
    }
  }
  for (const auto& [other, weight] : kf.covisibility) {
    if (has_keyframe(other)) keyframe(other).covisibility.erase(keyframe_id);
  }
  kf.covisibility.clear();
  if (counts.empty()) return;
  const auto strongest = std::max_element(counts.begin(), counts.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second < b.second : a.first > b.first;
  });
  for (const auto& [other, weight] : counts) {
    if (weight < min_shared && other != strongest->first) continue;
    kf.covisibility[other] = weight;
    keyframe(other).covisibility[keyframe_id] = weight;
  }
  if (!kf.has_parent) {
    // The parent must be older so that the spanning tree has no cycles.
    int best = -1;
    for (const auto& [other, weight] : kf.covisibility) {
      if (other < keyframe_id && weight > best) {
        best = weight;
        kf.parent = other;
        kf.has_parent = true;
      }
    }
  }
}

std::vector<KeyFrameId> Map::best_covisible(KeyFrameId keyframe_id, std::size_t n) const {
  return sorted_by_weight(keyframe(keyframe_id).covisibility, 0, n);
}

std::vector<KeyFrameId> Map::covisible_at_least(KeyFrameId keyframe_id, int min_shared) const {
  return sorted_by_weight(keyframe(keyframe_id).covisibility, min_shared, keyframe(keyframe_id).covisibility.size());
}

std::vector<KeyFrameId> Map::children(KeyFrameId keyframe_id) const {
  std::vector<KeyFrameId> ids;
  for (const auto& [id, kf] : keyframes_) {
    if (kf.has_parent && kf.parent == keyframe_id) ids.push_back(id);
  }
  return ids;
}

double Map::tied_distance(KeyFrameId from, KeyFrameId to,
                         const std::vector<std::pair<KeyFrameId, KeyFrameId>>& loop_edges) const {
  if (!has_keyframe(from) || !has_keyframe(to)) return std::numeric_limits<double>::infinity();
  std::map<KeyFrameId, std::vector<KeyFrameId>> edges;
  const auto tie = [&](KeyFrameId a, KeyFrameId b) {
    if (a == b || !has_keyframe(a) || !has_keyframe(b)) return;
    edges[a].push_back(b);
    edges[b].push_back(a);
  };
  for (const auto& [id, kf] : keyframes_) {
    for (const auto& [other, shared] : kf.covisibility) tie(id, other);
    if (kf.has_parent) tie(id, kf.parent);
  }
  for (const auto& [a, b] : loop_edges) tie(a, b);

  std::map<KeyFrameId, double> distance{{from, 0.0}};
  using Entry = std::pair<double, KeyFrameId>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  open.emplace(0.0, from);
  while (!open.empty()) {
    const auto [d, id] = open.top();
    open.pop();
    if (id == to) return d;
    if (d > distance[id]) continue;
    const Eigen::Vector3d centre = keyframe(id).camera_centre_world();
    for (KeyFrameId next : edges[id]) {
      const double through = d + (keyframe(next).camera_centre_world() - centre).norm();
      const auto [it, first] = distance.emplace(next, through);
      if (!first && through >= it->second) continue;
      it->second = through;
      open.emplace(through, next);
    }
  }
  return std::numeric_limits<double>::infinity();
}

void Map::update_descriptor(MapPointId point_id) {
  MapPoint& p = point(point_id);
  std::vector<cv::Mat> descriptors;
  for (const auto& [keyframe_id, index] : p.observations) {
    if (has_keyframe(keyframe_id)) descriptors.push_back(keyframe(keyframe_id).descriptors.row(index));
  }
  if (descriptors.empty()) return;
  const std::size_t n = descriptors.size();
  std::vector<std::vector<double>> distance(n, std::vector<double>(n, 0.0));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      distance[i][j] = distance[j][i] = cv::norm(descriptors[i], descriptors[j], cv::NORM_HAMMING);
    }
  }
  std::size_t best = 0;
  double best_median = 1e300;
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> row = distance[i];
    std::nth_element(row.begin(), row.begin() + std::ptrdiff_t((n - 1) / 2), row.end());
    const double median = row[(n - 1) / 2];
    if (median < best_median) {
      best_median = median;
      best = i;
    }
  }
  p.descriptor = descriptors[best].clone();
}

void Map::update_normal_and_depth(MapPointId point_id) {
  MapPoint& p = point(point_id);
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  int count = 0;
  for (const auto& [keyframe_id, index] : p.observations) {
    if (!has_keyframe(keyframe_id)) continue;
    const Eigen::Vector3d ray = p.position_world - keyframe(keyframe_id).camera_centre_world();
    if (ray.norm() > 0) {
      normal += ray.normalized();
      ++count;
    }
  }
  if (count == 0) return;
  p.normal = normal / double(count);
  const auto reference = p.observations.count(p.first_keyframe) ? p.observations.find(p.first_keyframe)
                                                                 : p.observations.begin();
  const KeyFrame& kf = keyframe(reference->first);
  const double distance = (p.position_world - kf.camera_centre_world()).norm();
  const int octave = kf.keypoints[std::size_t(reference->second)].octave;
  p.max_distance = distance * std::pow(scale_factor_, octave);
  p.min_distance = p.max_distance / std::pow(scale_factor_, n_levels_ - 1);
}

double Map::median_depth(KeyFrameId keyframe_id) const {
  const KeyFrame& kf = keyframe(keyframe_id);
  return median_depth(kf.T_camera_world, kf.map_points);
}

double Map::median_depth(const SE3d& T_camera_world, const std::vector<MapPointId>& points) const {
  std::vector<double> depths;
  for (MapPointId point_id : points) {
    if (point_id != kNoMapPoint && has_point(point_id)) depths.push_back((T_camera_world * point(point_id).position_world).z());
  }
  if (depths.empty()) return 0.0;
  std::nth_element(depths.begin(), depths.begin() + std::ptrdiff_t(depths.size() / 2), depths.end());
  return depths[depths.size() / 2];
}

std::map<KeyFrameId, double> Map::median_depths() const {
  std::map<KeyFrameId, double> depths;
  for (const auto& [id, keyframe] : keyframes_) depths.emplace(id, median_depth(id));
  return depths;
}

void Map::follow_scale_change(const std::map<KeyFrameId, double>& before) {
  for (auto& [id, keyframe] : keyframes_) {
    const auto then = before.find(id);
    if (then == before.end() || !(then->second > 0)) continue;
    const double now = median_depth(id);
    if (now > 0 && std::isfinite(now)) keyframe.geometry_scale *= now / then->second;
  }
}

bool Map::seen_at_scale(const MapPoint& point, int octave, std::optional<KeyFrameId> except) const {
  int observers = 0;
  for (const auto& [keyframe, index] : point.observations) {
    if (keyframe == except || !has_keyframe(keyframe)) continue;
    if (this->keyframe(keyframe).keypoints[std::size_t(index)].octave <= octave + 1 && ++observers >= 3) return true;
  }
  return false;
}

int Map::predict_octave(const MapPoint& p, double distance) const {
  if (!(distance > 0) || !(p.max_distance > 0)) return 0;
  // The tolerance keeps a distance exactly at a level's boundary on that level despite rounding in log.
  const int octave = int(std::ceil(std::log(p.max_distance / distance) / std::log(scale_factor_) - 1e-9));
  return std::clamp(octave, 0, n_levels_ - 1);
}

std::optional<KeyFrameId> Map::reference_keyframe(const MapPoint& point) const {
  if (has_keyframe(point.first_keyframe) && point.observations.count(point.first_keyframe)) {
    return point.first_keyframe;
  }
  for (const auto& [keyframe, index] : point.observations) {
    if (has_keyframe(keyframe)) return keyframe;
  }
  return std::nullopt;
}

int Map::carry_along_correction(const std::map<KeyFrameId, SE3d>& before, KeyFrameId first_new_keyframe,
                                MapPointId first_new_point) {
  const auto pose_before = [&](KeyFrameId id) -> const SE3d& {
    const auto it = before.find(id);
    if (it == before.end()) {
      throw InputError("Map::carry_along_correction: no pose before the correction for keyframe " +
                       std::to_string(id));
    }
    return it->second;
  };
  int carried = 0;
  for (auto it = keyframes_.lower_bound(first_new_keyframe); it != keyframes_.end(); ++it) {
    KeyFrame& keyframe = it->second;
    if (!keyframe.has_parent || !has_keyframe(keyframe.parent)) continue;
    keyframe.T_camera_world =
        pose_before(it->first) * pose_before(keyframe.parent).inverse() * this->keyframe(keyframe.parent).T_camera_world;
    ++carried;
  }
  for (auto it = points_.lower_bound(first_new_point); it != points_.end(); ++it) {
    const std::optional<KeyFrameId> reference = reference_keyframe(it->second);
    if (!reference) continue;
    it->second.position_world =
        this->keyframe(*reference).T_camera_world.inverse() * (pose_before(*reference) * it->second.position_world);
    update_normal_and_depth(it->first);
  }
  return carried;
}

namespace {

// Beyond this a map's geometry is no longer arithmetic the core can do (distances overflow to infinity
// and their logarithms to values no integer holds), whatever the map's units.
constexpr double kMaxCoordinate = 1e9;

bool bounded(const Eigen::Vector3d& v) { return v.allFinite() && v.cwiseAbs().maxCoeff() <= kMaxCoordinate; }

bool finite_pose(const SE3d& T) {
  return T.quaternion().coeffs().allFinite() && bounded(T.translation()) &&
         std::abs(T.quaternion().norm() - 1.0) < 1e-6;
}

}  // namespace

void Map::restore(std::vector<KeyFrame> keyframes, std::vector<MapPoint> points, KeyFrameId next_keyframe,
                  MapPointId next_point, const std::string& source) {
  const auto fail = [&](const std::string& what) { throw InputError("map file inconsistent: " + what, source); };
  if (!keyframes_.empty() || !points_.empty()) fail("restore() needs an empty map");
  std::map<KeyFrameId, KeyFrame> restored_keyframes;
  std::map<MapPointId, MapPoint> restored_points;
  for (KeyFrame& keyframe : keyframes) {
    const std::string name = "keyframe " + std::to_string(keyframe.id);
    if (keyframe.id >= next_keyframe) fail(name + " is not below the next keyframe id");
    const std::size_t n = keyframe.keypoints.size();
    if (keyframe.map_points.size() != n || keyframe.undistorted.size() != n || keyframe.colours_bgr.size() != n ||
        std::size_t(keyframe.descriptors.rows) != n) {
      fail(name + ": keypoints, undistorted, descriptors, colours and map points differ in length");
    }
    if (n > 0 && (keyframe.descriptors.type() != CV_8U || keyframe.descriptors.cols != kOrbDescriptorBytes)) {
      fail(name + ": descriptors are not N x 32 bytes");
    }
    if (!finite_pose(keyframe.T_camera_world) || !std::isfinite(keyframe.timestamp) ||
        !(keyframe.geometry_scale > 0) || !std::isfinite(keyframe.geometry_scale)) {
      fail(name + ": pose, timestamp or scale not finite");
    }
    for (const cv::KeyPoint& kp : keyframe.keypoints) {
      if (kp.octave < 0 || kp.octave >= n_levels_ || !std::isfinite(kp.pt.x) || !std::isfinite(kp.pt.y) ||
          !(kp.size > 0) || !std::isfinite(kp.size) || !(kp.angle >= 0 && kp.angle <= 360) ||
          !std::isfinite(kp.response)) {
        fail(name + ": a keypoint has octave " + std::to_string(kp.octave) +
             ", or a position, size, angle (0..360) or response out of range");
      }
    }
    for (const Eigen::Vector2d& u : keyframe.undistorted) {
      if (!u.allFinite()) fail(name + ": an undistorted keypoint is not finite");
    }
    const KeyFrameId id = keyframe.id;
    if (!restored_keyframes.emplace(id, std::move(keyframe)).second) fail(name + " appears twice");
  }
  for (MapPoint& point : points) {
    const std::string name = "point " + std::to_string(point.id);
    if (point.id >= next_point) fail(name + " is not below the next point id");
    if (!bounded(point.position_world) || !point.normal.allFinite() || !(point.min_distance >= 0) ||
        !(point.max_distance >= point.min_distance) || !(point.max_distance <= kMaxCoordinate)) {
      fail(name + ": position, normal or distances out of range");
    }
    if (point.descriptor.type() != CV_8U || point.descriptor.rows != 1 || point.descriptor.cols != kOrbDescriptorBytes) {
      fail(name + ": descriptor is not 32 bytes");
    }
    if (point.observations.empty()) fail(name + " has no observation");
    for (const auto& [keyframe_id, keypoint] : point.observations) {
      const auto kf = restored_keyframes.find(keyframe_id);
      if (kf == restored_keyframes.end()) fail(name + " is observed by a keyframe that does not exist");
      if (keypoint < 0 || std::size_t(keypoint) >= kf->second.map_points.size() ||
          kf->second.map_points[std::size_t(keypoint)] != point.id) {
        fail(name + ": keyframe " + std::to_string(keyframe_id) + " does not observe it back");
      }
    }
    const MapPointId id = point.id;
    if (!restored_points.emplace(id, std::move(point)).second) fail(name + " appears twice");
  }
  for (const auto& [id, keyframe] : restored_keyframes) {
    const std::string name = "keyframe " + std::to_string(id);
    for (std::size_t i = 0; i < keyframe.map_points.size(); ++i) {
      const MapPointId point = keyframe.map_points[i];
      if (point == kNoMapPoint) continue;
      const auto p = restored_points.find(point);
      if (p == restored_points.end()) fail(name + " observes point " + std::to_string(point) + ", which does not exist");
      const auto back = p->second.observations.find(id);
      if (back == p->second.observations.end() || std::size_t(back->second) != i) {
        fail(name + ": point " + std::to_string(point) + " does not list the observation");
      }
    }
    for (const auto& [other, shared] : keyframe.covisibility) {
      if (other == id || !restored_keyframes.count(other) || shared <= 0) {
        fail(name + ": covisibility with keyframe " + std::to_string(other));
      }
    }
    if (keyframe.has_parent && (keyframe.parent == id || !restored_keyframes.count(keyframe.parent))) {
      fail(name + ": its parent " + std::to_string(keyframe.parent) + " does not exist");
    }
  }

  KeyframeDatabase database;
  for (auto& [id, keyframe] : restored_keyframes) {
    keyframe.bow = vocabulary_ != nullptr ? vocabulary_->transform(keyframe.descriptors) : BowVector{};
    if (vocabulary_ != nullptr) database.add(id, keyframe.bow);
  }
  keyframes_ = std::move(restored_keyframes);
  points_ = std::move(restored_points);
  database_ = std::move(database);
  next_keyframe_id_ = next_keyframe;
  next_point_id_ = next_point;
}

Trajectory Map::keyframe_trajectory() const {
  Trajectory trajectory;
  trajectory.reserve(keyframes_.size());
  for (const auto& [id, keyframe] : keyframes_) {
    trajectory.push_back({keyframe.timestamp, keyframe.T_camera_world.inverse()});
  }
  return trajectory;
}

void Map::clear() {
  // Ids keep counting, so an id held from before the reset can never name a new keyframe or point.
  keyframes_.clear();
  points_.clear();
  database_.clear();
  ++generation_;
}

}  // namespace maskslam
