#pragma once

#include <limits>
#include <string>

#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/geometry/triangulation.hpp"
#include "maskslam/segment/mask_carrier.hpp"

namespace maskslam {

/// Tracking settings; the defaults follow ORB-SLAM2's monocular tracker.
struct TrackerOptions {
  /// Initialisation needs at least this many keypoints in both frames and window matches between them.
  int init_min_keypoints = 100;
  int init_min_matches = 100;
  /// ... and keeps the two-view map when the second keyframe still tracks this many points after bundle
  /// adjustment (ORB-SLAM3's monocular floor; ORB-SLAM2 asks 100, but extracts twice the features to initialise).
  int init_min_points = 50;
  /// Radius (pixels) of the initialisation window search around where each reference keypoint was last matched.
  float init_search_radius = 100.0f;
  /// Only keypoints of pyramid levels up to this one take part in initialisation. The two-view model scores
  /// assume init_pixel_sigma at every match, and a keypoint's position noise grows with its level's scale
  /// (1.44 at level 2, 3.6 at level 7). ORB-SLAM uses level 0 alone; on the real samples' tuning half
  /// (tests/data/real, docs/slam.md) that left too few matches on a white table, and all levels too much noise.
  int init_max_octave = 2;
  /// After initialisation the median scene depth of the first keyframe is scaled to this (map units).
  double init_median_depth = 1.0;
  /// Keypoint noise (pixels at level 0) assumed by the two-view model scores.
  double init_pixel_sigma = 1.0;
  /// Motion-model search radius = this x the keypoint's scale (doubled on a second attempt).
  float motion_model_radius = 15.0f;
  /// Local-map search radius = this x the predicted octave's scale (larger right after relocalisation).
  /// ORB-SLAM uses 2.5; see driving_options for when that is better.
  float local_map_radius = 1.0f;
  float relocalised_local_map_radius = 5.0f;
  /// Nearest-to-second descriptor distance ratios of the tracker's searches, in (0, 1] (1: no ratio test).
  /// ORB-SLAM2's: 0.9 for initialisation, 0.7 against the reference keyframe, 0.8 in the local map, 0.75 in
  /// relocalisation; the motion-model search projects each point into a small window and takes no ratio.
  float init_match_ratio = 0.9f;
  float motion_model_match_ratio = 1.0f;
  float reference_match_ratio = 0.7f;
  float local_map_match_ratio = 0.8f;
  float relocalisation_match_ratio = 0.75f;
  /// A pose is accepted with this many inlier matches after motion-only optimisation.
  int min_pose_inliers = 10;
  /// The frame is tracked when the local-map search ends with this many inliers.
  int min_local_map_inliers = 30;
  int min_relocalised_inliers = 50;
  /// A keyframe is inserted once the frame tracks fewer than this fraction of its reference keyframe's
  /// well-observed points, provided it still tracks more than min_keyframe_tracked.
  double keyframe_tracked_ratio = 0.9;
  int min_keyframe_tracked = 15;
  /// A keyframe is forced after this many frames (0 = the camera fps) once the tracked ratio is low.
  int max_frames_between_keyframes = 0;
  /// No keyframe before this many frames have passed since the last one. The inline (deterministic)
  /// mapper is always idle, so without a spacing every weak frame would become a keyframe; ORB-SLAM's
  /// threaded mapper gets the same spacing from its own latency.
  int min_frames_between_keyframes = 3;
  /// ... unless the frame tracks fewer than this fraction of the reference keyframe's points: then the map
  /// is running out (a turn, a large occluder) and waiting for the spacing would lose track.
  double urgent_keyframe_ratio = 0.75;
  /// A frame that tracks fewer than this fraction of the most points a frame tracked since the last keyframe
  /// gets a keyframe, for fast turns where the tracked points halve before the other rules fire. 0 (off) by
  /// default; driving_options() sets 0.8 (docs/slam.md, "Presets", says what each value cost).
  double falling_keyframe_ratio = 0.0;
  /// A frame that tracks fewer than this many points gets a keyframe whatever its reference keyframe holds
  /// and however recent the last one is (0 = off), for thin static areas a mask leaves; ORB-SLAM3 uses 75 for
  /// inertial monocular, which kept wrong maps fed here (docs/slam.md).
  int scarce_keyframe_tracked = 50;
  /// Back in a place mapped before (most tracked points first mapped over MapperOptions::local_window
  /// keyframes ago), a frame whose tracked points are, by more than this fraction, each seen by three keyframes
  /// at its scale or finer is not made a keyframe unless the falling or scarce rule fires: the culler would
  /// find it redundant but for the points it adds beside the old ones, and the map would grow on every lap.
  /// 0 = off.
  double redundant_keyframe_skip_ratio = 0.9;
  /// While the map has at most this many keyframes, losing track resets it and initialisation restarts.
  int reset_when_lost_below_keyframes = 5;
  /// A larger map that relocalisation has failed to find for this long (seconds of frame time) is set
  /// aside, its trajectory kept, and a new map is initialised (ORB-SLAM3's Atlas; its time_recently_lost
  /// is 5 s). 0 keeps relocalising for ever. Maps loaded from a file are never set aside.
  double new_map_after_lost_seconds = 5.0;
};

/// Local-mapping settings; defaults follow ORB-SLAM2's monocular mapper.
struct MapperOptions {
  /// Keyframes paired with a new keyframe for triangulation and point fusion.
  int triangulation_neighbours = 10;
  int fusion_neighbours = 10;
  /// Largest local bundle-adjustment window (the new keyframe and its best covisible ones); also the age in
  /// keyframes that marks a revisit for TrackerOptions::redundant_keyframe_skip_ratio.
  int local_window = 15;
  /// A point is culled when found in fewer than this fraction of the frames that should have seen it.
  double min_found_ratio = 0.25;
  /// A keyframe is redundant when this fraction of its points is seen by at least three other keyframes.
  double redundant_keyframe_ratio = 0.9;
  /// The new keyframe's baseline to a neighbour, over the neighbour's median depth, must exceed this.
  double min_baseline_depth_ratio = 0.01;
  /// A new point's rays must meet at a cosine below this: 0.9998 (about 1.15 degrees) is ORB-SLAM2's
  /// mapping threshold. A point triangulated with less inherits its keyframes' pose error in its depth,
  /// amplified about as 1/parallax, and tracking against such points feeds that error back into the next
  /// poses. Where a mask leaves little else (the underwater world's band of fish) that loop ran away: the
  /// camera pitched 120 degrees in 300 frames at ORB-SLAM's initialiser threshold of 0.99998 (docs/slam.md).
  double max_parallax_cosine = 0.9998;
};

/// Loop closing in the ORB-SLAM2 manner (slam/loop_closer.hpp). It needs a backend that solves pose graphs
/// (OptimizesPoseGraph, concepts/backend.hpp); with one that does not it stays off whatever `enabled` says.
struct LoopClosingOptions {
  bool enabled = true;
  /// Consecutive keyframes whose candidate groups must overlap before a candidate is tested (ORB-SLAM: 3):
  /// one keyframe that happens to look like an old place is not a loop.
  int consistency = 3;
  /// Consistent candidates verified per keyframe, best group score first (ORB-SLAM3 verifies its three best).
  /// Where texture repeats, every keyframe has many consistent candidates, and verifying them all (matching
  /// and a RANSAC similarity each) grew with the map: 18-24 per keyframe after the 250th keyframe of the
  /// 3,000-frame endoscope run (docs/performance.md).
  int max_candidates = 3;
  /// Keyframes the map must hold, and keyframes since the last closed loop, before loops are looked for.
  int min_keyframes = 10;
  /// Descriptor matches between the two keyframes' map points needed to try a similarity, and inliers of it.
  int min_matches = 20;
  int min_sim3_inliers = 20;
  /// Matches of the loop keyframe's neighbourhood, projected with the similarity, needed to accept the loop.
  int min_loop_matches = 40;
  /// A loop may move the current keyframe by at most this fraction of the distance that ties it to the loop
  /// keyframe in the map (Map::tied_distance). Repeated texture makes places a few metres apart match with a
  /// consistent similarity; on the synthetic worlds such false loops asked for 91-98 % of it, the true one 1 %.
  double max_correction_ratio = 0.2;
  /// Covisibility weight (shared points) from which an edge joins the essential graph (ORB-SLAM: 100).
  int essential_min_shared = 100;
  /// Bundle adjustment over the whole map after the pose graph, as ORB-SLAM2 does.
  bool global_ba_after_loop = true;
};

/// Everything System needs besides the camera and the policies.
struct SystemOptions {
  OrbExtractorOptions extractor;
  TrackerOptions tracker;
  MapperOptions mapper;
  LoopClosingOptions loop;
  /// Camera frame rate, used to bound the frames between keyframes.
  double fps = 30.0;
  /// While initialising, extract this many times extractor.n_features, as ORB-SLAM2 does: initialisation
  /// uses the finest levels only (TrackerOptions::init_max_octave), which hold about half of them. It costs
  /// the rendered worlds some accuracy and wins real footage its start (docs/slam.md, "Initialisation").
  int init_feature_factor = 2;
  /// Give the rejector's mask to the extractor too, so the feature budget goes to the static area and
  /// corners that a masked object's rim makes are dropped (OrbExtractorOptions::mask_support_radius). Off,
  /// the extractor spends it on the whole image as ORB-SLAM does, and only the rejector's rule applies.
  /// Either way, outside deterministic mode the pyramid and FAST detection run beside segmentation and only
  /// the mask-dependent rest waits for the mask.
  bool extract_with_mask = true;
  /// Run the segmenter on every k-th frame only (1..1000; 1: every frame); the frames between take the last
  /// mask carried to them (`mask_carrier`), so a segmenter k times slower than the camera keeps up. The
  /// choice of frames follows the frame index, so a deterministic run repeats bit for bit.
  int segment_every = 1;
  /// How a mask is carried to the frames after the one it was computed on (segment/mask_carrier.hpp).
  MaskCarrierOptions mask_carrier;
  /// The segmenter runs on a thread of its own, always on the newest frame, and tracking never waits for it:
  /// each frame takes the newest mask there is, carried to it (only the first frame waits for its mask).
  /// Needs `deterministic` off and `segment_every` 1; the masks then depend on the timing, runs do not repeat.
  bool asynchronous_segmentation = false;
  /// A carried mask older than this (seconds of frame time; 0: no bound) is stale: a segmenter with a
  /// fallback (ProvidesFallbackSegmentation, e.g. WithFallback) masks the frame itself with its fallback,
  /// any other has its carried mask grown by `stale_mask_grow` pixels more. TrackResult::mask_source says which.
  double max_mask_age_s = 0.5;
  int stale_mask_grow = 8;  ///< pixels, 0..64
  /// Single-threaded and bit-for-bit repeatable: segmentation, extraction, tracking and mapping run inline,
  /// in order, on the caller's thread (with CeresBackend at its default one thread). OpenCV's worker pool is
  /// the process's: cv::setNumThreads(1) keeps OpenCV's functions on that thread too, as the SLAM programs'
  /// --deterministic does; the results do not depend on it. The default runs the mapper on its own thread
  /// and segmentation beside extraction.
  bool deterministic = false;
  /// Outside deterministic mode a frame that makes a keyframe and tracked fewer than `new_points_wait_below`
  /// points returns once the mapper has triangulated that keyframe's new points; its local bundle adjustment
  /// still runs beside the frames that follow. Off, as in ORB-SLAM, the tracker never waits, and when frames
  /// come faster than the mapper maps them a thin map runs out of the points it needs (docs/slam.md, "Threads").
  bool wait_for_new_points = true;
  /// Tracked points from which a keyframe's frame returns without waiting; the default always waits, 0
  /// never does.
  int new_points_wait_below = std::numeric_limits<int>::max();
  /// Global bundle adjustment over the whole map when the run finishes.
  bool global_ba_at_finish = true;
  /// The ORB vocabulary (a file Vocabulary::save or `maskslam-vocab` wrote) that indexes the keyframes for
  /// relocalisation. Empty: default_vocabulary_path(), the one shipped in models/.
  std::string vocabulary_path;

