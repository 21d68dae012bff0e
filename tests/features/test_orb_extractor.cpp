#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <iterator>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/eval/feature_difference.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/testing/synthetic_texture.hpp"

using maskslam::InputError;
using maskslam::OrbExtractor;
using maskslam::OrbExtractorOptions;
using maskslam::OrbFeatures;

namespace {

const cv::Size kVga(640, 480);

cv::Mat vga_texture() { return maskslam::synthetic_texture(kVga, 4); }

OrbExtractorOptions with(void (*edit)(OrbExtractorOptions&)) {
  OrbExtractorOptions options;
  edit(options);
  return options;
}

bool same_features(const OrbFeatures& a, const OrbFeatures& b) {
  if (a.keypoints.size() != b.keypoints.size()) return false;
  for (std::size_t i = 0; i < a.keypoints.size(); ++i) {
    const cv::KeyPoint& p = a.keypoints[i];
    const cv::KeyPoint& q = b.keypoints[i];
    if (p.pt != q.pt || p.octave != q.octave || p.angle != q.angle || p.response != q.response || p.size != q.size) {
      return false;
    }
  }
  return a.descriptors.empty() ? b.descriptors.empty() : cv::norm(a.descriptors, b.descriptors, cv::NORM_INF) == 0.0;
}

// Share of the grid cells (of `cell` pixels, over the image less an `inset` strip, where no keypoint can
// lie) that hold at least one keypoint.
double occupancy(const std::vector<cv::KeyPoint>& keypoints, cv::Size size, int cell, int inset) {
  const int cols = (size.width - 2 * inset) / cell;
  const int rows = (size.height - 2 * inset) / cell;
  std::vector<int> count(static_cast<std::size_t>(cols * rows), 0);
  for (const cv::KeyPoint& k : keypoints) {
    const int c = static_cast<int>(std::floor((k.pt.x - inset) / cell));
    const int r = static_cast<int>(std::floor((k.pt.y - inset) / cell));
    if (c >= 0 && r >= 0 && c < cols && r < rows) ++count[static_cast<std::size_t>(r * cols + c)];
  }
  return static_cast<double>(std::count_if(count.begin(), count.end(), [](int n) { return n > 0; })) /
         static_cast<double>(count.size());
}

// The level-0 image smoothed as cv::ORB smooths it: inside a reflected border, in place. OpenCV's in-place
// blur of a view differs from a plain GaussianBlur by one grey level at about 2% of the pixels, which flips
// a descriptor bit now and then; given the same smoothed pixels the descriptors must agree bit for bit.
cv::Mat smoothed_like_opencv_orb(const cv::Mat& image) {
  cv::Mat padded;
  cv::copyMakeBorder(image, padded, 32, 32, 32, 32, cv::BORDER_REFLECT_101);
  cv::Mat inner = padded(cv::Rect(32, 32, image.cols, image.rows));
  cv::GaussianBlur(inner, inner, cv::Size(7, 7), 2, 2, cv::BORDER_REFLECT_101);
  return inner;
}

}  // namespace

TEST_CASE("OrbExtractor rejects options outside their ranges", "[orb]") {
  CHECK_THROWS_AS(OrbExtractor(with([](OrbExtractorOptions& o) { o.n_features = 0; })), InputError);
  CHECK_THROWS_AS(OrbExtractor(with([](OrbExtractorOptions& o) { o.scale_factor = 1.0; })), InputError);
  CHECK_THROWS_AS(OrbExtractor(with([](OrbExtractorOptions& o) { o.scale_factor = std::nan(""); })), InputError);
  CHECK_THROWS_AS(OrbExtractor(with([](OrbExtractorOptions& o) { o.n_levels = 0; })), InputError);
  CHECK_THROWS_AS(OrbExtractor(with([](OrbExtractorOptions& o) { o.ini_th_fast = 256; })), InputError);
  CHECK_THROWS_AS(OrbExtractor(with([](OrbExtractorOptions& o) { o.min_th_fast = 21; })), InputError);
  CHECK_THROWS_AS(OrbExtractor(with([](OrbExtractorOptions& o) { o.min_th_fast = 0; })), InputError);
  CHECK_THROWS_AS(OrbExtractor(with([](OrbExtractorOptions& o) { o.cell_size = 4; })), InputError);
  const OrbExtractor extractor;
  CHECK(extractor.scale(0) == 1.0);
  CHECK(extractor.scale(7) == Approx(std::pow(1.2, 7)));
  CHECK(extractor.level_sigma2(2) == Approx(1.44 * 1.44));
}

