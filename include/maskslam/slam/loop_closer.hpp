#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <thread>
#include <utility>
#include <vector>

#include "maskslam/geometry/camera.hpp"
#include "maskslam/geometry/sim3.hpp"
#include "maskslam/slam/backend_ref.hpp"
#include "maskslam/slam/map.hpp"
#include "maskslam/slam/system_options.hpp"

namespace maskslam {

/// One closed loop: the keyframe that saw the old place again, the old keyframe it matched, and the
/// similarity between them that the correction applied.
struct LoopClosure {
  KeyFrameId current = 0;
  KeyFrameId loop = 0;
  /// The two keyframes' timestamps (seconds): when the old place was seen again, and first.
  double current_timestamp = 0.0;
  double loop_timestamp = 0.0;
  /// S_current_loop: loop-keyframe camera coordinates into the current keyframe's, before correction.
  /// Its scale is the scale drift accumulated around the loop.
  Sim3d S_current_loop;
  int sim3_inliers = 0;
  /// Matches of the loop neighbourhood's points in the current keyframe, the Sim3 inliers included.
  int loop_matches = 0;
  /// Pose-graph cost before and after, and whether the global bundle adjustment afterwards gave a usable
  /// solution (when it solves in the background: once it has been merged).
  double graph_initial_cost = 0.0;
  double graph_final_cost = 0.0;
  bool global_ba = false;
  /// How long the correction held the map locked (the tracker waits that long at most), and how long the
  /// pose graph solved with the map released.
  double locked_ms = 0.0;
  double graph_ms = 0.0;
};

/// ORB-SLAM2's loop closing, run on each keyframe after local mapping:
/// 1. Detection: the keyframe database proposes keyframes outside the current one's covisible neighbourhood
///    that look at least as alike as its weakest neighbour; a proposal counts once the groups (keyframe and
///    covisible neighbours) proposed for `consistency` consecutive keyframes overlap.
/// 2. Geometry: descriptor matches between the two keyframes' map points give a similarity by RANSAC and
///    reprojection refinement (geometry/sim3_solver.hpp); then the loop keyframe's neighbourhood is
///    projected into the current keyframe with it, and enough matches accept the loop.
/// 3. Correction: the current keyframe's neighbourhood and its points move by the similarity, duplicate
///    points on both sides of the loop are fused, the essential graph (spanning tree, loop edges, strong
///    covisibility) is optimised as a 7-DoF pose graph with the loop keyframe fixed, every point follows
///    its reference keyframe, and a global bundle adjustment finishes.
/// The map is locked for detection, verification and correction, and released while the essential graph
/// and the global bundle adjustment solve.
/// With `background_global_ba` that solve runs on a thread of its own, as ORB-SLAM2's does, so that local
/// mapping goes on meanwhile; the next process() (or finish()) merges the solution into the map that grew:
/// the keyframes made since follow their spanning-tree parents and the new points their reference
/// keyframes. Without it process() returns after the global bundle adjustment, which is repeatable.
class LoopCloser {
 public:
  /// Called, with the map locked, after the keyframes moved, so the tracker can move its last frame along.
  using CorrectionCallback = std::function<void(const Map& map)>;

  LoopCloser(Map& map, const PinholeCamera& camera, const LoopClosingOptions& options, BackendRef backend,
             bool background_global_ba = false);
  ~LoopCloser();
  LoopCloser(const LoopCloser&) = delete;
  LoopCloser& operator=(const LoopCloser&) = delete;

  /// Looks for a loop at the keyframe (already locally mapped) and closes it; returns whether it did.
  /// Does nothing when disabled or when the backend cannot solve pose graphs. Call it from one thread (the
  /// mapper's), which is also where a background global bundle adjustment is merged.
  bool process(KeyFrameId keyframe);
  /// Waits for a background global bundle adjustment and merges it; call once the mapper has stopped.
  void finish();

  void set_correction_callback(CorrectionCallback callback) { on_correction_ = std::move(callback); }
  /// Whether process() can close loops: enabled, and the backend solves pose graphs.
  bool active() const { return options_.enabled && backend_.optimizes_pose_graph(); }
  const std::vector<LoopClosure>& closures() const { return closures_; }
  /// The (current, loop) keyframes of every loop closed, those of a loaded map included.
  const std::vector<std::pair<KeyFrameId, KeyFrameId>>& loop_edges() const { return loop_edges_; }
  /// A loaded map's loop edges, kept in the essential graph of the loops closed from now on.
  void restore_loop_edges(std::vector<std::pair<KeyFrameId, KeyFrameId>> edges) { loop_edges_ = std::move(edges); }

 private:
  struct Group {
    std::set<KeyFrameId> keyframes;
    int consistency = 0;
  };
  struct Candidate {
    KeyFrameId keyframe = 0;
    Sim3d S_current_loop;
    int sim3_inliers = 0;
    /// (keypoint of the current keyframe, loop-side map point) for every accepted match.
    std::vector<std::pair<int, MapPointId>> matches;
  };

  /// Keyframes of old places consistent over the last keyframes, best group score first.
  std::vector<KeyFrameId> detect(KeyFrameId current);
  bool verify(KeyFrameId current, KeyFrameId loop, Candidate& candidate) const;
  struct Correction;
  /// Closes the loop with the map locked by `lock`, which it releases while the essential graph solves;
  /// nothing when the map was cleared meanwhile.
  std::optional<LoopClosure> correct(KeyFrameId current, const Candidate& candidate,
                                     std::unique_lock<std::mutex>& lock);
  void jump_to_loop(KeyFrameId current, const Candidate& candidate, Correction& correction);
  std::vector<std::pair<KeyFrameId, KeyFrameId>> fuse_loop(KeyFrameId current, const Candidate& candidate,
                                                           const Correction& correction);
  void build_essential_graph(KeyFrameId current, const Candidate& candidate,
                             const std::vector<std::pair<KeyFrameId, KeyFrameId>>& new_links, Correction& correction);
  void apply_essential_graph(const Correction& correction);
  /// After a correction, with the map locked: what was made meanwhile follows it (from the poses `before`),
  /// frames follow the change of scale, and the tracker is told.
  void settle(const std::map<KeyFrameId, SE3d>& before, KeyFrameId first_new_keyframe, MapPointId first_new_point,
              const std::map<KeyFrameId, double>& depths_before);
  struct GlobalBundle;
  /// Builds the global bundle adjustment of the closure just made and solves it, inline or in the
  /// background; the map must not be locked.
  void start_global_ba();
  /// Merges a background solution that has finished, or with `wait` the one running; locks the map itself.
  /// Rethrows what the solve threw.
  void merge_global_ba(bool wait);
  /// With the map locked: the solution into the map, and what was made meanwhile carried along.
  void merge(const GlobalBundle& global);

  Map& map_;
  PinholeCamera camera_;
  LoopClosingOptions options_;
  BackendRef backend_;
  CorrectionCallback on_correction_;
  std::vector<Group> groups_;
  /// Loop edges of the loops closed so far; they stay in every later essential graph.
  std::vector<std::pair<KeyFrameId, KeyFrameId>> loop_edges_;
  std::vector<LoopClosure> closures_;
  std::optional<KeyFrameId> last_loop_keyframe_;
  bool background_global_ba_;
  std::unique_ptr<GlobalBundle> global_;
  std::atomic<bool> global_solved_{false};
  std::thread global_thread_;
};

}  // namespace maskslam
