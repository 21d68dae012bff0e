#include "maskslam/slam/loop_closer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <memory>

#include "maskslam/slam/map_bundle.hpp"
#include "maskslam/features/matcher.hpp"
#include "maskslam/geometry/sim3_solver.hpp"
#include "maskslam/slam/elapsed.hpp"
#include "point_fusion.hpp"
#include "maskslam/slam/projection.hpp"

namespace maskslam {
namespace {

// ORB-SLAM searches 10 octave-scaled pixels around the projections of the loop neighbourhood.
constexpr float kLoopSearchRadius = 10.0f;
// The similarity's RANSAC is seeded, so loop closing is as repeatable as the rest of the pipeline.
constexpr std::uint32_t kSim3Seed = 7;

// The keypoints of a keyframe that observe a map point, as a feature set of their own.
struct MappedFeatures {
  std::vector<int> keypoint;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

MappedFeatures mapped_features(const Map& map, const KeyFrame& keyframe) {
  MappedFeatures features;
  for (std::size_t i = 0; i < keyframe.map_points.size(); ++i) {
    if (keyframe.map_points[i] == kNoMapPoint || !map.has_point(keyframe.map_points[i])) continue;
    features.keypoint.push_back(int(i));
    features.keypoints.push_back(keyframe.keypoints[i]);
    features.descriptors.push_back(keyframe.descriptors.row(int(i)));
  }
  return features;
}

Sim3d similarity_of(const SE3d& T) { return Sim3d::from_se3(T); }

std::map<KeyFrameId, SE3d> keyframe_poses(const Map& map) {
  std::map<KeyFrameId, SE3d> poses;
  for (const auto& [id, keyframe] : map.keyframes()) poses.emplace(id, keyframe.T_camera_world);
  return poses;
}

// The rigid pose a similarity camera pose stands for in the map's (corrected) units: x_c = s (R x + t / s).
SE3d rigid_of(const Sim3d& S) { return SE3d(S.quaternion(), S.translation() / S.scale()); }

std::set<KeyFrameId> neighbourhood(const Map& map, KeyFrameId keyframe) {
  std::set<KeyFrameId> group{keyframe};
  for (const auto& [other, shared] : map.keyframe(keyframe).covisibility) {
    if (map.has_keyframe(other)) group.insert(other);
  }
  return group;
}

}  // namespace

struct LoopCloser::GlobalBundle {
  detail::MapBundle bundle;
  BundleSummary summary;
  /// What the solve threw on its thread, for the mapper's thread to rethrow as an inline solve would.
  std::exception_ptr error;
  std::size_t closure = 0;
  /// The first keyframe and point ids the problem does not hold: what has them was made while it solved.
  KeyFrameId first_new_keyframe = 0;
  MapPointId first_new_point = 0;
  /// The map's generation the problem was built from.
  std::uint64_t generation = 0;
};

LoopCloser::LoopCloser(Map& map, const PinholeCamera& camera, const LoopClosingOptions& options, BackendRef backend,
                       bool background_global_ba)
    : map_(map), camera_(camera), options_(options), backend_(backend), background_global_ba_(background_global_ba) {}

LoopCloser::~LoopCloser() {
  if (global_thread_.joinable()) global_thread_.join();
}

bool LoopCloser::process(KeyFrameId keyframe) {
  if (!active()) return false;
  merge_global_ba(false);
  std::unique_lock lock(map_.mutex());
  if (!map_.has_keyframe(keyframe)) return false;
  std::optional<Candidate> accepted;
  const std::vector<KeyFrameId> candidates = detect(keyframe);
  const std::size_t verified = std::min(candidates.size(), std::size_t(options_.max_candidates));
  for (std::size_t k = 0; k < verified && !accepted; ++k) {
    Candidate candidate;
    if (verify(keyframe, candidates[k], candidate)) accepted = std::move(candidate);
  }
  if (!accepted) return false;
  if (global_) {
    // Merged after this correction, the solution of the poses before it would undo it. Waiting with the map
    // released keeps the tracker going meanwhile.
    lock.unlock();
    merge_global_ba(true);
    lock.lock();
    if (!map_.has_keyframe(keyframe) || !map_.has_keyframe(accepted->keyframe)) return false;
  }
  std::optional<LoopClosure> closure = correct(keyframe, *accepted, lock);
  groups_.clear();
  if (!closure) return false;
  closures_.push_back(*closure);
  last_loop_keyframe_ = keyframe;
  lock.unlock();
  if (options_.global_ba_after_loop) start_global_ba();
  return true;
}

void LoopCloser::finish() { merge_global_ba(true); }

std::vector<KeyFrameId> LoopCloser::detect(KeyFrameId current) {
  const bool too_early = map_.keyframe_count() < std::size_t(options_.min_keyframes) ||
                         (last_loop_keyframe_ && current < *last_loop_keyframe_ + KeyFrameId(options_.min_keyframes));
  const KeyFrame& kf = map_.keyframe(current);
  if (too_early || map_.vocabulary() == nullptr || kf.bow.words.empty()) {
    groups_.clear();
    return {};
  }
  const std::set<KeyFrameId> connected = neighbourhood(map_, current);
  double min_score = std::numeric_limits<double>::infinity();
  for (KeyFrameId other : connected) {
    if (other != current) min_score = std::min(min_score, bow_similarity(kf.bow, map_.keyframe(other).bow));
  }
  if (!std::isfinite(min_score)) {
    groups_.clear();
    return {};
  }
  const std::vector<PlaceCandidate> places = map_.database().loop_candidates(
      kf.bow, min_score, connected, [&](KeyFrameId id) { return map_.best_covisible(id, kPlaceGroupSize); });

  std::vector<Group> groups;
  std::vector<KeyFrameId> consistent;
  for (const PlaceCandidate& place : places) {
    if (!map_.has_keyframe(place.keyframe)) continue;
    Group group{neighbourhood(map_, place.keyframe), 0};
    bool continues = false;
    for (const Group& previous : groups_) {
      const bool overlaps = std::any_of(group.keyframes.begin(), group.keyframes.end(),
                                        [&](KeyFrameId id) { return previous.keyframes.count(id) != 0; });
      if (!overlaps) continue;
      group.consistency = std::max(group.consistency, previous.consistency + 1);
      continues = true;
    }
    if (group.consistency >= options_.consistency) consistent.push_back(place.keyframe);
    if (continues || options_.consistency > 0) groups.push_back(std::move(group));
  }
  groups_ = std::move(groups);
  return consistent;
}

bool LoopCloser::verify(KeyFrameId current, KeyFrameId loop, Candidate& candidate) const {
  const KeyFrame& kf1 = map_.keyframe(current);
  const KeyFrame& kf2 = map_.keyframe(loop);
  const MappedFeatures f1 = mapped_features(map_, kf1);
  const MappedFeatures f2 = mapped_features(map_, kf2);
  MatcherOptions match_options;
  match_options.max_distance = detail::kStrictDistance;
  // ORB-SLAM compares only features under the same vocabulary node, where fewer rivals stand in the ratio
  // test's way; against all mapped keypoints 0.75 left 26 matches where 0.9 gives 36, and RANSAC sorts them.
  match_options.ratio = 0.9f;
  const std::vector<cv::DMatch> descriptor_matches =
      match_brute_force(FeatureView(f1.keypoints, f1.descriptors), FeatureView(f2.keypoints, f2.descriptors),
                        match_options);
  if (descriptor_matches.size() < std::size_t(options_.min_matches)) return false;

  std::vector<Sim3Match> matches;
  std::vector<std::pair<int, MapPointId>> pairs;
  for (const cv::DMatch& m : descriptor_matches) {
    const int i = f1.keypoint[std::size_t(m.queryIdx)];
    const int j = f2.keypoint[std::size_t(m.trainIdx)];
    Sim3Match match;
    match.x1 = kf1.T_camera_world * map_.point(kf1.map_points[std::size_t(i)]).position_world;
    match.x2 = kf2.T_camera_world * map_.point(kf2.map_points[std::size_t(j)]).position_world;
    match.pixel1 = kf1.undistorted[std::size_t(i)];
    match.pixel2 = kf2.undistorted[std::size_t(j)];
    match.sigma1 = std::pow(map_.scale_factor(), kf1.keypoints[std::size_t(i)].octave);
    match.sigma2 = std::pow(map_.scale_factor(), kf2.keypoints[std::size_t(j)].octave);
    matches.push_back(match);
    pairs.emplace_back(i, kf2.map_points[std::size_t(j)]);
  }
  Sim3SolverOptions solver;
  solver.ransac.seed = kSim3Seed;
  const Sim3Estimate estimate =
      estimate_sim3(matches, {camera_.fx, camera_.fy, camera_.cx, camera_.cy}, options_.min_sim3_inliers, solver);
  if (!estimate.success) return false;
  // The synthetic worlds' textures repeat, and so do real ones (tiles, tissue, seabed): two views a few metres
  // apart along the path then match with a consistent similarity that would pull the current keyframe back
  // onto the old one. A true loop corrects drift, a small part of the way that ties the two in the map: the
  // way travelled since the loop keyframe in a first lap, only the way round the place on a revisit.
  const Eigen::Vector3d corrected_centre =
      (estimate.S_12 * similarity_of(kf2.T_camera_world)).inverse().translation();
  if ((corrected_centre - kf1.camera_centre_world()).norm() >
      options_.max_correction_ratio * map_.tied_distance(loop, current, loop_edges_)) {
    return false;
  }

  candidate.keyframe = loop;
  candidate.S_current_loop = estimate.S_12;
  candidate.sim3_inliers = estimate.num_inliers;
  std::vector<bool> taken(kf1.keypoints.size(), false);
  std::set<MapPointId> matched_points;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (!estimate.inliers[k]) continue;
    candidate.matches.push_back(pairs[k]);
    taken[std::size_t(pairs[k].first)] = true;
    matched_points.insert(pairs[k].second);
  }