TEST_CASE("OrbExtractor rejects unusable images and masks", "[orb]") {
  const OrbExtractor extractor;
  const cv::Mat image = vga_texture();
  CHECK_THROWS_AS(extractor.extract(cv::Mat()), InputError);
  CHECK_THROWS_AS(extractor.extract(cv::Mat(kVga, CV_16UC1, cv::Scalar(0))), InputError);
  CHECK_THROWS_AS(extractor.extract(cv::Mat(kVga, CV_8UC4, cv::Scalar(0))), InputError);
  CHECK_THROWS_AS(extractor.extract(image, cv::Mat(480, 639, CV_8UC1, cv::Scalar(0))), InputError);
  CHECK_THROWS_AS(extractor.extract(image, cv::Mat(kVga, CV_8UC3, cv::Scalar(0))), InputError);
}

TEST_CASE("OrbExtractor finds nothing in a blank or fully masked image", "[orb]") {
  const OrbExtractor extractor;
  const OrbFeatures blank = extractor.extract(cv::Mat(kVga, CV_8UC1, cv::Scalar(90)));
  CHECK(blank.keypoints.empty());
  CHECK(blank.descriptors.empty());
  const OrbFeatures masked = extractor.extract(vga_texture(), cv::Mat(kVga, CV_8UC1, cv::Scalar(255)));
  CHECK(masked.keypoints.empty());
  CHECK(masked.descriptors.empty());
  // Smaller than the border every keypoint needs, at every level.
  CHECK(extractor.extract(maskslam::synthetic_texture(cv::Size(30, 30), 1)).keypoints.empty());
}

TEST_CASE("OrbExtractor fills its budget with well-formed keypoints spread over the image", "[orb]") {
  const OrbExtractor extractor;
  const OrbFeatures features = extractor.extract(vga_texture());
  const std::size_t n = features.keypoints.size();
  CHECK(n >= 970);
  CHECK(n <= 1000);
  REQUIRE(features.descriptors.rows == static_cast<int>(n));
  CHECK(features.descriptors.cols == maskslam::kOrbDescriptorBytes);
  CHECK(features.descriptors.type() == CV_8UC1);

  std::vector<int> per_level(8, 0);
  for (const cv::KeyPoint& k : features.keypoints) {
    REQUIRE(k.octave >= 0);
    REQUIRE(k.octave < 8);
    ++per_level[static_cast<std::size_t>(k.octave)];
    const double scale = extractor.scale(k.octave);
    CHECK(k.size == Approx(31.0 * scale));
    CHECK(k.angle >= 0.0f);
    CHECK(k.angle < 360.0f);
    // At least kOrbEdge level pixels inside, scaled to level 0.
    CHECK(k.pt.x >= maskslam::kOrbEdge * scale - 1e-3);
    CHECK(k.pt.y >= maskslam::kOrbEdge * scale - 1e-3);
    CHECK(k.pt.x <= kVga.width - maskslam::kOrbEdge * scale);
    CHECK(k.pt.y <= kVga.height - maskslam::kOrbEdge * scale);
  }
  // The geometric split of ORB-SLAM2: level 0 gets N (1 - 1/s) / (1 - 1/s^8) = 217 of 1000.
  CHECK(per_level[0] == Approx(217).margin(3));
  for (std::size_t level = 1; level < 8; ++level) {
    CHECK(per_level[level] > 0);
    CHECK(per_level[level] <= per_level[level - 1] + 3);
  }
}

