#pragma once

// The network paths of the three domains: OnnxSegmenter options that match the seeds' networks, and where
// their shipped models are found.
//
// Without a manifest the presets follow the seeds: TernausNet-16 and FCN8s give 1 x 1 x H x W logits,
// positive = reject (instrument; water or moving thing); ICNet gives 1 x 19 x h x w Cityscapes train-id
// scores. A model trained by tools/train ships a manifest beside it (NAME.json for NAME.onnx) that states its
// own input size, normalisation, output kind, classes and reject classes; the presets then follow it.

#include <filesystem>
#include <string>
#include <vector>

#include "maskslam/model_files.hpp"
#include "maskslam/segment/onnx_segmenter.hpp"

namespace maskslam {

/// Cityscapes train ids, the 19 classes ICNet is trained on.
namespace cityscapes {
enum TrainId : int {
  kRoad, kSidewalk, kBuilding, kWall, kFence, kPole, kTrafficLight, kTrafficSign, kVegetation, kTerrain, kSky,
  kPerson, kRider, kCar, kTruck, kBus, kTrain, kMotorcycle, kBicycle,
};
inline constexpr int kClassCount = 19;
/// The classes that can move on their own: person, rider, car, truck, bus, train, motorcycle, bicycle.
std::vector<int> movable_classes();
}  // namespace cityscapes

/// `options` with what the manifest beside options.model_path (same stem, .json) says of the network, when
/// there is one: input.shape [1, 3, H, W] -> input_size; input.channel_order "RGB"/"BGR";
/// input.normalisation.kind "imagenet"/"signed"; output.kind "logit"/"classes", output.shape[1] ->
/// class_count, output.reject_classes. InputError for a manifest OpenCV cannot parse or one with values
/// outside these.
OnnxSegmenter::Options with_manifest(OnnxSegmenter::Options options);

/// TernausNet-16 instrument masks: RGB, ImageNet mean/std, 320 wide padded to a multiple of 32 (five
/// poolings), one logit channel. An empty path means models/endoscope_ternausnet16_small.onnx.
OnnxSegmenter::Options ternausnet16_options(const std::string& model_path = {});

/// ICNet Cityscapes classes: RGB, ImageNet mean/std, 320 wide padded to a multiple of 32, 19 class scores,
/// rejecting cityscapes::movable_classes(), or the manifest's classes. An empty path means
/// models/driving_icnet_small.onnx.
OnnxSegmenter::Options icnet_options(const std::string& model_path = {});

/// The underwater seed's FCN8s: RGB, [-1, 1], 320 wide padded to a multiple of 16, one logit channel
/// (positive = water or moving thing). An empty path means models/underwater_fcn8s_small.onnx.
/// All three presets apply with_manifest().
OnnxSegmenter::Options fcn8s_options(const std::string& model_path = {});

}  // namespace maskslam
