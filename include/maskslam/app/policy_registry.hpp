#pragma once

/// The names the programs give policies and the policies those names make: one list for maskslam-slam, the
/// domain programs and maskslam-label. Programs hold what it makes as AnySegmenter and AnyRejector, so they
/// instantiate RuntimeSlam<B> (presets.hpp) once per backend instead of one System per combination.

#include <opencv2/core/types.hpp>
#include <span>
#include <string>
#include <string_view>

#include "maskslam/reject/any_rejector.hpp"
#include "maskslam/reject/mask_rejector.hpp"
#include "maskslam/segment/any_segmenter.hpp"

namespace maskslam {

/// none, gt, endoscope, motion, underwater, ternausnet, icnet, fcn8s.
std::span<const std::string_view> segmenter_names();
/// none, mask, epipolar, mask+epipolar.
std::span<const std::string_view> rejector_names();
/// ceres, none.
std::span<const std::string_view> backend_names();
/// The names joined by `separator`, for usage texts and error messages.
std::string joined(std::span<const std::string_view> names, std::string_view separator);

/// True for ternausnet, icnet and fcn8s: the ONNX networks, the segmenters that take a model file.
bool is_network_segmenter(std::string_view name);

/// The segmenter called `name` (NoSegmenter, GroundTruthMasks, EndoscopeSegmenter, MotionSegmenter,
/// UnderwaterSegmenter, or OnnxSegmenter with segment/network_presets.hpp's options). `model` is the ONNX
/// file of a network segmenter; empty means the shipped one. A non-empty `network_input` replaces the size the
/// network's manifest gives (OnnxSegmenter::Options::input_size), so a network runs at a larger input than it
/// ships with. InputError for an unknown name, a model or a network input given to a weight-free segmenter, or
/// a model OnnxSegmenter refuses (among them a network that cannot run at `network_input`).
AnySegmenter make_segmenter(std::string_view name, const std::string& model = {}, cv::Size network_input = {});

/// The rejector called `name` (NoRejector, MaskRejector, EpipolarRejector, or the mask then the epipolar
/// check); the mask stages take `mask`, the epipolar stage its defaults. InputError for an unknown name or
/// invalid options.
AnyRejector make_rejector(std::string_view name, const MaskRejectorOptions& mask = {});

}  // namespace maskslam