TEST_CASE("OrbExtractor spreads keypoints more evenly than strongest-first selection", "[orb]") {
  const cv::Mat image = vga_texture();
  const OrbFeatures features = OrbExtractor().extract(image);
  std::vector<cv::KeyPoint> level0;
  std::copy_if(features.keypoints.begin(), features.keypoints.end(), std::back_inserter(level0),
               [](const cv::KeyPoint& k) { return k.octave == 0; });
  // The same number of the strongest FAST corners in the same area, without the quadtree.
  std::vector<cv::KeyPoint> strongest;
  cv::FAST(image(cv::Rect(16, 16, 608, 448)), strongest, 20, true);
  cv::KeyPointsFilter::retainBest(strongest, static_cast<int>(level0.size()));
  strongest.resize(level0.size());
  for (cv::KeyPoint& k : strongest) k.pt += cv::Point2f(16, 16);
  const double ours0 = occupancy(level0, kVga, 64, 20);
  const double strongest0 = occupancy(strongest, kVga, 64, 20);
  INFO("level 0: " << ours0 << " against " << strongest0);
  CHECK(ours0 >= 0.93);
  CHECK(ours0 > strongest0);
  // All levels against cv::ORB, which keeps the best Harris scores per level.
  std::vector<cv::KeyPoint> opencv;
  cv::ORB::create(1000)->detect(image, opencv);
  const double ours = occupancy(features.keypoints, kVga, 40, 20);
  const double theirs = occupancy(opencv, kVga, 40, 20);
  INFO("all levels: " << ours << " against cv::ORB " << theirs);
  CHECK(ours >= 0.85);
  CHECK(ours >= theirs + 0.15);
}

TEST_CASE("OrbExtractor spends the budget outside a 40% mask and never inside it", "[orb]") {
  const OrbExtractor extractor;
  const cv::Mat image = vga_texture();
  cv::Mat mask(kVga, CV_8UC1, cv::Scalar(0));
  // An instrument-like region: a bar from the left edge and a disc, 40% of the image together.
  mask(cv::Rect(0, 150, 400, 150)).setTo(255);
  cv::circle(mask, cv::Point(470, 320), 150, cv::Scalar(255), cv::FILLED);
  const double masked_fraction = cv::countNonZero(mask) / static_cast<double>(kVga.area());
  REQUIRE(masked_fraction == Approx(0.40).margin(0.02));

  const OrbFeatures features = extractor.extract(image, mask);
  CHECK(features.keypoints.size() >= 950);
  for (const cv::KeyPoint& k : features.keypoints) {
    REQUIRE(mask.at<std::uint8_t>(cvRound(k.pt.y), cvRound(k.pt.x)) == 0);
  }
  // What ORB-SLAM2 would be left with: extract ignoring the mask, then drop the masked keypoints.
  const OrbFeatures unmasked = extractor.extract(image);
  const auto outside = std::count_if(unmasked.keypoints.begin(), unmasked.keypoints.end(), [&](const cv::KeyPoint& k) {
    return mask.at<std::uint8_t>(cvRound(k.pt.y), cvRound(k.pt.x)) == 0;
  });
  CHECK(outside < 700);
  CHECK(features.keypoints.size() > static_cast<std::size_t>(outside) + 250);
}

