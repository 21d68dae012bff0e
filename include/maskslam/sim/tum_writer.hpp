#pragma once

#include <functional>
#include <string>

#include "maskslam/io/file_sequence.hpp"
#include "maskslam/sim/world.hpp"

namespace maskslam {

/// Renders every frame of `world` into `directory` in TUM RGB-D layout: rgb/, depth/ (16-bit, 0 where the
/// depth is unknown or beyond 65535 / kTumDepthScale = 13.1 m) and mask/ (255 = untrusted) PNGs sharing
/// one name per frame; rgb.txt, depth.txt and mask.txt ("timestamp path" lines); groundtruth.txt
/// (T_world_camera, TUM format); camera.yaml (ORB-SLAM2 settings). Creates the directories; throws
/// InputError when a file cannot be written. `progress`, when set, is called after each frame.
void write_tum_sequence(const World& world, const std::string& directory,
                        const std::function<void(const RenderedFrame&)>& progress = {});

/// The 16-bit TUM depth image of a CV_32FC1 depth in metres.
cv::Mat tum_depth_image(const cv::Mat& depth_metres);

/// A picture of one frame for people: the image, the image with the mask in red, and the depth in false
/// colour (near = warm, 0 = black), side by side (CV_8UC3, three times the width).
cv::Mat preview_image(const RenderedFrame& frame);

}  // namespace maskslam
