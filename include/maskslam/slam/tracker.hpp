#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "maskslam/geometry/camera.hpp"
#include "maskslam/geometry/two_view.hpp"
#include "maskslam/slam/backend_ref.hpp"
#include "maskslam/slam/frame.hpp"
#include "maskslam/slam/map.hpp"
#include "maskslam/slam/system_options.hpp"
#include "maskslam/slam/track_result.hpp"
#include "maskslam/trajectory.hpp"

namespace maskslam {

/// A map set aside when relocalisation kept failing (TrackerOptions::new_map_after_lost_seconds): its
/// tracked frames and keyframes as they were then, in that map's own frame and scale.
struct SetAsideMap {
  Trajectory trajectory;
  Trajectory keyframe_trajectory;
  std::size_t keyframes = 0;
  std::size_t points = 0;
};

/// Monocular tracking in the ORB-SLAM2 manner: two-view initialisation, then per frame a pose from the
/// constant-velocity model (or the reference keyframe, or relocalisation when lost), refined against the
/// local map, and the decision whether the frame becomes a keyframe.
///
/// Frame poses are stored relative to their reference keyframe, so that later bundle adjustment moves the
/// whole trajectory with the map (as ORB-SLAM does); trajectory() composes them with the current poses.
class Tracker {
 public:
  /// Local keyframes for local-map tracking: enough to cover the view, bounded so the cost stays flat.
  static constexpr std::size_t kMaxLocalKeyframes = 80;

  Tracker(Map& map, const PinholeCamera& camera, const SystemOptions& config, BackendRef backend);

  /// Makes a tracked frame a keyframe of the map and gives its id; called with the map locked.
  using KeyframeInserter = std::function<KeyFrameId(const Frame& frame)>;

  /// Tracks one frame. `mapper_idle` says whether the local mapper could take a keyframe now. When the
  /// frame is to become a keyframe (result.new_keyframe), `insert` makes it one under the same lock the
  /// frame was tracked with, so that no loop correction lands between the frame's pose and its keyframe;
  /// when the result says keyframe_deferred, the caller should make the mapper free soon.
  TrackResult track(Frame& frame, bool mapper_idle, const KeyframeInserter& insert);
  /// Re-anchors frames stored relative to a keyframe that is about to be culled (map locked by the caller).
  void reanchor(const KeyFrame& culled, const Map& map);
  /// After loop closing moved and rescaled the keyframes (map locked by the caller): the last frame and the
  /// velocity move along with the last frame's reference keyframe, so the motion model predicts from where
  /// the map now is. Stored frames take their reference keyframes' scale whenever they are read.
  void follow_map(const Map& map);

  /// The map was filled from a file before the first frame: the tracker starts Lost, relocalises, and
  /// never resets that map. With `fixed` (localisation) no frame becomes a keyframe either.
  void start_in_loaded_map(bool fixed);
  bool map_fixed() const { return map_fixed_; }

  TrackingState state() const { return state_; }
  /// Every frame tracked in the current map, T_world_camera, in timestamp order.
  Trajectory trajectory() const;
  /// The maps set aside so far, oldest first.
  std::vector<SetAsideMap> set_aside_maps() const;
  /// Set once initialisation succeeded: the index of the frame that completed it; in a loaded map, the
  /// first frame relocalised in it.
  std::optional<std::uint64_t> initialization_frame() const { return initialization_frame_; }
  /// Forgets the map-relative state after the map was cleared; initialisation starts again.
  void reset();

 private:
  struct FrameRecord {
    double timestamp = 0.0;
    KeyFrameId reference = 0;
    SE3d T_camera_reference;
    /// The reference keyframe's geometry_scale when T_camera_reference was stored.
    double reference_scale = 1.0;
  };
  /// The record's offset in the reference keyframe's present scale.
  static SE3d offset_now(const FrameRecord& record, const KeyFrame& reference);

  TrackResult initialize(Frame& frame);
  /// Makes `frame` the initialisation reference (or drops the reference if it has too few keypoints).
  TrackResult restart_initialisation(const Frame& frame, std::string why);
  /// Window matches of the reference's low-level keypoints in `frame`; moves the windows when there are enough.
  std::vector<cv::DMatch> match_initialisation_reference(const Frame& frame);
  /// The two-view map, bundle-adjusted and scaled, and tracking started from it (map locked); the reason when
  /// it keeps too few points, else empty.
  std::string build_initial_map(Frame& frame, const std::vector<cv::DMatch>& matches, const TwoViewResult& two_view);
  /// trajectory() with the map locked by the caller.
  Trajectory trajectory_locked() const;
  /// Keeps the current map's trajectories, clears the map and starts initialising again (map locked).
  void set_map_aside();
  void keyframe_inserted(KeyFrameId id);
  bool track_with_motion_model(Frame& frame);
  bool track_reference_keyframe(Frame& frame);
  bool relocalize(Frame& frame);
  /// Also reports the local map's size in `result`.
  bool track_local_map(Frame& frame, float radius_factor, int min_inliers, TrackResult& result);
  /// Motion-only optimisation of frame.T_camera_world against its matched points; marks outliers and
  /// returns the inlier count.
  int optimize_pose(Frame& frame);
  void discard_outliers(Frame& frame);
  enum class KeyframeNeed { None, Now, WhenMapperFree };
  KeyframeNeed need_keyframe(const Frame& frame, bool mapper_idle) const;
  /// Whether most of the frame's points were first mapped more than a local-BA window of keyframes ago: the
  /// camera is back in a place mapped before, not at the edge of the map it is extending, whose points are young.
  bool revisiting(const Frame& frame) const;
  /// The frame's inlier points that Map::seen_at_scale calls redundant at their keypoints' levels.
  int redundant_tracked(const Frame& frame) const;
  double scale(int octave) const;

  Map& map_;
  PinholeCamera camera_;
  SystemOptions options_;
  BackendRef backend_;

  TrackingState state_ = TrackingState::Initializing;
  std::optional<Frame> init_reference_;
  /// Where each reference keypoint was last matched: the centre of its initialisation search window.
  std::vector<cv::Point2f> init_expected_;
  std::optional<Frame> last_frame_;
  std::optional<SE3d> velocity_;  // T_current_last of the last two tracked frames
  KeyFrameId reference_keyframe_ = 0;
  std::uint64_t last_keyframe_frame_ = 0;
  int most_tracked_since_keyframe_ = 0;
  std::uint64_t last_relocalization_frame_ = 0;
  std::optional<std::uint64_t> initialization_frame_;
  int frames_lost_ = 0;
  /// Frame time of the first frame lost since the last tracked one.
  std::optional<double> lost_since_;
  bool loaded_map_ = false;
  bool map_fixed_ = false;

  mutable std::mutex records_mutex_;
  std::vector<FrameRecord> records_;
  std::vector<SetAsideMap> set_aside_;
};

}  // namespace maskslam
