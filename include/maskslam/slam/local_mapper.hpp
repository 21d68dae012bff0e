#pragma once

#include <atomic>
#include <functional>
#include <mutex>
#include <optional>
#include <stop_token>
#include <vector>

#include "maskslam/geometry/camera.hpp"
#include "maskslam/slam/backend_ref.hpp"
#include "maskslam/slam/frame.hpp"
#include "maskslam/slam/map.hpp"
#include "maskslam/slam/system_options.hpp"

namespace maskslam {

/// ORB-SLAM2-style local mapping of one new keyframe: observations of its tracked points, culling of young
/// points that are rarely found, triangulation of new points with covisible keyframes, fusion of duplicate
/// points, local bundle adjustment over the covisibility window and culling of redundant keyframes.
///
/// Each step takes map.mutex() itself. The epipolar search of each keyframe pair and the bundle adjustment
/// run with the mutex released (what they read is copied out, and the result written back for the points
/// and keyframes that still exist), so the tracker keeps running while the mapper works.
class LocalMapper {
 public:
  /// Called, with the map locked, just before a keyframe is culled; the tracker re-anchors the frames
  /// whose poses were stored relative to it.
  using CullCallback = std::function<void(const KeyFrame& culled, const Map& map)>;

  LocalMapper(Map& map, const PinholeCamera& camera, const MapperOptions& options, BackendRef backend);

  /// Turns the frame into a keyframe of the map (its tracked points observed by it), with the map locked by
  /// the caller. Quick: the tracker calls it inline so the new keyframe is its reference at once.
  KeyFrameId insert_keyframe(const Frame& frame);
  /// The mapping proper of an inserted keyframe, what runs on the mapper thread: add_new_points, then
  /// refine_around.
  void map_keyframe(KeyFrameId keyframe);
  /// Culling of young points, triangulation of new ones with covisible keyframes and fusion of duplicates:
  /// the part of mapping the tracker needs before it goes on past the keyframe.
  void add_new_points(KeyFrameId keyframe);
  /// Local bundle adjustment over the covisibility window and culling of redundant keyframes. Once `stop` is
  /// requested the bundle adjustment gives way (ends early, or is skipped if it has not begun); culling still runs.
  void refine_around(KeyFrameId keyframe, const std::stop_token& stop = {});
  /// Global bundle adjustment over every keyframe and point (the first keyframe fixed).
  void optimize_global();

  void set_cull_callback(CullCallback callback) { on_cull_ = std::move(callback); }
  /// Keyframes and points removed by culling so far; safe to read from any thread while the mapper runs.
  int culled_keyframes() const { return culled_keyframes_.load(std::memory_order_relaxed); }
  int culled_points() const { return culled_points_.load(std::memory_order_relaxed); }

 private:
  void cull_recent_points(KeyFrameId current);
  struct EpipolarPair;
  struct PairMatch;
  /// With the map locked by `lock`, which it releases while each keyframe pair is searched.
  void triangulate_new_points(KeyFrameId current, std::unique_lock<std::mutex>& lock);
  std::optional<EpipolarPair> epipolar_pair(KeyFrameId current, KeyFrameId neighbour) const;
  std::vector<PairMatch> match_epipolar(const EpipolarPair& pair) const;
  void add_triangulated(KeyFrameId current, const EpipolarPair& pair, const std::vector<PairMatch>& matches);
  void fuse_duplicates(KeyFrameId current);
  void local_bundle_adjustment(KeyFrameId current, const std::stop_token& stop);
  void cull_redundant_keyframes(KeyFrameId current);

  Map& map_;
  PinholeCamera camera_;
  MapperOptions options_;
  BackendRef backend_;
  CullCallback on_cull_;
  /// Points created by triangulation, still on probation.
  std::vector<MapPointId> recent_points_;
  std::atomic<int> culled_keyframes_ = 0;
  std::atomic<int> culled_points_ = 0;
};

}  // namespace maskslam