  /// Throws InputError naming the first tracker, mapper, loop or fps setting outside its range (a NaN included);
  /// the extractor's options are checked by OrbExtractor. System calls it.
  void validate() const;
};

/// Settings for road scenes (DrivingPreset, presets.hpp): ORB-SLAM2's KITTI budget of 2000 features, its
/// wider local-map search, its initialiser's parallax for new points, and a keyframe when the tracked points
/// fall to 0.8 of the most since the last one. docs/slam.md, "Presets", says what each bought.
inline SystemOptions driving_options() {
  SystemOptions config;
  config.extractor.n_features = kRoadSceneFeatures;
  config.tracker.falling_keyframe_ratio = 0.8;
  config.tracker.local_map_radius = 2.5f;
  config.mapper.max_parallax_cosine = kInitialiserParallaxCosine;
  return config;
}

/// Settings for endoscopy (EndoscopePreset): new points need only ORB-SLAM's initialiser parallax, as the
/// creeping camera would otherwise make a keyframe nearly every frame, and descriptors read the image with
/// the instruments filled in (OrbExtractorOptions::mask_fill; docs/slam.md, "Presets").
inline SystemOptions endoscope_options() {
  SystemOptions config;
  config.mapper.max_parallax_cosine = kInitialiserParallaxCosine;
  config.extractor.mask_fill = true;
  return config;
}

/// The names before the option structs took one word (Options; Settings is what a settings file states).
/// Kept for one release.
using SystemConfig [[deprecated("SystemConfig is now SystemOptions")]] = SystemOptions;
[[deprecated("now driving_options()")]] inline SystemOptions driving_config() { return driving_options(); }
[[deprecated("now endoscope_options()")]] inline SystemOptions endoscope_config() { return endoscope_options(); }

}  // namespace maskslam