  // The loop neighbourhood's points, seen from where the similarity puts the current keyframe.
  const SE3d T_corrected = rigid_of(estimate.S_12 * similarity_of(kf2.T_camera_world));
  std::vector<ProjectedPoint> projected;
  std::vector<MapPointId> ids;
  for (KeyFrameId id : neighbourhood(map_, loop)) {
    for (MapPointId point : detail::points_of(map_, id)) {
      if (matched_points.count(point)) continue;
      const auto search = detail::project_for_search(map_, map_.point(point), T_corrected, camera_, kLoopSearchRadius);
      if (!search) continue;
      matched_points.insert(point);
      projected.push_back(*search);
      ids.push_back(point);
    }
  }
  if (!projected.empty()) {
    const KeypointGrid grid(kf1.keypoints, cv::Size(camera_.width, camera_.height));
    MatcherOptions projection_options;
    projection_options.max_distance = 100;
    projection_options.ratio = 1.0f;
    projection_options.check_orientation = false;
    for (const cv::DMatch& m : match_by_projection(projected, detail::stack_descriptors(map_, ids),
                                                   FeatureView(kf1.keypoints, kf1.descriptors), grid,
                                                   projection_options)) {
      if (taken[std::size_t(m.trainIdx)]) continue;
      taken[std::size_t(m.trainIdx)] = true;
      candidate.matches.emplace_back(m.trainIdx, ids[std::size_t(m.queryIdx)]);
    }
  }
  return candidate.matches.size() >= std::size_t(options_.min_loop_matches);
}

// What a correction carries from the locked steps before the pose-graph solve to the locked step after it.
struct LoopCloser::Correction {
  LoopClosure closure;
  /// Every keyframe's pose before the correction: the pose graph measures its odometry edges with these.
  std::map<KeyFrameId, Sim3d> before;
  std::map<KeyFrameId, double> depths_before;
  /// The current neighbourhood, at the poses the loop gives it.
  std::map<KeyFrameId, Sim3d> corrected;
  /// Each point the neighbourhood moved, with the keyframe that moved it.
  std::map<MapPointId, KeyFrameId> corrected_by;
  PoseGraphProblem graph;
  std::map<KeyFrameId, std::size_t> node;
  std::vector<KeyFrameId> node_ids;
  /// The nodes' poses as the map holds them while the graph solves (the tracker sees these meanwhile).
  std::vector<Sim3d> start;
  /// What the map made while the graph solved: the first ids the graph does not hold.
  KeyFrameId first_new_keyframe = 0;
  MapPointId first_new_point = 0;
  std::uint64_t generation = 0;
};

std::optional<LoopClosure> LoopCloser::correct(KeyFrameId current, const Candidate& candidate,
                                               std::unique_lock<std::mutex>& lock) {
  Correction correction;
  LoopClosure& closure = correction.closure;
  closure.current = current;
  closure.loop = candidate.keyframe;
  closure.current_timestamp = map_.keyframe(current).timestamp;
  closure.loop_timestamp = map_.keyframe(candidate.keyframe).timestamp;
  closure.S_current_loop = candidate.S_current_loop;
  closure.sim3_inliers = candidate.sim3_inliers;
  closure.loop_matches = int(candidate.matches.size());
  const auto locked_since = std::chrono::steady_clock::now();
  jump_to_loop(current, candidate, correction);
  const std::vector<std::pair<KeyFrameId, KeyFrameId>> new_links = fuse_loop(current, candidate, correction);
  loop_edges_.emplace_back(current, candidate.keyframe);
  build_essential_graph(current, candidate, new_links, correction);
  closure.locked_ms = detail::milliseconds_since(locked_since);

  // ORB-SLAM2 solves the essential graph with the map released too: the tracker goes on against the
  // neighbourhood already moved, and what it adds meanwhile follows the solution (apply_essential_graph).
  lock.unlock();
  const auto solve_start = std::chrono::steady_clock::now();
  const PoseGraphSummary solved = backend_.optimize_pose_graph(correction.graph);
  closure.graph_ms = detail::milliseconds_since(solve_start);
  closure.graph_initial_cost = solved.initial_cost;
  closure.graph_final_cost = solved.final_cost;
  lock.lock();
  // The map was cleared (reset, or set aside) while the graph solved: the loop it closed is gone.
  if (correction.generation != map_.generation()) {
    loop_edges_.pop_back();
    return std::nullopt;
  }
  const auto relocked = std::chrono::steady_clock::now();
  apply_essential_graph(correction);
  closure.locked_ms += detail::milliseconds_since(relocked);
  return closure;
}

void LoopCloser::jump_to_loop(KeyFrameId current, const Candidate& candidate, Correction& correction) {
  // The current neighbourhood jumps to where the loop says it is; its points move along with the keyframe
  // that first corrects them.
  for (const auto& [id, keyframe] : map_.keyframes()) correction.before[id] = similarity_of(keyframe.T_camera_world);
  correction.depths_before = map_.median_depths();
  const std::set<KeyFrameId> group = neighbourhood(map_, current);
  const Sim3d S_current_world = candidate.S_current_loop * correction.before.at(candidate.keyframe);
  const Sim3d S_world_current = correction.before.at(current).inverse();
  for (KeyFrameId id : group) correction.corrected[id] = correction.before.at(id) * S_world_current * S_current_world;
  for (KeyFrameId id : group) {
    const Sim3d move = correction.corrected.at(id).inverse() * correction.before.at(id);
    for (MapPointId point : detail::points_of(map_, id)) {
      if (!correction.corrected_by.emplace(point, id).second) continue;
      MapPoint& p = map_.point(point);
      p.position_world = move * p.position_world;
    }
  }
  for (KeyFrameId id : group) map_.keyframe(id).T_camera_world = rigid_of(correction.corrected.at(id));
}

std::vector<std::pair<KeyFrameId, KeyFrameId>> LoopCloser::fuse_loop(KeyFrameId current, const Candidate& candidate,
                                                                     const Correction& correction) {
  // The current keyframe takes the loop's points, and the loop neighbourhood's points are merged into the
  // corrected neighbourhood; returns the covisibility links that fusing made across the loop.
  std::map<KeyFrameId, std::set<KeyFrameId>> links_before;
  for (const auto& [id, pose] : correction.corrected) {
    for (const auto& [other, shared] : map_.keyframe(id).covisibility) links_before[id].insert(other);
  }
  for (const auto& [keypoint, loop_point] : candidate.matches) {
    if (!map_.has_point(loop_point) || !map_.has_keyframe(current)) continue;
    const MapPointId existing = map_.keyframe(current).map_points[std::size_t(keypoint)];
    if (existing == loop_point) continue;
    if (existing != kNoMapPoint && map_.has_point(existing)) {
      map_.replace_map_point(existing, loop_point);
    } else if (!map_.point(loop_point).observations.count(current)) {
      map_.add_observation(loop_point, current, keypoint);
    }
  }
  std::vector<MapPointId> loop_points;
  for (KeyFrameId id : neighbourhood(map_, candidate.keyframe)) {
    for (MapPointId point : detail::points_of(map_, id)) loop_points.push_back(point);
  }
  std::sort(loop_points.begin(), loop_points.end());
  loop_points.erase(std::unique(loop_points.begin(), loop_points.end()), loop_points.end());
  for (const auto& [id, pose] : correction.corrected) {
    if (map_.has_keyframe(id)) detail::fuse_into(map_, camera_, id, loop_points);
  }
  std::vector<std::pair<KeyFrameId, KeyFrameId>> new_links;
  for (const auto& [id, pose] : correction.corrected) {
    if (!map_.has_keyframe(id)) continue;
    for (MapPointId point : detail::points_of(map_, id)) {
      map_.update_descriptor(point);
      map_.update_normal_and_depth(point);
    }
    map_.update_covisibility(id);
    for (const auto& [other, shared] : map_.keyframe(id).covisibility) {
      if (!correction.corrected.count(other) && !links_before[id].count(other)) new_links.emplace_back(id, other);
    }
  }
  return new_links;
}

void LoopCloser::build_essential_graph(KeyFrameId current, const Candidate& candidate,
                                       const std::vector<std::pair<KeyFrameId, KeyFrameId>>& new_links,
                                       Correction& correction) {
  // Nodes start at the corrected poses; odometry edges (spanning tree, strong covisibility, earlier loops)
  // keep the relative poses from before the correction, the new loop links the corrected ones.
  PoseGraphProblem& graph = correction.graph;
  for (const auto& [id, keyframe] : map_.keyframes()) {
    correction.node[id] = graph.nodes.size();
    correction.node_ids.push_back(id);
    const auto c = correction.corrected.find(id);
    graph.nodes.push_back({c != correction.corrected.end() ? c->second : similarity_of(keyframe.T_camera_world),
                           id == candidate.keyframe});
  }
  const auto& node = correction.node;
  const auto measured_before = [&](KeyFrameId i, KeyFrameId j) {
    return correction.before.at(i) * correction.before.at(j).inverse();
  };
  std::set<std::pair<KeyFrameId, KeyFrameId>> joined;
  const auto add_edge = [&](KeyFrameId i, KeyFrameId j, const Sim3d& S_ij) {
    if (i == j || !node.count(i) || !node.count(j)) return;
    if (!joined.insert(std::minmax(i, j)).second) return;
    graph.edges.push_back({node.at(i), node.at(j), S_ij, 1.0});
  };
  for (const auto& [i, j] : new_links) {
    if (!node.count(i) || !node.count(j)) continue;
    add_edge(i, j, graph.nodes[node.at(i)].S_camera_world * graph.nodes[node.at(j)].S_camera_world.inverse());
  }
  for (const auto& [i, j] : loop_edges_) {
    if (i == current && j == candidate.keyframe) {
      add_edge(i, j, candidate.S_current_loop);
    } else if (node.count(i) && node.count(j)) {
      add_edge(i, j, measured_before(i, j));
    }
  }
  for (const auto& [id, keyframe] : map_.keyframes()) {
    if (keyframe.has_parent && map_.has_keyframe(keyframe.parent)) {
      add_edge(id, keyframe.parent, measured_before(id, keyframe.parent));
    }
    for (const auto& [other, shared] : keyframe.covisibility) {
      if (shared >= options_.essential_min_shared && other < id) add_edge(id, other, measured_before(id, other));
    }
  }
  for (const PoseGraphNode& n : graph.nodes) correction.start.push_back(n.S_camera_world);
  correction.first_new_keyframe = map_.keyframes().rbegin()->first + 1;
  correction.first_new_point = map_.points().empty() ? 0 : map_.points().rbegin()->first + 1;
  correction.generation = map_.generation();
}

void LoopCloser::apply_essential_graph(const Correction& correction) {
  // Keyframes take their optimised poses and every point follows the keyframe it is anchored to; what was
  // made while the graph solved follows its parent keyframe and its reference keyframe.
  const PoseGraphProblem& graph = correction.graph;
  const std::map<KeyFrameId, SE3d> solving = keyframe_poses(map_);
  std::vector<std::pair<MapPointId, Eigen::Vector3d>> moved;
  for (auto it = map_.points().begin(); it != map_.points().lower_bound(correction.first_new_point); ++it) {
    const auto& [id, point] = *it;
    const auto by = correction.corrected_by.find(id);
    const std::optional<KeyFrameId> anchor = by != correction.corrected_by.end() && map_.has_keyframe(by->second)
                                                 ? std::optional<KeyFrameId>(by->second)
                                                 : map_.reference_keyframe(point);
    if (!anchor) continue;
    const auto n = correction.node.find(*anchor);
    // Only the mapper's thread, which waits for this, removes keyframes: a point the graph held keeps an
    // anchor the graph holds.
    if (n == correction.node.end()) continue;
    moved.emplace_back(id, graph.nodes[n->second].S_camera_world.inverse() *
                               (correction.start[n->second] * point.position_world));
  }
  for (const auto& [id, position] : moved) {
    map_.point(id).position_world = position;
    map_.update_normal_and_depth(id);
  }
  for (std::size_t n = 0; n < correction.node_ids.size(); ++n) {
    if (map_.has_keyframe(correction.node_ids[n])) {
      map_.keyframe(correction.node_ids[n]).T_camera_world = rigid_of(graph.nodes[n].S_camera_world);
    }
  }
  // Not the node's own scale: a keyframe's points mostly follow the older keyframes they are anchored to,
  // whose scale can differ from its own by a fifth next to the loop, and frames near it see those points.
  settle(solving, correction.first_new_keyframe, correction.first_new_point, correction.depths_before);
}

void LoopCloser::settle(const std::map<KeyFrameId, SE3d>& before, KeyFrameId first_new_keyframe,
                        MapPointId first_new_point, const std::map<KeyFrameId, double>& depths_before) {
  map_.carry_along_correction(before, first_new_keyframe, first_new_point);
  map_.follow_scale_change(depths_before);
  if (on_correction_) on_correction_(map_);
}

void LoopCloser::start_global_ba() {
  auto global = std::make_unique<GlobalBundle>();
  {
    std::lock_guard lock(map_.mutex());
    if (map_.keyframe_count() < 2) return;
    global->bundle = detail::build_global_bundle(map_, camera_);
    global->closure = closures_.size() - 1;
    global->first_new_keyframe = map_.keyframes().rbegin()->first + 1;
    global->first_new_point = map_.points().empty() ? 0 : map_.points().rbegin()->first + 1;
    global->generation = map_.generation();
  }
  if (!background_global_ba_) {
    global->summary = backend_.optimize_global(global->bundle.problem);
    std::lock_guard lock(map_.mutex());
    merge(*global);
    return;
  }
  global_ = std::move(global);
  global_solved_ = false;
  global_thread_ = std::thread([this, job = global_.get()] {
    try {
      job->summary = backend_.optimize_global(job->bundle.problem);
    } catch (...) {
      job->error = std::current_exception();
    }
    global_solved_ = true;
  });
}

void LoopCloser::merge_global_ba(bool wait) {
  if (!global_ || (!wait && !global_solved_)) return;
  global_thread_.join();
  const std::unique_ptr<GlobalBundle> global = std::move(global_);
  if (global->error) std::rethrow_exception(global->error);
  std::lock_guard lock(map_.mutex());
  merge(*global);
}

void LoopCloser::merge(const GlobalBundle& global) {
  // The map was cleared (set aside, or a young map reset) while the problem solved: its keyframes are gone.
  if (global.generation != map_.generation()) return;
  const std::map<KeyFrameId, SE3d> before = keyframe_poses(map_);
  const std::map<KeyFrameId, double> depths_before = map_.median_depths();
  detail::apply_bundle(map_, global.bundle, global.summary);
  closures_[global.closure].global_ba = global.summary.usable;
  if (!global.summary.usable) return;
  settle(before, global.first_new_keyframe, global.first_new_point, depths_before);
}

}  // namespace maskslam
