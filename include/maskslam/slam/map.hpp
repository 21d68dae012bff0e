#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "maskslam/place/keyframe_database.hpp"
#include "maskslam/place/vocabulary.hpp"
#include "maskslam/slam/keyframe.hpp"
#include "maskslam/slam/map_point.hpp"
#include "maskslam/trajectory.hpp"

namespace maskslam {

/// Keyframes, map points and the graphs between them (observations, covisibility, spanning tree).
///
/// Everything is addressed by id, never by pointer, so erasing a keyframe or point cannot leave a dangling
/// reference: a stale id simply fails has_keyframe / has_point. Ids grow monotonically and the containers
/// are ordered, so iteration order (and thus every result built from it) is deterministic.
///
/// The map does not lock itself: the tracker and the local mapper each hold mutex() around a composite
/// update, which keeps an observation and its reverse link consistent as one step.
class Map {
 public:
  /// The extractor's scale pyramid, needed to turn an observation's octave into a distance range. With a
  /// vocabulary (which must outlive the map) every keyframe gets its bag of words and enters database().
  explicit Map(double scale_factor = 1.2, int n_levels = 8, const Vocabulary* vocabulary = nullptr);

  /// Takes the keyframe, assigns its id and registers it as observer of the map points it references.
  KeyFrameId add_keyframe(KeyFrame keyframe);
  MapPointId add_map_point(const Eigen::Vector3d& position_world, KeyFrameId reference);
  /// Links point and keypoint both ways; replaces whatever point the keypoint observed before.
  void add_observation(MapPointId point, KeyFrameId keyframe, int keypoint_index);
  /// Unlinks both ways; a point left with fewer than two observations is erased.
  void erase_observation(MapPointId point, KeyFrameId keyframe);
  void erase_map_point(MapPointId point);
  /// Removes the keyframe, its observations and covisibility edges, and hands its children to the most
  /// covisible remaining candidates so the spanning tree stays connected.
  void erase_keyframe(KeyFrameId keyframe);
  /// Moves every observation of `old_point` onto `new_point` (point fusion) and erases `old_point`.
  void replace_map_point(MapPointId old_point, MapPointId new_point);

  /// Recomputes the keyframe's covisibility edges (both directions) from shared map points, keeping edges
  /// with at least `min_shared` points (and always the strongest one); sets the parent if there is none.
  void update_covisibility(KeyFrameId keyframe, int min_shared = 15);
  /// Up to n covisible keyframes, strongest first (ties by id).
  std::vector<KeyFrameId> best_covisible(KeyFrameId keyframe, std::size_t n) const;
  std::vector<KeyFrameId> covisible_at_least(KeyFrameId keyframe, int min_shared) const;
  std::vector<KeyFrameId> children(KeyFrameId keyframe) const;
  /// The length of the shortest chain of keyframes tying `from` to `to`: covisibility, spanning-tree and the
  /// given loop edges, each as long as the distance between its two camera centres; infinite if there is none
  /// or either is not in the map. Drift builds up only along what the map has not tied together, so this
  /// bounds what a true loop corrects: on a revisit that re-observes the old points, a place a little further
  /// on is that far away, however many laps the keyframes have made since.
  double tied_distance(KeyFrameId from, KeyFrameId to,
                       const std::vector<std::pair<KeyFrameId, KeyFrameId>>& loop_edges = {}) const;

  /// The keyframe a point moves with when keyframes are corrected: the one that made it, while it still
  /// observes it, or else its oldest observer; none for a point no keyframe observes.
  std::optional<KeyFrameId> reference_keyframe(const MapPoint& point) const;
  /// Carries what was made after a snapshot of the map along with a correction of the keyframes the
  /// snapshot held, as ORB-SLAM2 merges a global bundle adjustment solved in the background. `before` holds
  /// every keyframe's T_camera_world as it was before the correction. Each keyframe with id >=
  /// first_new_keyframe keeps its pose relative to its spanning-tree parent (in id order, so that a parent
  /// made meanwhile has moved first), and each point with id >= first_new_point keeps its position relative
  /// to its reference keyframe. Returns the number of keyframes carried. InputError when `before` lacks a
  /// keyframe that is needed.
  int carry_along_correction(const std::map<KeyFrameId, SE3d>& before, KeyFrameId first_new_keyframe,
                             MapPointId first_new_point);

