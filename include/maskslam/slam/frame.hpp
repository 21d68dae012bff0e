#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "maskslam/features/matcher.hpp"
#include "maskslam/geometry/se3.hpp"
#include "maskslam/slam/keyframe.hpp"
#include "maskslam/slam/map_point.hpp"

namespace maskslam {

/// One image after segmentation, extraction and rejection: only the keypoints the rejector kept.
struct Frame {
  std::uint64_t index = 0;
  double timestamp = 0.0;
  cv::Size image_size;
  /// Distorted level-0 pixels as extracted; `undistorted` are the ideal pinhole pixels and `normalized`
  /// the ideal normalized coordinates (x/z, y/z) of the same keypoints.
  std::vector<cv::KeyPoint> keypoints;
  std::vector<Eigen::Vector2d> undistorted;
  std::vector<Eigen::Vector2d> normalized;
  cv::Mat descriptors;
  std::vector<cv::Vec3b> colours_bgr;
  /// Index over the distorted keypoints, for searches around projected map points.
  KeypointGrid grid;
  /// map_points[i]: the map point keypoint i is matched to, or kNoMapPoint; outlier[i] marks a match the
  /// pose optimisation rejected.
  std::vector<MapPointId> map_points;
  std::vector<bool> outlier;
  SE3d T_camera_world;
  bool has_pose = false;
  /// Keypoints the extractor returned, and how many of them the rejector dropped.
  int extracted = 0;
  int rejected = 0;
  /// OrbFeatures::corners_detected and corners_masked: what the mask removed inside the extractor.
  int corners_detected = 0;
  int corners_masked = 0;

  std::size_t size() const { return keypoints.size(); }
  FeatureView features() const { return FeatureView(keypoints, descriptors); }
  int matched_inliers() const {
    int n = 0;
    for (std::size_t i = 0; i < map_points.size(); ++i) n += map_points[i] != kNoMapPoint && !outlier[i];
    return n;
  }
  /// The map points of the matches the pose optimisation kept.
  std::vector<MapPointId> inlier_points() const {
    std::vector<MapPointId> points;
    for (std::size_t i = 0; i < map_points.size(); ++i) {
      if (map_points[i] != kNoMapPoint && !outlier[i]) points.push_back(map_points[i]);
    }
    return points;
  }
};

/// The keyframe a frame becomes: its keypoints and pose; map_points are registered by Map::add_keyframe.
inline KeyFrame make_keyframe(const Frame& frame) {
  KeyFrame keyframe;
  keyframe.timestamp = frame.timestamp;
  keyframe.T_camera_world = frame.T_camera_world;
  keyframe.keypoints = frame.keypoints;
  keyframe.undistorted = frame.undistorted;
  keyframe.descriptors = frame.descriptors.clone();
  keyframe.colours_bgr = frame.colours_bgr;
  keyframe.map_points.assign(frame.size(), kNoMapPoint);
  for (std::size_t i = 0; i < frame.size(); ++i) {
    if (i < frame.map_points.size() && !frame.outlier[i]) keyframe.map_points[i] = frame.map_points[i];
  }
  return keyframe;
}

}  // namespace maskslam
