#include "maskslam/slam/system_options.hpp"

#include <cmath>
#include <initializer_list>
#include <sstream>
#include <utility>

#include "maskslam/error.hpp"

namespace maskslam {
namespace {

// Written so that a NaN fails every range.
template <class T>
void require(bool ok, const char* name, T value, const char* range) {
  if (ok) return;
  std::ostringstream message;
  message << "SystemOptions: " << name << " must be " << range << ", got " << value;
  throw InputError(message.str());
}

}  // namespace

void SystemOptions::validate() const {
  require(segment_every >= 1 && segment_every <= 1000, "segment_every", segment_every, "in 1..1000");
  require(new_points_wait_below >= 0, "new_points_wait_below", new_points_wait_below, ">= 0");
  if (asynchronous_segmentation && (deterministic || segment_every != 1)) {
    throw InputError("SystemOptions: asynchronous_segmentation needs deterministic off and segment_every 1");
  }
  require(max_mask_age_s >= 0 && std::isfinite(max_mask_age_s), "max_mask_age_s", max_mask_age_s, "finite and >= 0");
  require(stale_mask_grow >= 0 && stale_mask_grow <= 64, "stale_mask_grow", stale_mask_grow, "in 0..64");
  require(mask_carrier.grow_per_frame >= 0 && std::isfinite(mask_carrier.grow_per_frame),
          "mask_carrier.grow_per_frame", mask_carrier.grow_per_frame, "finite and >= 0");
  require(mask_carrier.max_grow >= 0 && mask_carrier.max_grow <= 64, "mask_carrier.max_grow", mask_carrier.max_grow,
          "in 0..64");
  const TrackerOptions& t = tracker;
  require(t.init_min_keypoints >= 8, "tracker.init_min_keypoints", t.init_min_keypoints, ">= 8");
  require(t.init_min_matches >= 8, "tracker.init_min_matches", t.init_min_matches, ">= 8");
  require(t.init_min_points >= 8, "tracker.init_min_points", t.init_min_points, ">= 8");
  require(t.init_max_octave >= 0, "tracker.init_max_octave", t.init_max_octave, ">= 0");
  require(t.init_search_radius > 0, "tracker.init_search_radius", t.init_search_radius, "> 0");
  require(t.init_median_depth > 0 && std::isfinite(t.init_median_depth), "tracker.init_median_depth",
          t.init_median_depth, "finite and > 0");
  require(t.init_pixel_sigma > 0, "tracker.init_pixel_sigma", t.init_pixel_sigma, "> 0");
  require(t.motion_model_radius > 0, "tracker.motion_model_radius", t.motion_model_radius, "> 0");
  require(t.local_map_radius > 0, "tracker.local_map_radius", t.local_map_radius, "> 0");
  require(t.relocalised_local_map_radius > 0, "tracker.relocalised_local_map_radius", t.relocalised_local_map_radius,
          "> 0");
  for (const auto& [name, ratio] : {std::pair{"tracker.init_match_ratio", t.init_match_ratio},
                                    std::pair{"tracker.motion_model_match_ratio", t.motion_model_match_ratio},
                                    std::pair{"tracker.reference_match_ratio", t.reference_match_ratio},
                                    std::pair{"tracker.local_map_match_ratio", t.local_map_match_ratio},
                                    std::pair{"tracker.relocalisation_match_ratio", t.relocalisation_match_ratio}}) {
    require(ratio > 0 && ratio <= 1, name, ratio, "in (0, 1]");
  }
  // P3P-RANSAC and the 6-dof pose need at least four points.
  require(t.min_pose_inliers >= 4, "tracker.min_pose_inliers", t.min_pose_inliers, ">= 4");
  require(t.min_local_map_inliers >= 4, "tracker.min_local_map_inliers", t.min_local_map_inliers, ">= 4");
  require(t.min_relocalised_inliers >= 4, "tracker.min_relocalised_inliers", t.min_relocalised_inliers, ">= 4");
  require(t.keyframe_tracked_ratio > 0 && t.keyframe_tracked_ratio <= 1, "tracker.keyframe_tracked_ratio",
          t.keyframe_tracked_ratio, "in (0, 1]");
  require(t.min_keyframe_tracked >= 0, "tracker.min_keyframe_tracked", t.min_keyframe_tracked, ">= 0");
  require(t.max_frames_between_keyframes >= 0, "tracker.max_frames_between_keyframes", t.max_frames_between_keyframes,
          ">= 0");
  require(t.min_frames_between_keyframes >= 0, "tracker.min_frames_between_keyframes", t.min_frames_between_keyframes,
          ">= 0");
  require(t.urgent_keyframe_ratio >= 0 && t.urgent_keyframe_ratio <= 1, "tracker.urgent_keyframe_ratio",
          t.urgent_keyframe_ratio, "in [0, 1]");
  require(t.falling_keyframe_ratio >= 0 && t.falling_keyframe_ratio <= 1, "tracker.falling_keyframe_ratio",
          t.falling_keyframe_ratio, "in [0, 1]");
  require(t.scarce_keyframe_tracked >= 0, "tracker.scarce_keyframe_tracked", t.scarce_keyframe_tracked, ">= 0");
  require(t.redundant_keyframe_skip_ratio >= 0 && t.redundant_keyframe_skip_ratio <= 1,
          "tracker.redundant_keyframe_skip_ratio", t.redundant_keyframe_skip_ratio, "in [0, 1]");
  require(t.reset_when_lost_below_keyframes >= 0, "tracker.reset_when_lost_below_keyframes",
          t.reset_when_lost_below_keyframes, ">= 0");
  require(t.new_map_after_lost_seconds >= 0 && std::isfinite(t.new_map_after_lost_seconds),
          "tracker.new_map_after_lost_seconds", t.new_map_after_lost_seconds, ">= 0 and finite");

  const MapperOptions& m = mapper;
  require(m.triangulation_neighbours >= 1, "mapper.triangulation_neighbours", m.triangulation_neighbours, ">= 1");
  require(m.fusion_neighbours >= 0, "mapper.fusion_neighbours", m.fusion_neighbours, ">= 0");
  require(m.local_window >= 1, "mapper.local_window", m.local_window, ">= 1");
  require(m.min_found_ratio >= 0 && m.min_found_ratio <= 1, "mapper.min_found_ratio", m.min_found_ratio, "in [0, 1]");
  require(m.redundant_keyframe_ratio > 0 && m.redundant_keyframe_ratio <= 1, "mapper.redundant_keyframe_ratio",
          m.redundant_keyframe_ratio, "in (0, 1]");
  require(m.min_baseline_depth_ratio >= 0 && std::isfinite(m.min_baseline_depth_ratio),
          "mapper.min_baseline_depth_ratio", m.min_baseline_depth_ratio, "finite and >= 0");
  require(m.max_parallax_cosine > 0 && m.max_parallax_cosine <= 1, "mapper.max_parallax_cosine",
          m.max_parallax_cosine, "in (0, 1]");
  const LoopClosingOptions& l = loop;
  require(l.consistency >= 0, "loop.consistency", l.consistency, ">= 0");
  require(l.max_candidates >= 1, "loop.max_candidates", l.max_candidates, ">= 1");
  require(l.min_keyframes >= 0, "loop.min_keyframes", l.min_keyframes, ">= 0");
  // The similarity's RANSAC draws three matches.
  require(l.min_matches >= 3, "loop.min_matches", l.min_matches, ">= 3");
  require(l.min_sim3_inliers >= 3, "loop.min_sim3_inliers", l.min_sim3_inliers, ">= 3");
  require(l.min_loop_matches >= 3, "loop.min_loop_matches", l.min_loop_matches, ">= 3");
  require(l.max_correction_ratio > 0 && std::isfinite(l.max_correction_ratio), "loop.max_correction_ratio",
          l.max_correction_ratio, "finite and > 0");
  require(l.essential_min_shared >= 1, "loop.essential_min_shared", l.essential_min_shared, ">= 1");
  require(fps > 0 && std::isfinite(fps), "fps", fps, "finite and > 0");
  require(init_feature_factor >= 1 && init_feature_factor <= 8, "init_feature_factor", init_feature_factor, "in [1, 8]");
}

}  // namespace maskslam
