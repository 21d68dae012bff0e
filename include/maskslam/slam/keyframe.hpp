#pragma once

#include <Eigen/Core>
#include <map>
#include <opencv2/core.hpp>
#include <vector>

#include "maskslam/geometry/se3.hpp"
#include "maskslam/place/vocabulary.hpp"
#include "maskslam/slam/map_point.hpp"

namespace maskslam {

/// A frame kept in the map: its static keypoints, their descriptors and map-point associations.
struct KeyFrame {
  KeyFrameId id = 0;
  double timestamp = 0.0;
  SE3d T_camera_world;
  /// Keypoints in distorted level-0 pixels as extracted; undistorted holds their ideal pinhole pixels.
  std::vector<cv::KeyPoint> keypoints;
  std::vector<Eigen::Vector2d> undistorted;
  /// N x 32 CV_8U, row i describes keypoints[i].
  cv::Mat descriptors;
  /// map_points[i] is the point keypoint i observes, or kNoMapPoint.
  std::vector<MapPointId> map_points;
  std::vector<cv::Vec3b> colours_bgr;
  /// Its bag of visual words, filled by a Map that has a vocabulary.
  BowVector bow;
  /// Covisible keyframe -> number of map points both observe.
  std::map<KeyFrameId, int> covisibility;
  /// The most covisible older keyframe: the spanning tree that keeps the map connected when keyframes go.
  KeyFrameId parent = 0;
  bool has_parent = false;
  bool bad = false;
  /// How much loop corrections scaled the geometry around this keyframe since it was made (the product of
  /// the inverse similarity scales). Frames stored relative to this keyframe scale their offsets along, or
  /// the trajectory would miss a loop's scale correction between keyframes.
  double geometry_scale = 1.0;

  Eigen::Vector3d camera_centre_world() const { return T_camera_world.inverse().translation(); }
  int tracked_map_points() const;
};

inline int KeyFrame::tracked_map_points() const {
  int count = 0;
  for (MapPointId id : map_points) count += id != kNoMapPoint;
  return count;
}

}  // namespace maskslam
