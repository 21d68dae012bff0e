// maskslam-vocab: trains the ORB vocabulary that indexes keyframes for relocalisation.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "maskslam/error.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/io/command_line.hpp"
#include "maskslam/io/file_sequence.hpp"
#include "maskslam/place/vocabulary.hpp"
#include "maskslam/sim/world.hpp"

namespace {

constexpr const char* kUsage =
    "usage: maskslam-vocab --out FILE [--images PATH[,PATH...]]... [--scales S] [--synthetic-frames N]\n"
    "                      [--branching K] [--depth L] [--seed S]\n"
    "Extracts ORB features (1000 per image, as the System does at 640x480) and trains a vocabulary of\n"
    "K^L words (default 10^4). Without --images it trains on the three synthetic worlds, static and with\n"
    "moving objects, seeds 101 and 102, N frames of each (default 24, every 10th frame of the path);\n"
    "with --images, on the image files named and those in the folders and their subfolders (and on the\n"
    "worlds only if N is given): each fitted inside 640x480, and at S-1 further scales (default S 1) inside\n"
    "twice the previous bound and cut into 640x480 windows, never enlarged (a scale magnifying less than one\n"
    "ORB pyramid level, 1.2x, beyond the previous is left out).\n"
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

// Photographs are larger than the frames the System tracks, and ORB's pyramid spans only a factor of about
// 3.6; so each is fitted inside 640x480 (never enlarged), and at every further scale inside twice the
// previous bound, then cut into 640x480 windows: the vocabulary sees both the whole scene and its detail at
// the scale of a frame.
void add_images(const std::vector<std::string>& paths, int scales, const maskslam::OrbExtractor& extractor,
                std::vector<cv::Mat>& descriptors) {
  constexpr int kWidth = 640;
  constexpr int kHeight = 480;
  for (const auto& file : maskslam::detail::image_files(paths, "--images")) {
    const cv::Mat image = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
    if (image.empty()) throw maskslam::InputError("cannot read the image", file.string());
    double previous_fit = 0.0;
    for (int scale = 0; scale < scales; ++scale) {
      // A scale that magnifies less than one pyramid level beyond the previous one shows nothing new.
      if (previous_fit * extractor.options().scale_factor >= 1.0) break;
      const double fit = std::min({double(kWidth << scale) / image.cols, double(kHeight << scale) / image.rows, 1.0});
      previous_fit = fit;
      // An extreme aspect ratio would fit to zero pixels across, which OpenCV reports without the file's name.
      if (std::lround(fit * image.cols) < 1 || std::lround(fit * image.rows) < 1) {
        throw maskslam::InputError("is too narrow to fit inside 640x480 (" + std::to_string(image.cols) + "x" +
                                       std::to_string(image.rows) + ")",
                                   file.string());
      }
      cv::Mat scaled;
      cv::resize(image, scaled, cv::Size(), fit, fit, cv::INTER_AREA);
      const int across = (scaled.cols + kWidth - 1) / kWidth;
      const int down = (scaled.rows + kHeight - 1) / kHeight;
      const int width = std::min(kWidth, scaled.cols);
      const int height = std::min(kHeight, scaled.rows);
      // Windows spread evenly from edge to edge, overlapping where the size is not a multiple.
      for (int row = 0; row < down; ++row) {
        for (int column = 0; column < across; ++column) {
          const int x = across > 1 ? column * (scaled.cols - width) / (across - 1) : 0;
          const int y = down > 1 ? row * (scaled.rows - height) / (down - 1) : 0;
          descriptors.push_back(extractor.extract(scaled(cv::Rect(x, y, width, height)).clone()).descriptors);
        }
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string out;
    std::vector<std::string> image_paths;
    int scales = 1;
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
      else if (flag == "--images") {
        for (std::string& path : maskslam::split_list(value)) image_paths.push_back(std::move(path));
      } else if (flag == "--scales") scales = maskslam::parse_integer(flag, value);
      else if (flag == "--synthetic-frames") synthetic_frames = maskslam::parse_integer(flag, value);
      else if (flag == "--branching") options.branching = maskslam::parse_integer(flag, value);
      else if (flag == "--depth") options.depth = maskslam::parse_integer(flag, value);
      else if (flag == "--seed") seed = maskslam::parse_integer(flag, value);
      else throw maskslam::UsageError("unknown option " + flag);
      if (synthetic_frames < -1 || seed < 0) throw maskslam::UsageError(flag + ": '" + value + "' is negative");
      if (scales < 1 || scales > 4) throw maskslam::UsageError("--scales: '" + value + "' is not 1..4");
    }
    if (out.empty()) {
      std::cerr << kUsage;
      return 2;
    }
    if (synthetic_frames < 0) synthetic_frames = image_paths.empty() ? 24 : 0;
    options.seed = std::uint64_t(seed);
    const auto start = std::chrono::steady_clock::now();
    const maskslam::OrbExtractor extractor;
    std::vector<cv::Mat> descriptors;
    if (synthetic_frames > 0) add_synthetic(synthetic_frames, extractor, descriptors);
    if (!image_paths.empty()) add_images(image_paths, scales, extractor, descriptors);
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
