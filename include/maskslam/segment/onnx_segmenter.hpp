#pragma once

// A segmentation network from an ONNX file, run by OpenCV's DNN module on the CPU. The network takes one
// 1 x 3 x H x W float image and returns 1 x C x h x w scores at the input's resolution or a fraction of it
// (the same fraction along both axes). See docs/segmenters.md for what OpenCV 4.6's ONNX importer refuses.

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "maskslam/concepts/segmenter.hpp"

namespace maskslam {

/// How pixels become network input: x_c = (p_c / 255 - mean_c) / std_c for each channel c the network sees.
enum class InputNormalisation {
  /// ImageNet statistics, mean (0.485, 0.456, 0.406) and std (0.229, 0.224, 0.225) for R, G, B (TernausNet-16).
  ImageNet,
  /// p / 127.5 - 1, values in [-1, 1] (the underwater seed's FCN8s).
  MinusOneToOne,
  /// p / 255, values in [0, 1].
  UnitRange,
};

/// The order of the three channels the network expects.
enum class ChannelOrder { Rgb, Bgr };

/// What the network's output holds.
enum class NetworkOutput {
  /// One channel of logits; a pixel is rejected where sigmoid(logit) > threshold.
  Logit,
  /// C class scores (logits or probabilities); a pixel is rejected where the arg max, which softmax does not
  /// change, is one of reject_classes.
  ClassScores,
};

/// A Segmenter that runs an ONNX network. Construction loads the model and runs one forward pass on a dummy
/// image to learn the output shape, so a model that cannot work fails at load, not on the first frame.
///
/// Copying loads an independent network from the model bytes read at construction (a cv::dnn::Net is a
/// shared handle whose forward pass writes internal buffers, so two owners must not share one); that costs
/// about one model load and no file access. Moving transfers the network; a moved-from OnnxSegmenter may
/// only be assigned to or destroyed.
class OnnxSegmenter {
 public:
  struct Options {
    /// The .onnx file.
    std::string model_path;
    /// The network input is resized to exactly this size when it is non-empty; otherwise the frame is
    /// resized to processing_width and padded (edge pixels replicated) on the right and bottom to a multiple of
    /// size_multiple, and the padding is cut off the output again.
    cv::Size input_size{};
    /// Frame width the network sees when input_size is empty (aspect ratio kept; 0 = the frame's own width).
    int processing_width = 320;
    /// Height and width of the network input are padded to a multiple of this (1 = no padding), e.g. 32
    /// for five 2x2 poolings.
    int size_multiple = 32;
    ChannelOrder channel_order = ChannelOrder::Rgb;
    InputNormalisation normalisation = InputNormalisation::ImageNet;
    NetworkOutput output = NetworkOutput::Logit;
    /// Logit output: the sigmoid probability above which a pixel is rejected, in (0, 1).
    double threshold = 0.5;
    /// ClassScores output: the number of classes the model must produce (0 = any number >= 2).
    int class_count = 0;
    /// ClassScores output: the class indices whose pixels are rejected; each < the model's class count.
    std::vector<int> reject_classes;
    /// OpenCV worker threads for the forward pass (cv::setNumThreads around it, restored afterwards; that
    /// setting is process-wide in OpenCV); 0 leaves OpenCV's setting alone.
    int threads = 0;
  };

  /// InputError when the options are inconsistent, the file is missing or not a model OpenCV can import,
  /// or the output does not fit the options (its rank, its channel count, a reject class outside it, a
  /// spatial size that is not one fraction of the input's); the message says what was expected and found.
  explicit OnnxSegmenter(const Options& options);
  OnnxSegmenter(const OnnxSegmenter& other);
  OnnxSegmenter& operator=(const OnnxSegmenter& other);
  OnnxSegmenter(OnnxSegmenter&&) noexcept;
  OnnxSegmenter& operator=(OnnxSegmenter&&) noexcept;
  ~OnnxSegmenter();

  /// Accepts CV_8UC3 (BGR) and CV_8UC1 (replicated to three channels); InputError for an empty image,
  /// any other type, or a frame the network cannot process (e.g. a size its fixed reshapes do not allow).
  cv::Mat segment(const SegmentationInput& input);

  /// The network input size used for a frame of `frame_size` (after resizing and padding).
  cv::Size network_input_size(const cv::Size& frame_size) const;
  /// Channels of the model's output, learned at load.
  int output_channels() const;

  const Options& options() const { return options_; }

 private:
  struct Network;
  Options options_;
  std::unique_ptr<Network> network_;
};

}  // namespace maskslam
