#include "maskslam/slam/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "maskslam/slam/map_bundle.hpp"
#include "maskslam/error.hpp"
#include "maskslam/geometry/pnp.hpp"
#include "maskslam/geometry/two_view.hpp"
#include "maskslam/slam/projection.hpp"

namespace maskslam {
namespace {

constexpr std::size_t kLocalNeighbours = 10;

std::string two_view_failure(const TwoViewResult& two_view, std::size_t matches) {
  // The counts let a user tell a still camera (most matches still), repeated texture (few inliers) and a
  // short baseline (little parallax) apart.
  char counts[160];
  std::snprintf(counts, sizeof counts, " (%zu matches, %.0f %% of them still, %d homography and %d fundamental inliers",
                matches, 100.0 * two_view.still_share, two_view.inliers_homography, two_view.inliers_fundamental);
  std::string why = std::string("two-view reconstruction: ") + to_string(two_view.status) + counts;
  if (two_view.status == TwoViewStatus::LowParallax) {
    char parallax[48];
    std::snprintf(parallax, sizeof parallax, ", %.2f of %.2f degrees", two_view.parallax_deg,
                  TwoViewOptions{}.min_parallax_deg);
    why += parallax;
  }
  return why + ")";
}

}  // namespace

Tracker::Tracker(Map& map, const PinholeCamera& camera, const SystemOptions& config, BackendRef backend)
    : map_(map), camera_(camera), options_(config), backend_(backend) {
  if (map_.vocabulary() == nullptr) throw InputError("Tracker: the map has no vocabulary to relocalise with");
}

double Tracker::scale(int octave) const { return std::pow(map_.scale_factor(), octave); }

void Tracker::reset() {
  state_ = TrackingState::Initializing;
  init_reference_.reset();
  init_expected_.clear();
  last_frame_.reset();
  velocity_.reset();
  initialization_frame_.reset();
  frames_lost_ = 0;
  lost_since_.reset();
  most_tracked_since_keyframe_ = 0;
  std::lock_guard lock(records_mutex_);
  records_.clear();
}

void Tracker::set_map_aside() {
  SetAsideMap aside;
  aside.trajectory = trajectory_locked();
  aside.keyframe_trajectory = map_.keyframe_trajectory();
  aside.keyframes = map_.keyframe_count();
  aside.points = map_.point_count();
  {
    std::lock_guard lock(records_mutex_);
    set_aside_.push_back(std::move(aside));
  }
  map_.clear();
  reset();
}

std::vector<SetAsideMap> Tracker::set_aside_maps() const {
  std::lock_guard lock(records_mutex_);
  return set_aside_;
}

void Tracker::start_in_loaded_map(bool fixed) {
  reset();
  state_ = TrackingState::Lost;
  loaded_map_ = true;
  map_fixed_ = fixed;
}

TrackResult Tracker::track(Frame& frame, bool mapper_idle, const KeyframeInserter& insert) {
  TrackResult result;
  result.keypoints_extracted = frame.extracted;
  result.keypoints_rejected = frame.rejected;
  frame.map_points.assign(frame.size(), kNoMapPoint);
  frame.outlier.assign(frame.size(), false);
  frame.has_pose = false;

  if (state_ == TrackingState::Initializing) {
    TrackResult init = initialize(frame);
    init.keypoints_extracted = result.keypoints_extracted;
    init.keypoints_rejected = result.keypoints_rejected;
    return init;
  }

  std::unique_lock lock(map_.mutex());
  bool tracked = false;
  bool relocalized = false;
  if (state_ == TrackingState::Ok) {
    if (velocity_ && frame.index > last_relocalization_frame_ + 1) tracked = track_with_motion_model(frame);
    if (!tracked) tracked = track_reference_keyframe(frame);
    // Right after a relocalisation there is no velocity, and the reference keyframe may be an old one seen
    // from elsewhere: on the 3,000-frame driving run about half the relocalisations were followed by a lost
    // frame that the next frame's relocalisation recovered. Relocalising at once keeps that frame.
    if (!tracked) relocalized = tracked = relocalize(frame);
    if (!tracked) result.reason = "neither the motion model, the reference keyframe nor relocalisation gave a pose";
  } else {
    relocalized = tracked = relocalize(frame);
    if (!tracked) result.reason = "relocalisation found no keyframe that explains the frame";
  }
  if (tracked) {
    const float radius = relocalized ? options_.tracker.relocalised_local_map_radius : options_.tracker.local_map_radius;
    const int needed = relocalized ? options_.tracker.min_relocalised_inliers : options_.tracker.min_local_map_inliers;
    tracked = track_local_map(frame, radius, needed, result);
    if (!tracked) result.reason = "too few inliers against the local map";
  }
  if (frame.size() == 0) result.reason = "no keypoints left after rejection";

  if (!tracked) {
    state_ = TrackingState::Lost;
    result.state = TrackingState::Lost;
    velocity_.reset();
    ++frames_lost_;
    if (!lost_since_) lost_since_ = frame.timestamp;
    const double lost_for = frame.timestamp - *lost_since_;
    const double give_up = options_.tracker.new_map_after_lost_seconds;
    if (loaded_map_) return result;
    if (map_.keyframe_count() <= std::size_t(options_.tracker.reset_when_lost_below_keyframes)) {
      // Reset under the map lock: a loop correction on the mapper's thread reads last_frame_ and velocity_.
      map_.clear();
      reset();
      result.reason += "; the young map was reset and initialisation restarts";
    } else if (give_up > 0 && lost_for >= give_up) {
      char seconds[32];
      std::snprintf(seconds, sizeof seconds, "%.1f", lost_for);
      result.reason += std::string("; relocalisation failed for ") + seconds +
                       " s: the map is set aside and a new one starts";
      result.new_map = true;
      set_map_aside();
    }
    return result;
  }

  if (relocalized) last_relocalization_frame_ = frame.index;
  if (!initialization_frame_) initialization_frame_ = frame.index;
  state_ = TrackingState::Ok;
  frames_lost_ = 0;
  lost_since_.reset();
  frame.has_pose = true;
  if (last_frame_ && last_frame_->has_pose) velocity_ = frame.T_camera_world * last_frame_->T_camera_world.inverse();
  {
    std::lock_guard records_lock(records_mutex_);
    const KeyFrame& reference = map_.keyframe(reference_keyframe_);
    records_.push_back({frame.timestamp, reference_keyframe_, frame.T_camera_world * reference.T_camera_world.inverse(),
                        reference.geometry_scale});
  }
  result.state = TrackingState::Ok;
  result.T_world_camera = frame.T_camera_world.inverse();
  result.tracked_points = frame.matched_inliers();
  result.median_depth = map_.median_depth(frame.T_camera_world, frame.inlier_points());
  const KeyframeNeed need = map_fixed_ ? KeyframeNeed::None : need_keyframe(frame, mapper_idle);
  result.new_keyframe = need == KeyframeNeed::Now;
  result.keyframe_deferred = need == KeyframeNeed::WhenMapperFree;
  most_tracked_since_keyframe_ = std::max(most_tracked_since_keyframe_, result.tracked_points);
  discard_outliers(frame);
  last_frame_ = frame;
  if (result.new_keyframe) {
    result.keyframe = insert(frame);
    keyframe_inserted(*result.keyframe);
  }
  return result;
}

void Tracker::keyframe_inserted(KeyFrameId id) {
  reference_keyframe_ = id;
  most_tracked_since_keyframe_ = 0;
  if (!last_frame_) return;
  last_keyframe_frame_ = last_frame_->index;
  // The frame became that keyframe: stored as the keyframe itself, it takes every later correction of the
  // keyframe's pose exactly, where an offset from an older keyframe would not.
  std::lock_guard lock(records_mutex_);
  if (!records_.empty() && records_.back().timestamp == last_frame_->timestamp) {
    records_.back() = {last_frame_->timestamp, id, SE3d(), map_.keyframe(id).geometry_scale};
  }
}

TrackResult Tracker::initialize(Frame& frame) {
  const TrackerOptions& options = options_.tracker;
  TrackResult result;
  if (frame.size() < std::size_t(options.init_min_keypoints)) {
    init_reference_.reset();
    result.reason = "too few keypoints for initialisation (" + std::to_string(frame.size()) + " of " +
                    std::to_string(options.init_min_keypoints) + ")";
    return result;
  }
  if (!init_reference_) return restart_initialisation(frame, "waiting for a second frame");

  const std::vector<cv::DMatch> matches = match_initialisation_reference(frame);
  if (matches.size() < std::size_t(options.init_min_matches)) {
    return restart_initialisation(frame, "too few matches with the initialisation reference (" +
                                             std::to_string(matches.size()) + " of " +
                                             std::to_string(options.init_min_matches) + ")");
  }
  std::vector<Eigen::Vector2d> x1, x2;
  for (const cv::DMatch& m : matches) {
    x1.push_back(init_reference_->normalized[std::size_t(m.queryIdx)]);
    x2.push_back(frame.normalized[std::size_t(m.trainIdx)]);
  }
  const TwoViewResult two_view =
      reconstruct_two_view(x1, x2, TwoViewOptions::for_camera(camera_, options.init_pixel_sigma));
  if (!two_view.success()) {
    const std::string why = two_view_failure(two_view, matches.size());
    // Matches that fit no motion mean the reference went stale (or moving objects dominate): start again from
    // this frame. Every other failure keeps the reference, so the baseline can grow.
    if (two_view.status == TwoViewStatus::TooFewInliers) return restart_initialisation(frame, why);
    result.reason = why;
    return result;
  }

  std::unique_lock lock(map_.mutex());
  if (std::string failure = build_initial_map(frame, matches, two_view); !failure.empty()) {
    map_.clear();
    lock.unlock();
    restart_initialisation(frame, "");
    result.reason = std::move(failure);
    return result;
  }
  result.state = TrackingState::Ok;
  result.T_world_camera = frame.T_camera_world.inverse();
  result.tracked_points = frame.matched_inliers();
  return result;
}

TrackResult Tracker::restart_initialisation(const Frame& frame, std::string why) {
  if (frame.size() >= std::size_t(options_.tracker.init_min_keypoints)) {
    init_reference_ = frame;
    init_expected_.clear();
    for (const cv::KeyPoint& kp : frame.keypoints) init_expected_.push_back(kp.pt);
  } else {
    init_reference_.reset();
  }
  TrackResult result;
  result.reason = std::move(why);
  return result;
}

std::vector<cv::DMatch> Tracker::match_initialisation_reference(const Frame& frame) {
  const TrackerOptions& options = options_.tracker;
  const Frame& reference = *init_reference_;
  MatcherOptions match_options;
  match_options.max_distance = detail::kStrictDistance;
  match_options.ratio = options.init_match_ratio;
  std::vector<cv::DMatch> matches = match_in_window(reference.features(), init_expected_, frame.features(), frame.grid,
                                                    options.init_search_radius, match_options);
  std::erase_if(matches, [&](const cv::DMatch& m) {
    return reference.keypoints[std::size_t(m.queryIdx)].octave > options.init_max_octave ||
           frame.keypoints[std::size_t(m.trainIdx)].octave > options.init_max_octave;
  });
  if (matches.size() < std::size_t(options.init_min_matches)) return matches;
  // The window follows each reference keypoint to where it was last matched (as ORB-SLAM does): around the
  // reference position alone, a camera that keeps moving soon matches only repeated texture.
  for (const cv::DMatch& m : matches) init_expected_[std::size_t(m.queryIdx)] = frame.keypoints[std::size_t(m.trainIdx)].pt;
  return matches;
}

std::string Tracker::build_initial_map(Frame& frame, const std::vector<cv::DMatch>& matches,
                                       const TwoViewResult& two_view) {
  const TrackerOptions& options = options_.tracker;
  Frame& reference = *init_reference_;
  reference.T_camera_world = SE3d();
  frame.T_camera_world = two_view.T_camera2_camera1;
  reference.map_points.assign(reference.size(), kNoMapPoint);
  reference.outlier.assign(reference.size(), false);
  const KeyFrameId first = map_.add_keyframe(make_keyframe(reference));
  const KeyFrameId second = map_.add_keyframe(make_keyframe(frame));
  for (std::size_t i = 0; i < matches.size(); ++i) {
    if (!two_view.triangulated[i]) continue;
    const MapPointId point = map_.add_map_point(two_view.points_camera1[i], first);
    map_.add_observation(point, first, matches[i].queryIdx);
    map_.add_observation(point, second, matches[i].trainIdx);
    map_.update_descriptor(point);
    map_.update_normal_and_depth(point);
  }
  map_.update_covisibility(first);
  map_.update_covisibility(second);

  detail::MapBundle bundle = detail::build_bundle(map_, camera_, {first, second}, {first});
  detail::apply_bundle(map_, bundle, backend_.optimize_global(bundle.problem));

  const double median_depth = map_.median_depth(first);
  const int tracked_second = map_.keyframe(second).tracked_map_points();
  if (median_depth == 0.0 || tracked_second < options.init_min_points) {
    return "initialisation kept too few points after bundle adjustment (" + std::to_string(tracked_second) + ")";
  }
  if (!(median_depth > 0)) return "initialisation produced a negative median depth";
  // Monocular scale is arbitrary: fix it so the first keyframe's median depth is init_median_depth.
  const double s = options.init_median_depth / median_depth;
  map_.keyframe(second).T_camera_world.translation() *= s;
  for (const auto& [id, point] : map_.points()) map_.point(id).position_world = point.position_world * s;
  for (const auto& [id, point] : map_.points()) map_.update_normal_and_depth(id);

  frame.T_camera_world = map_.keyframe(second).T_camera_world;
  frame.map_points = map_.keyframe(second).map_points;
  frame.outlier.assign(frame.size(), false);
  frame.has_pose = true;
  reference_keyframe_ = second;
  last_keyframe_frame_ = frame.index;
  state_ = TrackingState::Ok;
  initialization_frame_ = frame.index;
  {
    std::lock_guard records_lock(records_mutex_);
    records_.push_back({reference.timestamp, first, SE3d(), map_.keyframe(first).geometry_scale});
    records_.push_back({frame.timestamp, second, SE3d(), map_.keyframe(second).geometry_scale});
  }
  velocity_.reset();
  init_reference_.reset();
  last_frame_ = frame;
  return {};
}

int Tracker::optimize_pose(Frame& frame) {
  PoseProblem problem;
  problem.camera = camera_;
  problem.T_camera_world = frame.T_camera_world;
  std::vector<std::size_t> keypoint_of;
  for (std::size_t i = 0; i < frame.size(); ++i) {
    const MapPointId point = frame.map_points[i];
    if (point == kNoMapPoint || !map_.has_point(point)) {
      frame.map_points[i] = kNoMapPoint;
      continue;
    }
    const cv::KeyPoint& kp = frame.keypoints[i];
    problem.observations.push_back({map_.point(point).position_world, Eigen::Vector2d(kp.pt.x, kp.pt.y),
                                    scale(kp.octave)});
    keypoint_of.push_back(i);
  }
  if (problem.observations.size() < 3) return 0;
  const PoseSummary summary = backend_.optimize_pose(problem);
  if (!summary.usable || !problem.T_camera_world.translation().allFinite()) return 0;
  frame.T_camera_world = problem.T_camera_world;
  int inliers = 0;
  for (std::size_t k = 0; k < keypoint_of.size(); ++k) {
    frame.outlier[keypoint_of[k]] = !summary.inlier[k];
    inliers += summary.inlier[k];
  }
  return inliers;
}

void Tracker::discard_outliers(Frame& frame) {
  for (std::size_t i = 0; i < frame.size(); ++i) {
    if (frame.outlier[i]) {
      frame.map_points[i] = kNoMapPoint;
      frame.outlier[i] = false;
    }
  }
}

bool Tracker::track_with_motion_model(Frame& frame) {
  const Frame& last = *last_frame_;
  frame.T_camera_world = *velocity_ * last.T_camera_world;
  std::vector<ProjectedPoint> projected;
  std::vector<MapPointId> points;
  for (std::size_t i = 0; i < last.size(); ++i) {
    const MapPointId point = last.map_points[i];
    if (point == kNoMapPoint || last.outlier[i] || !map_.has_point(point)) continue;
    const Eigen::Vector3d p_camera = frame.T_camera_world * map_.point(point).position_world;
    if (!(p_camera.z() > 0)) continue;
    const Eigen::Vector2d uv = camera_.project(p_camera);
    if (!camera_.in_image(uv)) continue;
    ProjectedPoint p;
    p.pixel = cv::Point2f(float(uv.x()), float(uv.y()));
    p.octave = last.keypoints[i].octave;
    p.radius = options_.tracker.motion_model_radius * float(scale(p.octave));
    p.angle = last.keypoints[i].angle;
    projected.push_back(p);
    points.push_back(point);
  }
  MatcherOptions options;
  options.max_distance = detail::kGuidedDistance;
  options.ratio = options_.tracker.motion_model_match_ratio;
  const cv::Mat descriptors = detail::stack_descriptors(map_, points);
  std::vector<cv::DMatch> matches = match_by_projection(projected, descriptors, frame.features(), frame.grid, options);
  if (matches.size() < 20) {
    for (ProjectedPoint& p : projected) p.radius *= 2.0f;
    matches = match_by_projection(projected, descriptors, frame.features(), frame.grid, options);
  }
  if (matches.size() < 20) return false;
  std::fill(frame.map_points.begin(), frame.map_points.end(), kNoMapPoint);
  for (const cv::DMatch& m : matches) frame.map_points[std::size_t(m.trainIdx)] = points[std::size_t(m.queryIdx)];
  const int inliers = optimize_pose(frame);
  discard_outliers(frame);
  return inliers >= options_.tracker.min_pose_inliers;
}

bool Tracker::track_reference_keyframe(Frame& frame) {
  if (!map_.has_keyframe(reference_keyframe_) || !last_frame_) return false;
  const KeyFrame& reference = map_.keyframe(reference_keyframe_);
  std::vector<cv::KeyPoint> keypoints;
  std::vector<MapPointId> points;
  cv::Mat descriptors;
  for (std::size_t i = 0; i < reference.keypoints.size(); ++i) {
    const MapPointId point = reference.map_points[i];
    if (point == kNoMapPoint || !map_.has_point(point)) continue;
    keypoints.push_back(reference.keypoints[i]);
    points.push_back(point);
    descriptors.push_back(reference.descriptors.row(int(i)));
  }
  MatcherOptions options;
  options.max_distance = detail::kStrictDistance;
  options.ratio = options_.tracker.reference_match_ratio;
  const std::vector<cv::DMatch> matches =
      match_brute_force(FeatureView(keypoints, descriptors), frame.features(), options);
  if (matches.size() < 15) return false;
  std::fill(frame.map_points.begin(), frame.map_points.end(), kNoMapPoint);
  for (const cv::DMatch& m : matches) frame.map_points[std::size_t(m.trainIdx)] = points[std::size_t(m.queryIdx)];
  frame.T_camera_world = last_frame_->T_camera_world;
  const int inliers = optimize_pose(frame);
  discard_outliers(frame);
  return inliers >= options_.tracker.min_pose_inliers;
}

bool Tracker::track_local_map(Frame& frame, float radius_factor, int min_inliers, TrackResult& result) {
  // Local keyframes: those sharing points with the frame, then their best neighbours.
  std::map<KeyFrameId, int> shared;
  for (std::size_t i = 0; i < frame.size(); ++i) {
    const MapPointId point = frame.map_points[i];
    if (point == kNoMapPoint || !map_.has_point(point)) continue;
    for (const auto& [keyframe, index] : map_.point(point).observations) ++shared[keyframe];
  }
  if (shared.empty()) return false;
  std::vector<std::pair<int, KeyFrameId>> ranked;
  for (const auto& [keyframe, count] : shared) ranked.emplace_back(count, keyframe);
  std::sort(ranked.begin(), ranked.end(),
            [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
  reference_keyframe_ = ranked.front().second;
  std::vector<KeyFrameId> local;
  std::set<KeyFrameId> in_local;
  for (const auto& [count, keyframe] : ranked) {
    if (local.size() >= kMaxLocalKeyframes) break;
    if (in_local.insert(keyframe).second) local.push_back(keyframe);
  }
  for (std::size_t k = 0, n = local.size(); k < n && local.size() < kMaxLocalKeyframes; ++k) {
    for (KeyFrameId neighbour : map_.best_covisible(local[k], kLocalNeighbours)) {
      if (local.size() >= kMaxLocalKeyframes) break;
      if (in_local.insert(neighbour).second) local.push_back(neighbour);
    }
  }
  result.local_keyframes = int(local.size());

  // Sorted vectors rather than std::set: 80 local keyframes hold tens of thousands of point references, and
  // the ascending order keeps the search order (and so the result) of the set.
  std::vector<MapPointId> already;
  for (MapPointId point : frame.map_points) {
    if (point != kNoMapPoint && map_.has_point(point)) {
      already.push_back(point);
      ++map_.point(point).visible;
    }
  }
  std::sort(already.begin(), already.end());
  std::vector<MapPointId> referenced;
  for (KeyFrameId keyframe : local) {
    for (MapPointId point : map_.keyframe(keyframe).map_points) {
      if (point != kNoMapPoint) referenced.push_back(point);
    }
  }
  std::sort(referenced.begin(), referenced.end());
  referenced.erase(std::unique(referenced.begin(), referenced.end()), referenced.end());
  std::vector<ProjectedPoint> projected;
  std::vector<MapPointId> points;
  for (MapPointId point : referenced) {
    if (std::binary_search(already.begin(), already.end(), point) || !map_.has_point(point)) continue;
    MapPoint& p = map_.point(point);
    const auto search = detail::project_for_search(map_, p, frame.T_camera_world, camera_, radius_factor);
    if (!search) continue;
    ++p.visible;
    projected.push_back(*search);
    points.push_back(point);
  }
  result.local_points_in_view = int(projected.size());
  if (!projected.empty()) {
    MatcherOptions options;
    options.max_distance = detail::kGuidedDistance;
    options.ratio = options_.tracker.local_map_match_ratio;
    options.check_orientation = false;
    const std::vector<cv::DMatch> matches =
        match_by_projection(projected, detail::stack_descriptors(map_, points), frame.features(), frame.grid, options);
    for (const cv::DMatch& m : matches) {
      MapPointId& slot = frame.map_points[std::size_t(m.trainIdx)];
      if (slot == kNoMapPoint) slot = points[std::size_t(m.queryIdx)];
    }
  }
  const int inliers = optimize_pose(frame);
  for (std::size_t i = 0; i < frame.size(); ++i) {
    if (frame.map_points[i] != kNoMapPoint && !frame.outlier[i]) ++map_.point(frame.map_points[i]).found;
  }
  return inliers >= min_inliers;
}

bool Tracker::relocalize(Frame& frame) {
  if (frame.size() < 30 || map_.keyframe_count() == 0) return false;
  struct Candidate {
    std::size_t with_points;
    KeyFrameId keyframe;
    std::vector<cv::DMatch> matches;
  };
  MatcherOptions options;
  options.max_distance = detail::kStrictDistance;
  options.ratio = options_.tracker.relocalisation_match_ratio;
  const auto matches_with_points = [&](const KeyFrame& keyframe, const FeatureView& view) {
    Candidate candidate{0, keyframe.id,
                        match_brute_force(FeatureView(keyframe.keypoints, keyframe.descriptors), view, options)};
    for (const cv::DMatch& m : candidate.matches) {
      candidate.with_points += keyframe.map_points[std::size_t(m.queryIdx)] != kNoMapPoint;
    }
    return candidate;
  };
  // Scanning every keyframe for matches cost 185 ms per lost frame with 500 keyframes (docs/performance.md),
  // so the keyframe database proposes the places that share the frame's words, and only those are matched.
  const BowVector bow = map_.vocabulary()->transform(frame.descriptors);
  const std::vector<PlaceCandidate> places = map_.database().relocalisation_candidates(
      bow, [&](KeyFrameId id) { return map_.best_covisible(id, kPlaceGroupSize); });
  constexpr std::size_t kFullyMatched = 10;
  std::vector<Candidate> candidates;
  for (std::size_t k = 0; k < places.size() && k < kFullyMatched; ++k) {
    Candidate candidate = matches_with_points(map_.keyframe(places[k].keyframe), frame.features());
    if (candidate.with_points >= 15) candidates.push_back(std::move(candidate));
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    return a.with_points != b.with_points ? a.with_points > b.with_points : a.keyframe < b.keyframe;
  });
  constexpr std::size_t kMaxCandidates = 5;
  for (std::size_t c = 0; c < candidates.size() && c < kMaxCandidates; ++c) {
    const KeyFrame& keyframe = map_.keyframe(candidates[c].keyframe);
    const std::vector<cv::DMatch>& matches = candidates[c].matches;
    std::vector<Eigen::Vector3d> points_world;
    std::vector<Eigen::Vector2d> observed;
    std::vector<std::pair<int, MapPointId>> correspondences;
    for (const cv::DMatch& m : matches) {
      const MapPointId point = keyframe.map_points[std::size_t(m.queryIdx)];
      if (point == kNoMapPoint || !map_.has_point(point)) continue;
      points_world.push_back(map_.point(point).position_world);
      observed.push_back(frame.normalized[std::size_t(m.trainIdx)]);
      correspondences.emplace_back(m.trainIdx, point);
    }
    const PnpResult pnp = solve_pnp_ransac(points_world, observed, PnpOptions::for_camera(camera_));
    if (!pnp.success()) continue;
    std::fill(frame.map_points.begin(), frame.map_points.end(), kNoMapPoint);
    std::fill(frame.outlier.begin(), frame.outlier.end(), false);
    for (std::size_t k = 0; k < correspondences.size(); ++k) {
      if (pnp.inliers[k]) frame.map_points[std::size_t(correspondences[k].first)] = correspondences[k].second;
    }
    frame.T_camera_world = pnp.T_camera_world;
    const int inliers = optimize_pose(frame);
    discard_outliers(frame);
    if (inliers >= options_.tracker.min_pose_inliers) return true;
  }
  std::fill(frame.map_points.begin(), frame.map_points.end(), kNoMapPoint);
  return false;
}

Tracker::KeyframeNeed Tracker::need_keyframe(const Frame& frame, bool mapper_idle) const {
  const TrackerOptions& options = options_.tracker;
  const int max_frames = options.max_frames_between_keyframes > 0 ? options.max_frames_between_keyframes
                                                                  : std::max(1, int(std::lround(options_.fps)));
  if (frame.index < last_relocalization_frame_ + std::uint64_t(max_frames) &&
      map_.keyframe_count() > std::size_t(max_frames)) {
    return KeyframeNeed::None;
  }
  if (!map_.has_keyframe(reference_keyframe_)) return KeyframeNeed::Now;
  const std::size_t min_observations = map_.keyframe_count() <= 2 ? 2 : 3;
  int reference_points = 0;
  for (MapPointId point : map_.keyframe(reference_keyframe_).map_points) {
    if (point != kNoMapPoint && map_.has_point(point) && map_.point(point).observations.size() >= min_observations) {
      ++reference_points;
    }
  }
  const int tracked = frame.matched_inliers();
  const bool running_out = tracked < options.falling_keyframe_ratio * most_tracked_since_keyframe_ ||
                           tracked < options.scarce_keyframe_tracked;
  const bool urgent = running_out || tracked < options.urgent_keyframe_ratio * reference_points;
  const auto spacing = std::uint64_t(std::max(0, options.min_frames_between_keyframes));
  if (!urgent && frame.index < last_keyframe_frame_ + spacing) {
    return KeyframeNeed::None;
  }
  const bool timeout = frame.index >= last_keyframe_frame_ + std::uint64_t(max_frames);
  const bool weak = (running_out || tracked < options.keyframe_tracked_ratio * reference_points) &&
                    tracked > options.min_keyframe_tracked;
  if (!weak) return KeyframeNeed::None;
  if (!running_out && options.redundant_keyframe_skip_ratio > 0 && revisiting(frame) &&
      redundant_tracked(frame) > options.redundant_keyframe_skip_ratio * tracked) {
    return KeyframeNeed::None;
  }
  return timeout || mapper_idle ? KeyframeNeed::Now : KeyframeNeed::WhenMapperFree;
}

bool Tracker::revisiting(const Frame& frame) const {
  std::vector<KeyFrameId> ages;
  for (std::size_t i = 0; i < frame.size(); ++i) {
    const MapPointId point = frame.map_points[i];
    if (point != kNoMapPoint && !frame.outlier[i] && map_.has_point(point)) {
      ages.push_back(map_.next_keyframe_id() - map_.point(point).first_keyframe);
    }
  }
  if (ages.empty()) return false;
  const auto median = ages.begin() + std::ptrdiff_t(ages.size() / 2);
  std::nth_element(ages.begin(), median, ages.end());
  return *median > KeyFrameId(options_.mapper.local_window);
}

int Tracker::redundant_tracked(const Frame& frame) const {
  int redundant = 0;
  for (std::size_t i = 0; i < frame.size(); ++i) {
    const MapPointId point = frame.map_points[i];
    if (point == kNoMapPoint || frame.outlier[i] || !map_.has_point(point)) continue;
    redundant += map_.seen_at_scale(map_.point(point), frame.keypoints[i].octave);
  }
  return redundant;
}

SE3d Tracker::offset_now(const FrameRecord& record, const KeyFrame& reference) {
  SE3d offset = record.T_camera_reference;
  offset.translation() *= reference.geometry_scale / record.reference_scale;
  return offset;
}

void Tracker::reanchor(const KeyFrame& culled, const Map& map) {
  if (!culled.has_parent || !map.has_keyframe(culled.parent)) return;
  const KeyFrame& parent = map.keyframe(culled.parent);
  const SE3d T_culled_parent = culled.T_camera_world * parent.T_camera_world.inverse();
  std::lock_guard lock(records_mutex_);
  for (FrameRecord& record : records_) {
    if (record.reference != culled.id) continue;
    record.T_camera_reference = offset_now(record, culled) * T_culled_parent;
    record.reference = culled.parent;
    record.reference_scale = parent.geometry_scale;
  }
  if (reference_keyframe_ == culled.id) reference_keyframe_ = culled.parent;
}

void Tracker::follow_map(const Map& map) {
  if (!last_frame_ || !last_frame_->has_pose) return;
  std::lock_guard lock(records_mutex_);
  if (records_.empty() || records_.back().timestamp != last_frame_->timestamp) return;
  FrameRecord& record = records_.back();
  if (!map.has_keyframe(record.reference)) return;
  const KeyFrame& reference = map.keyframe(record.reference);
  // The last record is rebased so that a later correction scales the velocity by its own change only; the
  // other records take the scale when they are read (offset_now).
  if (velocity_) velocity_->translation() *= reference.geometry_scale / record.reference_scale;
  record.T_camera_reference = offset_now(record, reference);
  record.reference_scale = reference.geometry_scale;
  last_frame_->T_camera_world = record.T_camera_reference * reference.T_camera_world;
}

Trajectory Tracker::trajectory() const {
  std::lock_guard map_lock(map_.mutex());
  return trajectory_locked();
}

Trajectory Tracker::trajectory_locked() const {
  std::lock_guard lock(records_mutex_);
  Trajectory trajectory;
  trajectory.reserve(records_.size());
  for (const FrameRecord& record : records_) {
    if (!map_.has_keyframe(record.reference)) continue;
    const KeyFrame& reference = map_.keyframe(record.reference);
    const SE3d T_camera_world = offset_now(record, reference) * reference.T_camera_world;
    trajectory.push_back({record.timestamp, T_camera_world.inverse()});
  }
  return trajectory;
}

}  // namespace maskslam