namespace {

// Keypoints of `extractor` on the background texture with two moving things pasted on it, given their exact
// mask, that are not FAST corners of the background alone at the same level, place and score: corners that
// the things' rims make, and that move with them though their own pixels lie outside the mask.
int corners_made_by_the_rim(const OrbExtractor& extractor) {
  const cv::Mat background = vga_texture();
  cv::Mat image = background.clone();
  cv::Mat mask(kVga, CV_8UC1, cv::Scalar(0));
  const cv::Rect box(200, 140, 220, 200);
  maskslam::synthetic_texture(box.size(), 9).copyTo(image(box));
  mask(box).setTo(255);
  cv::circle(image, cv::Point(520, 380), 60, cv::Scalar(240), cv::FILLED, cv::LINE_AA);
  cv::circle(mask, cv::Point(520, 380), 60, cv::Scalar(255), cv::FILLED);

  const maskslam::OrbDetection alone = extractor.detect(background);
  const std::vector<cv::KeyPoint> kept = extractor.extract(image, mask).keypoints;
  REQUIRE(kept.size() >= 950);
  return static_cast<int>(std::count_if(kept.begin(), kept.end(), [&](const cv::KeyPoint& k) {
    const auto scale = static_cast<float>(extractor.scale(k.octave));
    const cv::Point2f at(std::round(k.pt.x / scale), std::round(k.pt.y / scale));
    const auto& cells = alone.cells[static_cast<std::size_t>(k.octave)];
    return std::none_of(cells.begin(), cells.end(), [&](const maskslam::OrbDetection::Cell& cell) {
      return std::any_of(cell.corners.begin(), cell.corners.end(), [&](const cv::KeyPoint& corner) {
        return corner.pt == at && corner.response == k.response;
      });
    });
  }));
}

}  // namespace

TEST_CASE("Corners that a masked thing's rim makes are dropped, not only those on masked pixels", "[orb]") {
  // One FAST threshold, so that every corner kept is one the detection of the background lists.
  const auto one_threshold = [](int radius) {
    OrbExtractorOptions options;
    options.min_th_fast = options.ini_th_fast;
    options.mask_support_radius = radius;
    return OrbExtractor(options);
  };
  const int by_default = corners_made_by_the_rim(one_threshold(OrbExtractorOptions{}.mask_support_radius));
  const int by_pixel = corners_made_by_the_rim(one_threshold(0));
  const int beyond_suppression = corners_made_by_the_rim(one_threshold(5));
  INFO("kept corners the rims make: " << by_default << " by default, " << by_pixel
       << " dropping only those on masked pixels, " << beyond_suppression << " at radius 5");
  CHECK(by_pixel >= 30);
  // The few left by default are the ring's neighbours: non-maximum suppression compares a corner with those
  // one pixel away, whose rings reach 4 pixels, and a coarse level's pixel blends its finer level's.
  CHECK(by_default <= 10);
  CHECK(beyond_suppression == 0);

  CHECK_THROWS_AS(OrbExtractor(with([](OrbExtractorOptions& o) { o.mask_support_radius = -1; })), InputError);
  CHECK_THROWS_AS(OrbExtractor(with([](OrbExtractorOptions& o) { o.mask_support_radius = maskslam::kOrbEdge + 1; })),
                  InputError);
}

