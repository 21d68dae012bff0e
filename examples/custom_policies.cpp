// The template design with policies a user writes: a segmenter that grows the dataset's own masks by a
// margin, and a rejector that also drops keypoints in a band at the top of the image (where an endoscope
// burns in its overlay text). Both are checked against the concepts at compile time and the segmenter
// against the conformance suite at run time; then System<...> tracks a rendered endoscope world with them.
//   custom_policies [FRAMES]   (default 120; exit 1 if a check fails, initialisation takes over a quarter of
//   the frames or under 95 % of the frames after it track)
#include <algorithm>
#include <cstdint>
#include <iostream>
#include <maskslam/io/command_line.hpp>
#include <maskslam/maskslam.hpp>
#include <maskslam/sim/synthetic_sequence.hpp>
#include <maskslam/sim/world.hpp>
#include <maskslam/testing/segmenter_conformance.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

// The ground-truth mask grown by `margin` pixels: masks drawn by hand or by a renderer leave a rim out.
struct GrownMaskSegmenter {
  int margin = 3;

  cv::Mat segment(const maskslam::SegmentationInput& input) const {
    // The Segmenter contract: 8-bit grey or BGR frames, anything else an InputError (the suite checks it).
    if (input.image.empty() || (input.image.type() != CV_8UC1 && input.image.type() != CV_8UC3)) {
      throw maskslam::InputError("GrownMaskSegmenter: expected a CV_8UC1 or CV_8UC3 image");
    }
    if (input.ground_truth_mask == nullptr || input.ground_truth_mask->empty()) {
      return cv::Mat::zeros(input.image.size(), CV_8UC1);  // nothing known to move
    }
    cv::Mat mask = *input.ground_truth_mask != 0;  // a new buffer: the caller may keep it
    const int side = 2 * margin + 1;
    cv::dilate(mask, mask, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(side, side)));
    return mask;
  }
};
static_assert(maskslam::check_segmenter<GrownMaskSegmenter>());

// Drops keypoints on masked pixels and in the top `band_rows` rows.
struct OverlayBandRejector {
  int band_rows = 16;

  std::vector<bool> keep(const std::vector<cv::KeyPoint>& keypoints, const maskslam::RejectionContext& context) const {
    maskslam::validate_rejection_input(keypoints, context, "OverlayBandRejector");
    std::vector<bool> kept(keypoints.size(), true);
    for (std::size_t i = 0; i < keypoints.size(); ++i) {
      const cv::Point pixel = maskslam::keypoint_pixel(keypoints[i], context.image_size);
      const bool masked = !context.mask.empty() && context.mask.at<std::uint8_t>(pixel) != 0;
      kept[i] = !masked && pixel.y >= band_rows;
    }
    return kept;
  }

  // Optional: the extractor then spends no features where keep() would drop them.
  cv::Mat extraction_mask(const cv::Mat& mask) const {
    cv::Mat avoid = mask != 0;
    avoid.rowRange(0, std::clamp(band_rows, 0, avoid.rows)).setTo(255);
    return avoid;
  }
};
static_assert(maskslam::check_feature_rejector<OverlayBandRejector>());
static_assert(maskslam::ProvidesExtractionMask<OverlayBandRejector>);

using MySlam = maskslam::System<GrownMaskSegmenter, OverlayBandRejector, maskslam::CeresBackend>;

int main(int argc, char** argv) {
  try {
    const int frames = argc > 1 ? maskslam::parse_integer("FRAMES", argv[1]) : 120;
    const auto report = maskslam::testing::check_segmenter_conformance(
        [] { return GrownMaskSegmenter{}; }, maskslam::testing::conformance_frames());
    std::cout << report.summary() << "\n";
    if (!report.passed()) return 1;

    maskslam::WorldOptions options;
    options.width = 320;
    options.height = 240;
    options.frames = frames;
    const maskslam::World world = maskslam::make_world("endoscope", options);
    maskslam::SystemOptions config = maskslam::endoscope_options();
    config.deterministic = true;
    MySlam slam(world.camera(), config, GrownMaskSegmenter{.margin = 3}, OverlayBandRejector{.band_rows = 16});
    maskslam::SyntheticSequence sequence(world);
    int first_tracked = -1;
    int tracked = 0;
    for (int index = 0; auto frame = sequence.next(); ++index) {
      if (slam.track(*frame).state != maskslam::TrackingState::Ok) continue;
      ++tracked;
      if (first_tracked < 0) first_tracked = index;
    }
    slam.finish();
    const double rmse = maskslam::compute_ate(world.trajectory(), slam.trajectory()).error.rmse;
    std::cout << "custom policies: initialised at frame " << first_tracked << ", tracked " << tracked << " of the "
              << frames - first_tracked << " frames after, ATE " << rmse << " m\n";
    // The creeping endoscope camera needs a few dozen frames of parallax to initialise.
    const bool good = first_tracked >= 0 && first_tracked <= frames / 4 && tracked >= 0.95 * (frames - first_tracked);
    return good ? 0 : 1;
  } catch (const std::exception& error) {
    std::cerr << "custom_policies: " << error.what() << "\n";
    return 1;
  }
}
