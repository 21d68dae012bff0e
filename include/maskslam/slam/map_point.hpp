#pragma once

#include <Eigen/Core>
#include <map>
#include <opencv2/core.hpp>

#include "maskslam/slam/ids.hpp"

namespace maskslam {

/// A triangulated static point of the world (metres) and the keyframe keypoints that observe it.
struct MapPoint {
  MapPointId id = kNoMapPoint;
  Eigen::Vector3d position_world = Eigen::Vector3d::Zero();
  /// 1x32 CV_8U: the observation descriptor closest (median Hamming distance) to all the others, so that
  /// matching against the point uses its most typical appearance.
  cv::Mat descriptor;
  /// keyframe -> index of the observing keypoint in that keyframe.
  std::map<KeyFrameId, int> observations;
  /// Mean unit viewing direction (point minus camera centre) over the observations.
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  /// Distances (metres) over which ORB can detect the point at some pyramid level; matches outside are
  /// rejected and the predicted octave follows from them.
  double min_distance = 0.0;
  double max_distance = 0.0;
  KeyFrameId first_keyframe = 0;
  /// How often the point was inside a frame's view and how often it was matched there; points found in too
  /// few of the frames that should have seen them are culled.
  int visible = 1;
  int found = 1;
  cv::Vec3b colour_bgr{0, 0, 0};
  bool bad = false;

  double found_ratio() const { return visible > 0 ? double(found) / double(visible) : 0.0; }
};

}  // namespace maskslam