TEST_CASE("OrbExtractor counts the corners the mask removed", "[orb]") {
  // Radius 0: a corner is masked when the level-0 pixel it rounds to is, so two complementary masks split
  // the corners between them exactly.
  const OrbExtractor by_pixel(with([](OrbExtractorOptions& o) { o.mask_support_radius = 0; }));
  const cv::Mat image = vga_texture();
  const maskslam::OrbDetection detection = by_pixel.detect(image);
  int detected = 0;
  int on_left = 0;
  for (std::size_t level = 0; level < detection.cells.size(); ++level) {
    const auto scale = static_cast<float>(by_pixel.scale(static_cast<int>(level)));
    for (const maskslam::OrbDetection::Cell& cell : detection.cells[level]) {
      detected += static_cast<int>(cell.corners.size());
      for (const cv::KeyPoint& corner : cell.corners) on_left += cvRound(corner.pt.x * scale) < 320;
    }
  }
  REQUIRE(detected > 5000);
  cv::Mat left(kVga, CV_8UC1, cv::Scalar(0));
  left(cv::Rect(0, 0, 320, 480)).setTo(255);
  const cv::Mat right = 255 - left;

  const OrbFeatures unmasked = by_pixel.extract(detection);
  CHECK(unmasked.corners_detected == detected);
  CHECK(unmasked.corners_masked == 0);
  const OrbFeatures without_left = by_pixel.extract(detection, left);
  const OrbFeatures without_right = by_pixel.extract(detection, right);
  INFO(detected << " corners, " << on_left << " on the left half");
  CHECK(without_left.corners_detected == detected);
  CHECK(without_left.corners_masked == on_left);
  CHECK(without_right.corners_masked == detected - on_left);
  CHECK(on_left > detected / 4);
  CHECK(on_left < 3 * detected / 4);
  // The budget moves to the other half: the count tells what the mask cost, the keypoints do not.
  CHECK(unmasked.keypoints.size() == 1000);
  CHECK(without_left.keypoints.size() >= 950);

  // The same counts whether or not detect() saw the mask (it skips the cells the mask covers).
  const OrbFeatures masked_throughout = by_pixel.extract(image, left);
  CHECK(masked_throughout.corners_detected == detected);
  CHECK(masked_throughout.corners_masked == on_left);
  const OrbFeatures everything_masked = by_pixel.extract(image, cv::Mat(kVga, CV_8UC1, cv::Scalar(255)));
  CHECK(everything_masked.keypoints.empty());
  CHECK(everything_masked.corners_masked == detected);

  // A support radius also removes the corners whose FAST ring reaches the mask: those along the seam count
  // for both halves.
  const OrbExtractor by_ring;
  const OrbFeatures ring_left = by_ring.extract(image, left);
  const OrbFeatures ring_right = by_ring.extract(image, right);
  CHECK(ring_left.corners_detected == detected);
  CHECK(ring_left.corners_masked > on_left);
  CHECK(ring_left.corners_masked + ring_right.corners_masked > detected);
}

TEST_CASE("With the mask filled, what lies under it reaches no keypoint and no descriptor", "[orb]") {
  // The twin test: the same static scene with and without things in front, under the same mask. The things
  // are drawn anti-aliased and the mask is not, so a one-pixel rim of blended pixels lies outside it.
  const cv::Mat background = vga_texture();
  cv::Mat mask(kVga, CV_8UC1, cv::Scalar(0));
  cv::Mat with_things = background.clone();
  const cv::Rect box(200, 140, 220, 200);
  maskslam::synthetic_texture(box.size(), 9).copyTo(with_things(box));
  mask(box).setTo(255);
  for (const cv::Point centre : {cv::Point(520, 380), cv::Point(110, 90)}) {
    cv::circle(with_things, centre, 60, cv::Scalar(240), cv::FILLED, cv::LINE_AA);
    cv::circle(mask, centre, 60, cv::Scalar(255), cv::FILLED);
  }
  cv::Mat outside;
  cv::absdiff(background, with_things, outside);
  outside.setTo(0, mask);
  REQUIRE(cv::countNonZero(outside) > 100);

  const OrbExtractor filled(with([](OrbExtractorOptions& o) { o.mask_fill = true; }));
  const OrbFeatures twin = filled.extract(background, mask);
  REQUIRE(twin.keypoints.size() >= 950);
  const maskslam::FeatureDifference with_fill = maskslam::compare_features(twin, filled.extract(with_things, mask));
  const OrbExtractor unfilled;
  const OrbFeatures unfilled_twin = unfilled.extract(background, mask);
  const maskslam::FeatureDifference without_fill = maskslam::compare_features(unfilled_twin, unfilled.extract(with_things, mask));
  INFO("keypoints / descriptors that differ from the twin's: " << with_fill.missing << " / "
       << with_fill.changed << " filled, " << without_fill.missing << " / " << without_fill.changed
       << " not");
  // Without the fill, a fifth of the keypoints turn (orientation reads the disc) or change their bits.
  CHECK(without_fill.missing + without_fill.changed >= static_cast<int>(twin.keypoints.size()) / 5);
  // Left over: corners of the coarsest levels, whose pixels blend a wider neighbourhood than the grown mask.
  CHECK(with_fill.missing <= 3);
  CHECK(with_fill.changed == 0);
  // Far from the mask nothing changes: the fill touches only descriptors whose patch reaches it.
  CHECK(maskslam::compare_features(unfilled_twin, twin).changed < static_cast<int>(twin.keypoints.size()) / 4);

  CHECK_THROWS_AS(OrbExtractor(with([](OrbExtractorOptions& o) { o.mask_fill_margin = -1; })), InputError);
  CHECK_THROWS_AS(OrbExtractor(with([](OrbExtractorOptions& o) { o.mask_fill_margin = maskslam::kOrbEdge + 1; })),
                  InputError);
}

