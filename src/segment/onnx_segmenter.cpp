#include "maskslam/segment/onnx_segmenter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/core/utility.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <utility>

#include "maskslam/error.hpp"
#include "maskslam/segment/mask_ops.hpp"

namespace maskslam {

struct OnnxSegmenter::Network {
  std::vector<uchar> model_bytes;
  cv::dnn::Net net;
  int output_channels = 0;
};

namespace {

constexpr const char* kName = "OnnxSegmenter";

std::string size_text(int width, int height) { return std::to_string(width) + "x" + std::to_string(height); }

std::string shape_text(const cv::Mat& blob) {
  if (blob.dims == 0) return "an empty output";
  std::string text;
  for (int d = 0; d < blob.dims; ++d) text += (d ? " x " : "") + std::to_string(blob.size[d]);
  return text;
}

// OpenCV's messages span several lines with nested "> " prefixes; one line reads better inside ours.
std::string one_line(const cv::Exception& error) {
  std::string text;
  for (char c : error.err) {
    if (c == '\n') c = ' ';
    if (c == ' ' && !text.empty() && text.back() == ' ') continue;
    text += c;
  }
  return text;
}

[[noreturn]] void fail(const std::string& what, const std::string& model_path) {
  throw InputError(std::string(kName) + ": " + what, model_path);
}

void validate(const OnnxSegmenter::Options& o) {
  if (o.model_path.empty()) throw InputError(std::string(kName) + ": no model_path given");
  const bool fixed = o.input_size.width > 0 && o.input_size.height > 0;
  if (!fixed && (o.input_size.width != 0 || o.input_size.height != 0)) {
    fail("input_size " + size_text(o.input_size.width, o.input_size.height) +
             ", expected both sides > 0, or 0x0 for processing_width and size_multiple", o.model_path);
  }
  if (o.processing_width < 0 || o.size_multiple < 1 || o.threads < 0) {
    fail("processing_width = " + std::to_string(o.processing_width) + ", size_multiple = " +
             std::to_string(o.size_multiple) + ", threads = " + std::to_string(o.threads) +
             ", expected >= 0, >= 1 and >= 0",
         o.model_path);
  }
  if (!(o.threshold > 0.0 && o.threshold < 1.0)) {
    fail("threshold = " + std::to_string(o.threshold) + ", expected a probability in (0, 1)", o.model_path);
  }
  if (o.output == NetworkOutput::ClassScores) {
    if (o.class_count < 0 || o.class_count == 1) {
      fail("class_count = " + std::to_string(o.class_count) + ", expected 0 (any) or >= 2 classes", o.model_path);
    }
    if (o.reject_classes.empty()) fail("reject_classes is empty, so nothing could ever be rejected", o.model_path);
    for (int c : o.reject_classes) {
      if (c < 0 || (o.class_count > 0 && c >= o.class_count)) {
        fail("reject class " + std::to_string(c) + ", expected an index in [0, " +
                 std::to_string(o.class_count > 0 ? o.class_count : 0) + ")",
             o.model_path);
      }
    }
  }
}

std::vector<uchar> read_model_file(const std::string& path) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) fail("model file not found", path);
  std::ifstream in(path, std::ios::binary);
  std::vector<uchar> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) fail("cannot read the model file", path);
  if (bytes.empty()) fail("the model file is empty", path);
  return bytes;
}

cv::dnn::Net import_network(const std::vector<uchar>& bytes, const std::string& path) {
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNetFromONNX(bytes);
  } catch (const cv::Exception& error) {
    fail("OpenCV cannot import the model (see docs/segmenters.md for the importer's limits): " + one_line(error),
         path);
  }
  if (net.empty()) fail("OpenCV imported an empty network", path);
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  return net;
}

// cv::setNumThreads is process-wide, so the previous value is put back once the forward pass is done.
class ScopedThreadCount {
 public:
  explicit ScopedThreadCount(int threads) : threads_(threads), previous_(cv::getNumThreads()) {
    if (threads_ > 0) cv::setNumThreads(threads_);
  }
  ~ScopedThreadCount() {
    if (threads_ > 0) cv::setNumThreads(previous_);
  }
  ScopedThreadCount(const ScopedThreadCount&) = delete;
  ScopedThreadCount& operator=(const ScopedThreadCount&) = delete;

 private:
  int threads_;
  int previous_;
};

