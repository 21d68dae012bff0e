// maskslam-label: writes one mask per image (255 = reject) for hand correction, the way the underwater seed
// bootstrapped its dataset.
//
//   maskslam-label --method endoscope|motion|underwater|ternausnet|icnet|fcn8s [--model FILE] [--segmentation-size WxH]
//                  --out DIR IMAGES...
//
// DIR/NAME.png is the mask of IMAGES/NAME.EXT. `motion` compares consecutive images in the order given,
// so the first mask of a motion run is empty. The network methods use models/ (segment/network_presets.hpp)
// unless --model names another ONNX file.

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <string>
#include <vector>

#include "maskslam/app/policy_registry.hpp"
#include "maskslam/error.hpp"
#include "maskslam/io/command_line.hpp"

namespace {

namespace fs = std::filesystem;

constexpr const char* kUsage =
    "usage: maskslam-label --method endoscope|motion|underwater|ternausnet|icnet|fcn8s [--model FILE]\n"
    "                      [--segmentation-size WxH] --out DIR IMAGES...\n"
    "Writes DIR/NAME.png (CV_8UC1, 255 = reject) for every IMAGES/NAME.EXT. motion uses the images in the\n"
    "order given, as consecutive frames. ternausnet, icnet and fcn8s run the shipped networks (models/, or\n"
    "$MASKSLAM_MODEL_DIR), or the ONNX file given by --model, at their manifest's input size or at\n"
    "--segmentation-size.\n";

struct Arguments {
  std::string method;
  std::string model;
  cv::Size segmentation_size;
  fs::path out;
  std::vector<fs::path> images;
};

Arguments parse(int argc, char** argv) {
  Arguments arguments;
  for (int i = 1; i < argc; ++i) {
    const std::string argument = argv[i];
    if (argument == "--help" || argument == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    }
    if (argument == "--method" || argument == "--model" || argument == "--segmentation-size" || argument == "--out") {
      if (i + 1 == argc) throw maskslam::InputError(argument + " needs a value");
      const std::string value = argv[++i];
      if (argument == "--method") {
        arguments.method = value;
      } else if (argument == "--model") {
        arguments.model = value;
      } else if (argument == "--segmentation-size") {
        arguments.segmentation_size = maskslam::parse_size(argument, value, 16, 4096);
      } else {
        arguments.out = value;
      }
    } else if (argument.starts_with("--")) {
      throw maskslam::InputError("unknown option " + argument);
    } else {
      arguments.images.emplace_back(argument);
    }
  }
  if (arguments.method.empty() || arguments.out.empty() || arguments.images.empty()) {
    throw maskslam::InputError("--method, --out and at least one image are required");
  }
  return arguments;
}

// The registry's segmenters but the two with nothing to label: none (all static) and gt (needs the masks).
maskslam::AnySegmenter make_segmenter(const std::string& method, const std::string& model, cv::Size network_input) {
  if (method == "none" || method == "gt") {
    throw maskslam::InputError("--method " + method + " has nothing to label (expected endoscope, motion, underwater, "
                               "ternausnet, icnet or fcn8s)");
  }
  return maskslam::make_segmenter(method, model, network_input);
}

int run(const Arguments& arguments) {
  maskslam::AnySegmenter segmenter = make_segmenter(arguments.method, arguments.model, arguments.segmentation_size);
  std::set<fs::path> outputs;
  for (const fs::path& image : arguments.images) {
    const fs::path output = arguments.out / image.filename().replace_extension(".png");
    if (!outputs.insert(output).second) {
      throw maskslam::InputError("two images would both write " + output.string(), image.string());
    }
  }
  fs::create_directories(arguments.out);
  for (std::size_t i = 0; i < arguments.images.size(); ++i) {
    const fs::path& path = arguments.images[i];
    const cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
    if (image.empty()) throw maskslam::InputError("cannot read the image", path.string());
    const cv::Mat mask = segmenter.segment(maskslam::SegmentationInput{image, static_cast<double>(i)});
    const fs::path output = arguments.out / path.filename().replace_extension(".png");
    if (!cv::imwrite(output.string(), mask)) throw maskslam::InputError("cannot write the mask", output.string());
    std::printf("%s -> %s (%.1f%% rejected)\n", path.string().c_str(), output.string().c_str(),
                100.0 * cv::countNonZero(mask) / static_cast<double>(mask.total()));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Arguments arguments;
  try {
    arguments = parse(argc, argv);
  } catch (const maskslam::InputError& error) {
    std::fprintf(stderr, "maskslam-label: %s\n%s", error.what(), kUsage);
    return 2;
  }
  try {
    return run(arguments);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "maskslam-label: %s\n", error.what());
    return 1;
  }
}
