#include "maskslam/app/policy_registry.hpp"

#include <algorithm>
#include <array>

#include "maskslam/error.hpp"
#include "maskslam/reject/chained_rejector.hpp"
#include "maskslam/reject/epipolar_rejector.hpp"
#include "maskslam/reject/no_rejector.hpp"
#include "maskslam/segment/endoscope.hpp"
#include "maskslam/segment/ground_truth.hpp"
#include "maskslam/segment/motion.hpp"
#include "maskslam/segment/network_presets.hpp"
#include "maskslam/segment/no_segmenter.hpp"
#include "maskslam/segment/onnx_segmenter.hpp"
#include "maskslam/segment/underwater.hpp"

namespace maskslam {
namespace {

constexpr std::array<std::string_view, 8> kSegmenters{"none",       "gt",         "endoscope", "motion",
                                                      "underwater", "ternausnet", "icnet",     "fcn8s"};
constexpr std::array<std::string_view, 4> kRejectors{"none", "mask", "epipolar", "mask+epipolar"};
constexpr std::array<std::string_view, 2> kBackends{"ceres", "none"};

[[noreturn]] void unknown(std::string_view what, std::string_view name, std::span<const std::string_view> known) {
  throw InputError("unknown " + std::string(what) + " " + std::string(name) + " (expected " + joined(known, ", ") +
                   ")");
}

}  // namespace

std::span<const std::string_view> segmenter_names() { return kSegmenters; }
std::span<const std::string_view> rejector_names() { return kRejectors; }
std::span<const std::string_view> backend_names() { return kBackends; }

std::string joined(std::span<const std::string_view> names, std::string_view separator) {
  std::string text;
  for (std::string_view name : names) {
    if (!text.empty()) text += separator;
    text += name;
  }
  return text;
}

bool is_network_segmenter(std::string_view name) { return name == "ternausnet" || name == "icnet" || name == "fcn8s"; }

AnySegmenter make_segmenter(std::string_view name, const std::string& model, cv::Size network_input) {
  if (std::find(kSegmenters.begin(), kSegmenters.end(), name) == kSegmenters.end()) {
    unknown("segmenter", name, kSegmenters);
  }
  if ((!model.empty() || network_input != cv::Size()) && !is_network_segmenter(name)) {
    throw InputError(std::string(model.empty() ? "a network input size" : "a model file") +
                     " applies to the network segmenters only (ternausnet, icnet, fcn8s), not to " + std::string(name));
  }
  const auto network = [&](OnnxSegmenter::Options options) {
    if (network_input != cv::Size()) options.input_size = network_input;
    return OnnxSegmenter(options);
  };
  if (name == "ternausnet") return network(ternausnet16_options(model));
  if (name == "icnet") return network(icnet_options(model));
  if (name == "fcn8s") return network(fcn8s_options(model));
  if (name == "endoscope") return EndoscopeSegmenter();
  if (name == "motion") return MotionSegmenter();
  if (name == "underwater") return UnderwaterSegmenter();
  if (name == "gt") return GroundTruthMasks();
  return NoSegmenter();
}

AnyRejector make_rejector(std::string_view name, const MaskRejectorOptions& mask) {
  if (name == "none") return NoRejector();
  if (name == "mask") return MaskRejector(mask);
  if (name == "epipolar") return EpipolarRejector();
  if (name == "mask+epipolar") return ChainedRejector(MaskRejector(mask), EpipolarRejector());
  unknown("rejector", name, kRejectors);
}

}  // namespace maskslam