// Per output channel k: scale and offset of x_k = scale_k * p + offset_k, and which BGR channel p is.
cv::Matx34f normalisation_matrix(InputNormalisation normalisation, ChannelOrder order) {
  std::array<float, 3> scale{}, offset{};  // in R, G, B order
  for (int c = 0; c < 3; ++c) {
    switch (normalisation) {
      case InputNormalisation::ImageNet: {
        constexpr std::array<float, 3> mean{0.485f, 0.456f, 0.406f}, deviation{0.229f, 0.224f, 0.225f};
        scale[c] = 1.0f / (255.0f * deviation[c]);
        offset[c] = -mean[c] / deviation[c];
        break;
      }
      case InputNormalisation::MinusOneToOne:
        scale[c] = 1.0f / 127.5f;
        offset[c] = -1.0f;
        break;
      case InputNormalisation::UnitRange:
        scale[c] = 1.0f / 255.0f;
        offset[c] = 0.0f;
        break;
    }
  }
  cv::Matx34f matrix = cv::Matx34f::zeros();
  for (int k = 0; k < 3; ++k) {
    const int rgb = order == ChannelOrder::Rgb ? k : 2 - k;  // the colour network channel k carries
    const int bgr_source = 2 - rgb;
    matrix(k, bgr_source) = scale[rgb];
    matrix(k, 3) = offset[rgb];
  }
  return matrix;
}

cv::Size padded(const cv::Size& size, int multiple) {
  const auto up = [multiple](int v) { return (v + multiple - 1) / multiple * multiple; };
  return {up(size.width), up(size.height)};
}

// The output must be 1 x C x h x w with C fitting the options and (h, w) one fraction of the input size.
void check_output(const cv::Mat& output, const cv::Size& input, const OnnxSegmenter::Options& o) {
  if (output.dims != 4 || output.size[0] != 1) {
    fail("network output " + shape_text(output) + ", expected 4-D scores 1 x C x H x W", o.model_path);
  }
  const int channels = output.size[1], height = output.size[2], width = output.size[3];
  if (o.output == NetworkOutput::Logit && channels != 1) {
    fail("network output " + shape_text(output) + ", expected 1 logit channel (output = Logit), found " +
             std::to_string(channels),
         o.model_path);
  }
  if (o.output == NetworkOutput::ClassScores) {
    if (channels < 2 || (o.class_count > 0 && channels != o.class_count)) {
      fail("network output " + shape_text(output) + ", expected " +
               (o.class_count > 0 ? std::to_string(o.class_count) : std::string("at least 2")) +
               " class channels, found " + std::to_string(channels),
           o.model_path);
    }
    const int largest = *std::max_element(o.reject_classes.begin(), o.reject_classes.end());
    if (largest >= channels) {
      fail("reject class " + std::to_string(largest) + " does not exist: the network has " +
               std::to_string(channels) + " classes",
           o.model_path);
    }
  }
  const bool one_fraction = height > 0 && width > 0 && height <= input.height && width <= input.width &&
                            static_cast<long>(input.width) * height == static_cast<long>(input.height) * width;
  if (!one_fraction) {
    fail("network output " + size_text(width, height) + " for a " + size_text(input.width, input.height) +
             " input, expected the input's size or one fraction of it along both axes",
         o.model_path);
  }
}

}  // namespace

OnnxSegmenter::OnnxSegmenter(const Options& options) : options_(options) {
  validate(options_);
  network_ = std::make_unique<Network>();
  network_->model_bytes = read_model_file(options_.model_path);
  network_->net = import_network(network_->model_bytes, options_.model_path);

  // A frame of the processing width at 4:3 stands in for the frames to come.
  const int width = options_.processing_width > 0 ? options_.processing_width : 320;
  const cv::Size dummy = network_input_size(cv::Size(width, std::max(1, width * 3 / 4)));
  const int blob_shape[] = {1, 3, dummy.height, dummy.width};
  cv::Mat output;
  try {
    ScopedThreadCount threads(options_.threads);
    network_->net.setInput(cv::Mat(4, blob_shape, CV_32F, cv::Scalar(0.0)));
    output = network_->net.forward().clone();
  } catch (const cv::Exception& error) {
    fail("the model failed on a " + size_text(dummy.width, dummy.height) + " dummy input: " + one_line(error),
         options_.model_path);
  }
  check_output(output, dummy, options_);
  network_->output_channels = output.size[1];
}

OnnxSegmenter::OnnxSegmenter(const OnnxSegmenter& other) : options_(other.options_) {
  if (!other.network_) return;
  network_ = std::make_unique<Network>();
  network_->model_bytes = other.network_->model_bytes;
  network_->net = import_network(network_->model_bytes, options_.model_path);
  network_->output_channels = other.network_->output_channels;
}

OnnxSegmenter& OnnxSegmenter::operator=(const OnnxSegmenter& other) {
  if (this != &other) *this = OnnxSegmenter(other);
  return *this;
}