TEST_CASE("A detection finished with the mask gives the features of masked extraction", "[orb]") {
  const OrbExtractor extractor;
  cv::Mat image = vga_texture();
  // Faint texture on the left, where FAST at ini_th_fast finds little and cells fall back to min_th_fast.
  cv::Mat left = image(cv::Rect(0, 0, 320, 480));
  left.convertTo(left, CV_8UC1, 0.2, 100);
  cv::Mat mask(kVga, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(0, 150, 400, 150)).setTo(255);
  cv::circle(mask, cv::Point(470, 320), 150, cv::Scalar(255), cv::FILLED);

  const OrbFeatures masked = extractor.extract(image, mask);
  REQUIRE(masked.keypoints.size() >= 900);
  // System detects while the segmenter works, and finishes once the mask is there.
  CHECK(same_features(extractor.extract(extractor.detect(image), mask), masked));
  CHECK(same_features(extractor.extract(extractor.detect(image)), extractor.extract(image)));
  // The fill acts in the second half only, so it keeps that equality.
  const OrbExtractor filled(with([](OrbExtractorOptions& o) { o.mask_fill = true; }));
  CHECK(same_features(filled.extract(filled.detect(image), mask), filled.extract(image, mask)));
  CHECK_FALSE(same_features(filled.extract(image, mask), masked));

  CHECK_THROWS_AS(extractor.extract(extractor.detect(image), cv::Mat(480, 639, CV_8UC1, cv::Scalar(0))), InputError);
  const OrbExtractor four_levels(with([](OrbExtractorOptions& o) { o.n_levels = 4; }));
  CHECK_THROWS_AS(four_levels.extract(extractor.detect(image)), InputError);
  CHECK_THROWS_AS(extractor.extract(maskslam::OrbDetection{}), InputError);
  CHECK_THROWS_AS(extractor.detect(cv::Mat()), InputError);
}

TEST_CASE("ORB descriptors equal OpenCV's for the same keypoints", "[orb]") {
  const cv::Mat image = vga_texture();
  const OrbFeatures features = OrbExtractor().extract(image);
  const cv::Mat smoothed = maskslam::smooth_for_orb(image);
  const cv::Mat smoothed_opencv = smoothed_like_opencv_orb(image);
  const cv::Ptr<cv::ORB> orb = cv::ORB::create(1000, 1.2f, 8, 31, 0, 2, cv::ORB::HARRIS_SCORE, 31, 20);
  int compared = 0;
  int identical = 0;
  double total_bits = 0.0;
  for (std::size_t i = 0; i < features.keypoints.size(); ++i) {
    const cv::KeyPoint& keypoint = features.keypoints[i];
    if (keypoint.octave != 0) continue;
    const cv::Mat extracted = features.descriptors.row(static_cast<int>(i));
    // The extractor's descriptor is compute_orb_descriptor on its smoothed level image.
    cv::Mat direct(1, maskslam::kOrbDescriptorBytes, CV_8UC1);
    maskslam::compute_orb_descriptor(smoothed, keypoint.pt, keypoint.angle, direct.ptr<std::uint8_t>());
    REQUIRE(cv::norm(direct, extracted, cv::NORM_HAMMING) == 0.0);

    std::vector<cv::KeyPoint> one = {keypoint};
    cv::Mat reference;
    orb->compute(image, one, reference);
    if (one.size() != 1) continue;  // OpenCV drops keypoints within 31 px of the image border
    ++compared;
    maskslam::compute_orb_descriptor(smoothed_opencv, keypoint.pt, keypoint.angle, direct.ptr<std::uint8_t>());
    if (cv::norm(reference, direct, cv::NORM_HAMMING) == 0.0) ++identical;
    total_bits += cv::norm(reference, extracted, cv::NORM_HAMMING);
  }
  REQUIRE(compared >= 150);
  CHECK(identical == compared);
  // With our own smoothing, a bit flips here and there where two samples differ by one grey level.
  CHECK(total_bits / compared < 0.5);
}

