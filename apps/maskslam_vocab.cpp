// maskslam-vocab: trains the ORB vocabulary that indexes keyframes for relocalisation.

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "maskslam/error.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/io/command_line.hpp"
#include "maskslam/place/vocabulary.hpp"
#include "maskslam/sim/world.hpp"

namespace {

constexpr const char* kUsage =
    "usage: maskslam-vocab --out FILE [--images DIR]... [--synthetic-frames N] [--branching K] [--depth L]\n"
    "                      [--seed S]\n"
    "Extracts ORB features (1000 per image, as the System does at 640x480) and trains a vocabulary of\n"
    "K^L words (default 10^4). Without --images it trains on the three synthetic worlds, static and with\n"
    "moving objects, seeds 101 and 102, N frames of each (default 24, every 10th frame of the path);\n"
    "with --images, on every .png/.jpg/.jpeg in the folders (and on the worlds only if N is given).\n"
    "The same arguments give a byte-identical file.\n";

void add_synthetic(int frames, const maskslam::OrbExtractor& extractor, std::vector<cv::Mat>& descriptors) {
  constexpr int kFrameStep = 10;
  for (const char* kind : {"endoscope", "driving", "underwater"}) {
    for (std::uint64_t seed : {101, 102}) {
      for (bool moving : {false, true}) {
        maskslam::WorldOptions options;
        options.seed = seed;
        options.moving_objects = moving;
        options.frames = frames * kFrameStep;
        const maskslam::World world = maskslam::make_world(kind, options);
        for (int i = 0; i < frames; ++i) {
          descriptors.push_back(extractor.extract(world.render(i * kFrameStep).image).descriptors);
        }
      }
    }
  }
}

void add_images(const std::string& directory, const maskslam::OrbExtractor& extractor,
                std::vector<cv::Mat>& descriptors) {
  if (!std::filesystem::is_directory(directory)) throw maskslam::InputError("--images: not a folder", directory);
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(directory)) {
    std::string extension = entry.path().extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(), ::tolower);
    if (extension == ".png" || extension == ".jpg" || extension == ".jpeg") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw maskslam::InputError("--images: no .png or .jpg files", directory);
  for (const auto& file : files) {
    const cv::Mat image = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
    if (image.empty()) throw maskslam::InputError("cannot read the image", file.string());
    descriptors.push_back(extractor.extract(image).descriptors);
  }
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string out;
    std::vector<std::string> image_folders;
    int synthetic_frames = -1;
    int seed = 1;
    maskslam::VocabularyOptions options;
    for (int i = 1; i < argc; ++i) {
      const std::string flag = argv[i];
      if (flag == "--help" || flag == "-h") {
        std::cout << kUsage;
        return 0;
      }
      if (i + 1 >= argc) throw maskslam::UsageError(flag + " needs a value (or is unknown)");
      const std::string value = argv[++i];
      if (flag == "--out") out = value;
      else if (flag == "--images") image_folders.push_back(value);
      else if (flag == "--synthetic-frames") synthetic_frames = maskslam::parse_integer(flag, value);
      else if (flag == "--branching") options.branching = maskslam::parse_integer(flag, value);
      else if (flag == "--depth") options.depth = maskslam::parse_integer(flag, value);
      else if (flag == "--seed") seed = maskslam::parse_integer(flag, value);
      else throw maskslam::UsageError("unknown option " + flag);
      if (synthetic_frames < -1 || seed < 0) throw maskslam::UsageError(flag + ": '" + value + "' is negative");
    }
    if (out.empty()) {
      std::cerr << kUsage;
      return 2;
    }
    if (synthetic_frames < 0) synthetic_frames = image_folders.empty() ? 24 : 0;
    options.seed = std::uint64_t(seed);
    const auto start = std::chrono::steady_clock::now();
    const maskslam::OrbExtractor extractor;
    std::vector<cv::Mat> descriptors;
    if (synthetic_frames > 0) add_synthetic(synthetic_frames, extractor, descriptors);
    for (const std::string& folder : image_folders) add_images(folder, extractor, descriptors);
    std::size_t rows = 0;
    for (const cv::Mat& d : descriptors) rows += std::size_t(d.rows);
    const auto extracted = std::chrono::steady_clock::now();
    const maskslam::Vocabulary vocabulary = maskslam::Vocabulary::train(descriptors, options);
    const auto trained = std::chrono::steady_clock::now();
    vocabulary.save(out);
    const auto seconds = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
    std::cout << "vocabulary: " << vocabulary.word_count() << " words, " << vocabulary.node_count() << " nodes from "
              << rows << " descriptors of " << descriptors.size() << " images; rendering and extraction "
              << seconds(start, extracted) << " s, training " << seconds(extracted, trained) << " s -> " << out
              << "\n";
    return 0;
  } catch (const maskslam::UsageError& e) {
    std::cerr << "maskslam-vocab: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "maskslam-vocab: " << e.what() << "\n";
    return 1;
  }
}