OnnxSegmenter::OnnxSegmenter(OnnxSegmenter&&) noexcept = default;
OnnxSegmenter& OnnxSegmenter::operator=(OnnxSegmenter&&) noexcept = default;
OnnxSegmenter::~OnnxSegmenter() = default;

cv::Size OnnxSegmenter::network_input_size(const cv::Size& frame_size) const {
  if (!options_.input_size.empty()) return options_.input_size;
  cv::Size working = frame_size;
  if (options_.processing_width > 0 && options_.processing_width != frame_size.width) {
    working = cv::Size(options_.processing_width,
                       std::max(1, static_cast<int>(std::lround(double(frame_size.height) * options_.processing_width /
                                                                frame_size.width))));
  }
  return padded(working, options_.size_multiple);
}

int OnnxSegmenter::output_channels() const { return network_ ? network_->output_channels : 0; }

cv::Mat OnnxSegmenter::segment(const SegmentationInput& input) {
  detail::check_segmentation_image(input.image, kName, true);
  if (!network_) throw std::logic_error("OnnxSegmenter: segment() on a moved-from segmenter");
  cv::Mat colour = input.image;
  if (colour.channels() == 1) cv::cvtColor(input.image, colour, cv::COLOR_GRAY2BGR);

  // The working image is what the network sees before padding; `valid` is its part of the padded input.
  cv::Mat working;
  if (!options_.input_size.empty()) {
    const bool shrinking = options_.input_size.area() < colour.size().area();
    cv::resize(colour, working, options_.input_size, 0, 0, shrinking ? cv::INTER_AREA : cv::INTER_LINEAR);
  } else {
    working = detail::resized_to_width(colour, options_.processing_width);
  }
  const cv::Size valid = working.size();
  const cv::Size network_size = padded(valid, options_.input_size.empty() ? options_.size_multiple : 1);
  if (network_size != valid) {
    cv::copyMakeBorder(working, working, 0, network_size.height - valid.height, 0, network_size.width - valid.width,
                       cv::BORDER_REPLICATE);
  }
  cv::Mat normalised;
  working.convertTo(normalised, CV_32F);
  cv::transform(normalised, normalised, normalisation_matrix(options_.normalisation, options_.channel_order));

  cv::Mat output;
  try {
    ScopedThreadCount threads(options_.threads);
    network_->net.setInput(cv::dnn::blobFromImage(normalised));
    output = network_->net.forward();
  } catch (const cv::Exception& error) {
    fail("the model failed on a " + size_text(network_size.width, network_size.height) + " input (from a " +
             size_text(input.image.cols, input.image.rows) + " frame): " + one_line(error),
         options_.model_path);
  }
  check_output(output, network_size, options_);

  const int channels = output.size[1], height = output.size[2], width = output.size[3];
  const cv::Rect kept(0, 0, std::max(1, static_cast<int>(std::lround(double(valid.width) * width / network_size.width))),
                      std::max(1, static_cast<int>(std::lround(double(valid.height) * height / network_size.height))));
  cv::Mat mask;
  if (options_.output == NetworkOutput::Logit) {
    // Bilinear logits before the threshold give smoother boundaries than a resized binary mask.
    const cv::Mat logits = cv::Mat(height, width, CV_32F, output.ptr<float>(0, 0))(kept);
    cv::Mat full;
    cv::resize(logits, full, input.image.size(), 0, 0, cv::INTER_LINEAR);
    const double logit_threshold = std::log(options_.threshold / (1.0 - options_.threshold));
    cv::compare(full, logit_threshold, mask, cv::CMP_GT);
    return mask;
  }
  std::vector<uchar> rejects(static_cast<std::size_t>(channels), 0);
  for (int c : options_.reject_classes) rejects[static_cast<std::size_t>(c)] = 255;
  std::vector<cv::Mat> planes;
  for (int c = 0; c < channels; ++c) planes.emplace_back(height, width, CV_32F, output.ptr<float>(0, c));
  cv::Mat small(kept.size(), CV_8UC1);
  for (int y = 0; y < kept.height; ++y) {
    uchar* row = small.ptr<uchar>(y);
    for (int x = 0; x < kept.width; ++x) {
      int best = 0;
      float best_score = planes[0].at<float>(y, x);
      for (int c = 1; c < channels; ++c) {
        const float score = planes[static_cast<std::size_t>(c)].at<float>(y, x);
        if (score > best_score) {
          best_score = score;
          best = c;
        }
      }
      row[x] = rejects[static_cast<std::size_t>(best)];
    }
  }
  cv::resize(small, mask, input.image.size(), 0, 0, cv::INTER_NEAREST);
  return mask;
}

}  // namespace maskslam
