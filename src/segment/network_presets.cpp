#include "maskslam/segment/network_presets.hpp"

#include <cstdlib>
#include <opencv2/core/persistence.hpp>
#include <system_error>

#include "maskslam/error.hpp"

namespace maskslam {
namespace {

std::string model_or_default(const std::string& model_path, const char* file_name) {
  return model_path.empty() ? default_model_path(file_name) : model_path;
}

std::vector<int> integers(const cv::FileNode& node) {
  std::vector<int> values;
  for (const cv::FileNode& value : node) values.push_back(static_cast<int>(value));
  return values;
}

[[noreturn]] void manifest_error(const std::string& what, const std::string& path) {
  throw InputError("network manifest: " + what, path);
}

}  // namespace

std::vector<int> cityscapes::movable_classes() {
  return {kPerson, kRider, kCar, kTruck, kBus, kTrain, kMotorcycle, kBicycle};
}

OnnxSegmenter::Options with_manifest(OnnxSegmenter::Options options) {
  const std::string path = std::filesystem::path(options.model_path).replace_extension(".json").string();
  std::error_code error;
  if (options.model_path.empty() || !std::filesystem::is_regular_file(path, error)) return options;
  cv::FileStorage manifest;
  try {
    manifest.open(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
  } catch (const cv::Exception& parse_error) {
    manifest_error(std::string("cannot parse it: ") + parse_error.err, path);
  }
  if (!manifest.isOpened()) manifest_error("cannot open it", path);
  const cv::FileNode input = manifest["input"], output = manifest["output"];

  const std::vector<int> input_shape = integers(input["shape"]);
  if (!input_shape.empty()) {
    if (input_shape.size() != 4 || input_shape[2] < 1 || input_shape[3] < 1) {
      manifest_error("input.shape has " + std::to_string(input_shape.size()) + " values, expected [1, 3, H, W]", path);
    }
    options.input_size = cv::Size(input_shape[3], input_shape[2]);
  }
  if (const std::string order = input["channel_order"].string(); !order.empty()) {
    if (order != "RGB" && order != "BGR") manifest_error("input.channel_order '" + order + "', expected RGB or BGR", path);
    options.channel_order = order == "RGB" ? ChannelOrder::Rgb : ChannelOrder::Bgr;
  }
  if (const std::string kind = input["normalisation"]["kind"].string(); !kind.empty()) {
    if (kind != "imagenet" && kind != "signed") {
      manifest_error("input.normalisation.kind '" + kind + "', expected imagenet or signed", path);
    }
    options.normalisation = kind == "imagenet" ? InputNormalisation::ImageNet : InputNormalisation::MinusOneToOne;
  }
  if (const std::string kind = output["kind"].string(); !kind.empty()) {
    if (kind != "logit" && kind != "classes") manifest_error("output.kind '" + kind + "', expected logit or classes", path);
    options.output = kind == "logit" ? NetworkOutput::Logit : NetworkOutput::ClassScores;
  }
  const std::vector<int> output_shape = integers(output["shape"]);
  if (options.output == NetworkOutput::ClassScores) {
    if (output_shape.size() >= 2) options.class_count = output_shape[1];
    const std::vector<int> rejected = integers(output["reject_classes"]);
    if (!rejected.empty()) options.reject_classes = rejected;
  } else {
    options.class_count = 0;
    options.reject_classes.clear();
  }
  return options;
}

namespace {

// What the three seeds' networks share: RGB input 320 pixels wide, padded to the network's multiple.
OnnxSegmenter::Options seed_network(const std::string& model_path, const char* default_file, int size_multiple,
                                    InputNormalisation normalisation, NetworkOutput output) {
  OnnxSegmenter::Options options;
  options.model_path = model_or_default(model_path, default_file);
  options.processing_width = 320;
  options.size_multiple = size_multiple;
  options.channel_order = ChannelOrder::Rgb;
  options.normalisation = normalisation;
  options.output = output;
  return options;
}

}  // namespace

OnnxSegmenter::Options ternausnet16_options(const std::string& model_path) {
  return with_manifest(seed_network(model_path, "endoscope_ternausnet16_small.onnx", 32, InputNormalisation::ImageNet,
                                    NetworkOutput::Logit));
}

OnnxSegmenter::Options icnet_options(const std::string& model_path) {
  OnnxSegmenter::Options options = seed_network(model_path, "driving_icnet_small.onnx", 32,
                                                InputNormalisation::ImageNet, NetworkOutput::ClassScores);
  options.class_count = cityscapes::kClassCount;
  options.reject_classes = cityscapes::movable_classes();
  return with_manifest(options);
}

OnnxSegmenter::Options fcn8s_options(const std::string& model_path) {
  return with_manifest(seed_network(model_path, "underwater_fcn8s_small.onnx", 16, InputNormalisation::MinusOneToOne,
                                    NetworkOutput::Logit));
}

}  // namespace maskslam
