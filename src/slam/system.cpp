#include "maskslam/slam/system.hpp"

namespace maskslam::detail {

void check_track_input(const cv::Mat& image, double timestamp, const PinholeCamera& camera,
                       std::optional<double> previous_timestamp) {
  if (image.empty()) throw InputError("System::track: the image is empty");
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3) {
    throw InputError("System::track: the image must be CV_8UC1 or CV_8UC3, got type " + std::to_string(image.type()));
  }
  if (image.cols != camera.width || image.rows != camera.height) {
    std::ostringstream message;
    message << "System::track: the image is " << image.cols << "x" << image.rows << " but the camera is "
            << camera.width << "x" << camera.height;
    throw InputError(message.str());
  }
  if (!std::isfinite(timestamp)) throw InputError("System::track: the timestamp is not finite");
  if (previous_timestamp && !(timestamp > *previous_timestamp)) {
    std::ostringstream message;
    message.precision(17);
    message << "System::track: timestamp " << timestamp << " does not follow " << *previous_timestamp;
    throw InputError(message.str());
  }
}

Frame build_frame(const cv::Mat& image, const OrbFeatures& features, const std::vector<bool>& keep,
                  const PinholeCamera& camera, std::uint64_t index, double timestamp) {
  Frame frame;
  frame.index = index;
  frame.timestamp = timestamp;
  frame.image_size = image.size();
  frame.extracted = int(features.keypoints.size());
  frame.corners_detected = features.corners_detected;
  frame.corners_masked = features.corners_masked;
  for (std::size_t i = 0; i < features.keypoints.size(); ++i) {
    if (i < keep.size() && !keep[i]) {
      ++frame.rejected;
      continue;
    }
    const cv::KeyPoint& kp = features.keypoints[i];
    frame.keypoints.push_back(kp);
    frame.descriptors.push_back(features.descriptors.row(int(i)));
    const Eigen::Vector2d pixel(kp.pt.x, kp.pt.y);
    const Eigen::Vector2d normalized = camera.normalize_pixel(pixel);
    frame.normalized.push_back(normalized);
    frame.undistorted.emplace_back(camera.fx * normalized.x() + camera.cx, camera.fy * normalized.y() + camera.cy);
    const cv::Point p(std::clamp(int(std::lround(kp.pt.x)), 0, image.cols - 1),
                      std::clamp(int(std::lround(kp.pt.y)), 0, image.rows - 1));
    if (image.channels() == 3) {
      frame.colours_bgr.push_back(image.at<cv::Vec3b>(p));
    } else {
      const unsigned char g = image.at<unsigned char>(p);
      frame.colours_bgr.emplace_back(g, g, g);
    }
  }
  if (frame.descriptors.empty()) frame.descriptors = cv::Mat(0, kOrbDescriptorBytes, CV_8U);
  frame.grid = KeypointGrid(frame.keypoints, image.size());
  frame.map_points.assign(frame.size(), kNoMapPoint);
  frame.outlier.assign(frame.size(), false);
  return frame;
}

}  // namespace maskslam::detail