  /// Chooses the point's most representative descriptor among its observations.
  void update_descriptor(MapPointId point);
  /// Recomputes mean viewing direction and scale-invariance distances from the observations.
  void update_normal_and_depth(MapPointId point);
  /// Median depth (camera z, map units) of the points the keyframe observes; 0 when it observes none.
  double median_depth(KeyFrameId keyframe) const;
  /// Median depth in a camera at T_camera_world of those `points` the map still holds (kNoMapPoint and
  /// erased ids are skipped); 0 when none is left.
  double median_depth(const SE3d& T_camera_world, const std::vector<MapPointId>& points) const;
  /// median_depth of every keyframe, taken before a correction for follow_scale_change.
  std::map<KeyFrameId, double> median_depths() const;
  /// After a correction that moved keyframes and points (a loop correction, a global bundle adjustment):
  /// multiplies each keyframe's geometry_scale by the ratio of its median depth now to `before`'s, the
  /// change of scale the correction made around it. Keyframes without a depth then or now keep theirs.
  void follow_scale_change(const std::map<KeyFrameId, double>& before);
  /// Whether three keyframes other than `except` observe the point at pyramid level `octave` + 1 or finer: the
  /// culler's test of a redundant observation (ORB-SLAM's), which the tracker's keyframe rule shares.
  bool seen_at_scale(const MapPoint& point, int octave, std::optional<KeyFrameId> except = {}) const;
  /// The pyramid level at which a point at `distance` metres is expected to be detected.
  int predict_octave(const MapPoint& point, double distance) const;

  bool has_keyframe(KeyFrameId id) const { return keyframes_.count(id) != 0; }
  bool has_point(MapPointId id) const { return points_.count(id) != 0; }
  KeyFrame& keyframe(KeyFrameId id);
  const KeyFrame& keyframe(KeyFrameId id) const;
  MapPoint& point(MapPointId id);
  const MapPoint& point(MapPointId id) const;
  const std::map<KeyFrameId, KeyFrame>& keyframes() const { return keyframes_; }
  const std::map<MapPointId, MapPoint>& points() const { return points_; }
  std::size_t keyframe_count() const { return keyframes_.size(); }
  std::size_t point_count() const { return points_.size(); }
  /// Null when the map was built without one; then keyframes have no bags and the database stays empty.
  const Vocabulary* vocabulary() const { return vocabulary_; }
  /// The keyframes' T_world_camera, in id (and so timestamp) order.
  Trajectory keyframe_trajectory() const;
  const KeyframeDatabase& database() const { return database_; }

  /// The ids the next keyframe and point will get (ids are never reused, not even after clear()).
  KeyFrameId next_keyframe_id() const { return next_keyframe_id_; }
  MapPointId next_point_id() const { return next_point_id_; }
  /// Fills an empty map with keyframes and points read back from a map file, with their ids; later ids
  /// continue from next_keyframe and next_point. Bags of words are recomputed with the map's vocabulary.
  /// Everything is checked first (ids, array lengths, descriptors, octaves, finite poses and positions,
  /// both directions of every observation, covisibility and parent links); InputError naming `source` and
  /// the first inconsistency leaves the map as it was.
  void restore(std::vector<KeyFrame> keyframes, std::vector<MapPoint> points, KeyFrameId next_keyframe,
               MapPointId next_point, const std::string& source);

  double scale_factor() const { return scale_factor_; }
  int n_levels() const { return n_levels_; }
  std::mutex& mutex() const { return mutex_; }
  /// Empties the map; ids keep counting, and generation() grows.
  void clear();
  /// How often the map was cleared: work begun on one generation (a global bundle adjustment solving in
  /// the background) is not applied to the next.
  std::uint64_t generation() const { return generation_; }

 private:
  std::map<KeyFrameId, KeyFrame> keyframes_;
  std::map<MapPointId, MapPoint> points_;
  KeyFrameId next_keyframe_id_ = 0;
  MapPointId next_point_id_ = 0;
  std::uint64_t generation_ = 0;
  const Vocabulary* vocabulary_;
  KeyframeDatabase database_;
  double scale_factor_;
  int n_levels_;
  mutable std::mutex mutex_;
};

}  // namespace maskslam
