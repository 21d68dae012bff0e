#pragma once

#include <optional>
#include <string>

#include "maskslam/geometry/se3.hpp"
#include "maskslam/slam/ids.hpp"

namespace maskslam {

enum class TrackingState { Initializing, Ok, Lost };

inline const char* to_string(TrackingState state) {
  switch (state) {
    case TrackingState::Initializing: return "initializing";
    case TrackingState::Ok: return "ok";
    case TrackingState::Lost: return "lost";
  }
  return "unknown";
}

/// Where a frame's mask came from.
enum class MaskSource {
  Segmented,   ///< the segmenter ran on this frame
  Carried,     ///< a mask of an earlier frame carried to it, within SystemOptions::max_mask_age_s
  StaleGrown,  ///< carried from longer ago than that, and grown by SystemOptions::stale_mask_grow
  Fallback,    ///< carried from longer ago than that, so the segmenter's fallback masked the frame
};

inline const char* to_string(MaskSource source) {
  switch (source) {
    case MaskSource::Segmented: return "segmented";
    case MaskSource::Carried: return "carried";
    case MaskSource::StaleGrown: return "stale_grown";
    case MaskSource::Fallback: return "fallback";
  }
  return "unknown";
}

/// What System::track made of one image.
struct TrackResult {
  TrackingState state = TrackingState::Initializing;
  /// Set when the frame was tracked (state Ok), in the map's world frame and arbitrary monocular scale.
  std::optional<SE3d> T_world_camera;
  /// While Initializing or Lost: why, in words ("too little parallax", "all keypoints rejected", ...).
  std::string reason;
  int keypoints_extracted = 0;
  int keypoints_rejected = 0;
  /// FAST corners the extractor found and how many of them the extraction mask removed before choosing
  /// keypoints (OrbFeatures::corners_detected, corners_masked); 0 masked when the mask goes to the rejector.
  int corners_detected = 0;
  int corners_masked = 0;
  /// Map points matched in this frame that survived the pose optimisation.
  int tracked_points = 0;
  /// State Ok: the median depth (camera z, map units) of those points, the scale that the frame's motion
  /// is measured against when a run is checked for drift; 0 otherwise.
  double median_depth = 0.0;
  /// The local map the frame was tracked against (0 when it got no pose to search from): its keyframes, at
  /// most Tracker::kMaxLocalKeyframes, and the map points outside the frame's matches that projected into its
  /// view. A frame's tracking cost follows these two more than the size of the map (docs/performance.md).
  int local_keyframes = 0;
  int local_points_in_view = 0;
  bool new_keyframe = false;
  /// Relocalisation had failed for TrackerOptions::new_map_after_lost_seconds: the map was set aside at
  /// this frame (System::set_aside_maps()) and a new one is initialised from the next frames.
  bool new_map = false;
  /// Frames and seconds since the image the frame's mask was computed on: 0 when the segmenter (or its
  /// fallback) ran on this frame, more when the mask was carried (SystemOptions::segment_every).
  int mask_age_frames = 0;
  double mask_age_s = 0.0;
  MaskSource mask_source = MaskSource::Segmented;
  /// The keyframe the frame became, when new_keyframe.
  std::optional<KeyFrameId> keyframe;
  /// The frame needed to become a keyframe but the threaded mapper was busy: its local bundle adjustment was
  /// asked to give way, so that one of the next frames can (ORB-SLAM interrupts its local BA the same way).
  bool keyframe_deferred = false;
  /// Loop closing, run inline (deterministic mode only), closed a loop at this frame's keyframe; the threaded
  /// mapper's loops are in System::loop_closer().closures().
  bool loop_closed = false;
  /// How many times loop closing had moved the map (a loop correction, the merge of its global bundle
  /// adjustment) when the call returned. Poses of two frames with different counts may lie in differently
  /// corrected maps, so the motion between them is not the camera's.
  int map_corrections = 0;
  /// Wall time of the whole call and of its parts, milliseconds. tracking_ms is the pose estimation and
  /// keyframe decision alone; mapping_ms is local mapping and loop closing run inline, which only the deterministic mode does
  /// (the threaded mapper works beside the tracker and is not part of any frame's time).
  double total_ms = 0.0;
  double segmentation_ms = 0.0;
  double extraction_ms = 0.0;
  double tracking_ms = 0.0;
  double mapping_ms = 0.0;
  /// Of total_ms: how long the frame, having made a keyframe, waited for the threaded mapper's new points
  /// (SystemOptions::wait_for_new_points).
  double mapper_wait_ms = 0.0;
};

}  // namespace maskslam