TEST_CASE("Intensity-centroid angle points up the intensity ramp", "[orb]") {
  for (const double degrees : {0.0, 30.0, 90.0, 135.0, 200.0, 300.0}) {
    cv::Mat ramp(41, 41, CV_8UC1);
    const double theta = degrees * CV_PI / 180.0;
    for (int y = 0; y < ramp.rows; ++y) {
      for (int x = 0; x < ramp.cols; ++x) {
        ramp.at<std::uint8_t>(y, x) =
            cv::saturate_cast<std::uint8_t>(128.0 + 5.0 * (std::cos(theta) * (x - 20) + std::sin(theta) * (y - 20)));
      }
    }
    double angle = maskslam::intensity_centroid_angle(ramp, cv::Point2f(20, 20));
    if (degrees == 0.0 && angle > 180.0) angle -= 360.0;
    CHECK(angle == Approx(degrees).margin(1.0));
  }
}

TEST_CASE("Keypoint angles turn with the image", "[orb]") {
  const cv::Mat image = vga_texture();
  cv::Mat turned;
  // Counter-clockwise on screen is clockwise in image coordinates (y down): (x, y) -> (y, W - 1 - x).
  cv::rotate(image, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const OrbFeatures features = OrbExtractor().extract(image);
  int checked = 0;
  for (const cv::KeyPoint& k : features.keypoints) {
    if (k.octave != 0) continue;
    const cv::Point2f moved(k.pt.y, static_cast<float>(image.cols - 1) - k.pt.x);
    const float angle = maskslam::intensity_centroid_angle(turned, moved);
    float difference = k.angle - angle;
    if (difference < 0.0f) difference += 360.0f;
    CHECK(difference == Approx(90.0f).margin(1e-3));
    ++checked;
  }
  CHECK(checked > 100);
}

TEST_CASE("Descriptor helpers reject points too close to the border", "[orb]") {
  const cv::Mat image = vga_texture();
  std::uint8_t descriptor[maskslam::kOrbDescriptorBytes];
  CHECK_THROWS_AS(maskslam::intensity_centroid_angle(image, cv::Point2f(14, 100)), InputError);
  CHECK_THROWS_AS(maskslam::compute_orb_descriptor(image, cv::Point2f(100, 622), 0.0f, descriptor), InputError);
  CHECK_THROWS_AS(maskslam::compute_orb_descriptor(cv::Mat(kVga, CV_8UC3), cv::Point2f(100, 100), 0.0f, descriptor),
                  InputError);
  CHECK_NOTHROW(maskslam::compute_orb_descriptor(image, cv::Point2f(18, 18), 45.0f, descriptor));
}

TEST_CASE("OrbExtractor is deterministic, in parallel too, and reads BGR as grey", "[orb]") {
  const cv::Mat image = vga_texture();
  cv::Mat mask(kVga, CV_8UC1, cv::Scalar(0));
  cv::circle(mask, cv::Point(300, 200), 120, cv::Scalar(255), cv::FILLED);
  const OrbExtractor serial(with([](OrbExtractorOptions& o) { o.parallel_levels = false; }));
  const OrbExtractor parallel;  // the default
  const OrbFeatures reference = serial.extract(image, mask);
  CHECK(same_features(reference, serial.extract(image, mask)));
  CHECK(same_features(reference, parallel.extract(image, mask)));
  cv::Mat bgr;
  cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  CHECK(same_features(reference, serial.extract(bgr, mask)));
}
