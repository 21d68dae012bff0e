// The camera model after ray casting (WorldOptions' gain, defocus, JPEG, lens distortion, looks), each
// judged against the render without it.

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "maskslam/error.hpp"
#include "maskslam/io/settings_yaml.hpp"
#include "maskslam/sim/tum_writer.hpp"
#include "support.hpp"

using namespace maskslam;

namespace {

using testing::identical;
using testing::same_ground_truth;

double laplacian_variance(const cv::Mat& bgr, const cv::Mat& where = {}) {
  cv::Mat laplacian;
  cv::Laplacian(testing::grey(bgr), laplacian, CV_64F);
  cv::Scalar mean, stddev;
  cv::meanStdDev(laplacian, mean, stddev, where);
  return stddev[0] * stddev[0];
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

TEST_CASE("effects switched off render byte-identical frames, and the clean look changes nothing", "[sim]") {
  for (const std::string& name : testing::world_names()) {
    const WorldOptions plain = testing::small_options(160, 120, 10);
    WorldOptions off = plain;
    off.gain_period = 3.0;      // read only with a gain amplitude
    off.focus_distance = 0.05;  // read only with a defocus radius
    off.haze_colour = {10.0, 20.0, 30.0};  // read only with a haze density
    const World plain_world = make_world(name, plain);
    const World off_world = make_world(name, off);
    const RenderedFrame reference = plain_world.render(6);
    const RenderedFrame clean = make_world(name, with_look(plain, name, Look::Clean)).render(6);
    const RenderedFrame switched_off = off_world.render(6);
    INFO(name);
    CHECK(identical(reference.image, clean.image));
    CHECK(identical(reference.image, switched_off.image));
    CHECK(same_ground_truth(reference, switched_off));
    CHECK(plain_world.camera() == off_world.camera());
  }
}

TEST_CASE("auto-exposure: the mean brightness follows camera_gain, a smooth wave within its amplitude", "[sim]") {
  WorldOptions options = testing::small_options(160, 120, 90);
  options.gain_period = 2.0;
  WorldOptions drifting = options;
  drifting.gain_amplitude = 0.3;
  drifting.white_balance_amplitude = 0.1;
  const World clean = make_world("driving", options);
  const World world = make_world("driving", drifting);
  double lowest = 10.0;
  double highest = 0.0;
  for (int frame = 0; frame < options.frames; frame += 11) {
    const RenderedFrame a = clean.render(frame);
    const RenderedFrame b = world.render(frame);
    const cv::Vec3d gain = camera_gain(drifting, b.timestamp);
    // Only where neither saturates, so the ratio of sums is the gain up to rounding.
    cv::Mat unsaturated;
    cv::inRange(a.image, cv::Scalar::all(8), cv::Scalar::all(160), unsaturated);
    const cv::Scalar sum_a = cv::sum(a.image.clone().setTo(0, ~unsaturated));
    const cv::Scalar sum_b = cv::sum(b.image.clone().setTo(0, ~unsaturated));
    for (int c = 0; c < 3; ++c) {
      INFO("frame " << frame << " channel " << c << " gain " << gain[c]);
      CHECK(sum_b[c] / sum_a[c] == Approx(gain[c]).epsilon(0.01));
    }
    CHECK(same_ground_truth(a, b));
  }
  // Smooth: (1 + A w)(1 + W w_c) changes no faster than 2 pi (A (1 + W) + (1 + A) W) sum_k(weight_k
  // divisor_k) / period per second, the wave's terms having weights 0.55, 0.3, 0.15 at period / 1, 2.3, 5.1.
  const double fastest = 2 * std::numbers::pi * (0.3 * 1.1 + 1.3 * 0.1) * (0.55 + 0.3 * 2.3 + 0.15 * 5.1) / 2.0;
  double largest_step = 0.0;
  for (int frame = 0; frame < options.frames; ++frame) {
    const double gain = camera_gain(drifting, frame / options.fps)[1];
    lowest = std::min(lowest, gain);
    highest = std::max(highest, gain);
    if (frame > 0) largest_step = std::max(largest_step, std::abs(gain - camera_gain(drifting, (frame - 1) / options.fps)[1]));
  }
  CHECK(largest_step <= fastest / options.fps);
  CHECK(largest_step > 0.0);
  // Over one and a half periods the wave swings through much of its range, and no further than it allows.
  CHECK(highest - lowest > 0.2);
  CHECK(lowest >= 0.7 * 0.9);
  CHECK(highest <= 1.3 * 1.1);
  // Channels drift apart only with a white-balance amplitude.
  const cv::Vec3d balanced = camera_gain(options, 0.7);
  CHECK((balanced[0] == 1.0 && balanced[1] == 1.0 && balanced[2] == 1.0));
  drifting.white_balance_amplitude = 0.0;
  const cv::Vec3d grey = camera_gain(drifting, 0.7);
  CHECK((grey[0] == grey[1] && grey[1] == grey[2] && grey[0] != 1.0));
}

TEST_CASE("JPEG: the image differs within a bounded PSNR that rises with the quality; ground truth untouched", "[sim]") {
  for (const std::string& name : testing::world_names()) {
    const WorldOptions plain = testing::small_options(240, 180, 10);
    const RenderedFrame reference = make_world(name, plain).render(4);
    double previous = 0.0;
    for (const int quality : {30, 75, 95}) {
      WorldOptions options = plain;
      options.jpeg_quality = quality;
      const World world = make_world(name, options);
      const RenderedFrame compressed = world.render(4);
      const double psnr = cv::PSNR(reference.image, compressed.image);
      INFO(name << " quality " << quality << ": PSNR " << psnr << " dB");
      CHECK(psnr > 25.0);
      CHECK(psnr < 50.0);
      CHECK(psnr > previous);
      previous = psnr;
      CHECK(same_ground_truth(reference, compressed));
      CHECK(identical(compressed.image, world.render(4).image));
    }
  }
}

TEST_CASE("defocus lowers the Laplacian variance, more for a wider disc, least near the focus distance", "[sim]") {
  const WorldOptions plain = testing::small_options(320, 240, 10);
  const RenderedFrame sharp = make_world("endoscope", plain).render(5);
  double previous = laplacian_variance(sharp.image);
  for (const double radius : {1.0, 2.0, 4.0}) {
    WorldOptions options = plain;
    options.defocus_radius = radius;
    const RenderedFrame blurred = make_world("endoscope", options).render(5);
    const double variance = laplacian_variance(blurred.image);
    INFO("radius " << radius << ": " << variance << " after " << previous);
    CHECK(variance < 0.7 * previous);
    previous = variance;
    CHECK(same_ground_truth(sharp, blurred));
  }
  // Focused on the median depth of the static wall: the pixels within 10 % of it keep more of their detail
  // than those at less than half of it, whose disc is wider than the radius at infinity.
  cv::Mat depths = sharp.depth.clone().reshape(1, 1);
  cv::Mat sorted;
  cv::sort(depths, sorted, cv::SORT_EVERY_ROW | cv::SORT_ASCENDING);
  const cv::Mat positive = sorted.colRange(static_cast<int>(sorted.cols - cv::countNonZero(sorted)), sorted.cols);
  const double focus = positive.at<float>(0, positive.cols / 2);
  WorldOptions options = plain;
  options.defocus_radius = 2.0;
  options.focus_distance = focus;
  const RenderedFrame focused = make_world("endoscope", options).render(5);
  cv::Mat near_focus = (sharp.depth > 0.9 * focus) & (sharp.depth < 1.1 * focus);
  cv::Mat close = (sharp.depth > 0) & (sharp.depth < 0.5 * focus);
  cv::erode(near_focus, near_focus, cv::Mat());
  cv::erode(close, close, cv::Mat());
  REQUIRE(cv::countNonZero(near_focus) > 500);
  REQUIRE(cv::countNonZero(close) > 500);
  const double kept_in_focus = laplacian_variance(focused.image, near_focus) / laplacian_variance(sharp.image, near_focus);
  const double kept_close = laplacian_variance(focused.image, close) / laplacian_variance(sharp.image, close);
  INFO("focus " << focus << " m: detail kept " << kept_in_focus << " in focus, " << kept_close << " close");
  CHECK(kept_in_focus > 2 * kept_close);
  CHECK(same_ground_truth(sharp, focused));
}

// Independent truth for the distortion: points of the undistorted render (its pixel, depth and instance),
// projected through the distorted camera, land where the distorted render shows the same surface.
TEST_CASE("lens distortion: the distorted ground truth and image agree with 3D points of the pinhole render", "[sim]") {
  for (const std::string& name : testing::world_names()) {
    const WorldOptions plain = testing::small_options(320, 240, 10);
    WorldOptions options = plain;
    options.distortion = {-0.2, 0.04, 0.001, -0.0015, 0.0};
    const World pinhole_world = make_world(name, plain);
    const World world = make_world(name, options);
    const PinholeCamera& pinhole = pinhole_world.camera();
    const PinholeCamera& camera = world.camera();
    CHECK(camera.k1 == -0.2);
    CHECK(camera.p2 == -0.0015);
    CHECK((camera.fx == pinhole.fx && camera.cx == pinhole.cx && camera.width == pinhole.width));
    const RenderedFrame ideal = pinhole_world.render(3);
    const RenderedFrame distorted = world.render(3);
    CHECK(ideal.T_world_camera.matrix() == distorted.T_world_camera.matrix());
    int points = 0, same_instance = 0, same_depth = 0;
    double colour_error = 0.0;
    double unmoved_error = 0.0;  // the same comparison as if the pixel had not moved
    double worst_undistortion = 0.0;
    for (int v = 4; v < pinhole.height - 4; v += 5) {
      for (int u = 4; u < pinhole.width - 4; u += 5) {
        const float z = ideal.depth.at<float>(v, u);
        if (!(z > 0)) continue;
        const Eigen::Vector3d p_camera = z * Eigen::Vector3d((u - pinhole.cx) / pinhole.fx, (v - pinhole.cy) / pinhole.fy, 1.0);
        const Eigen::Vector2d uv = camera.project(p_camera);
        if (!camera.in_image(uv, 2)) continue;
        ++points;
        // The library's undistortion of that keypoint gives back the pinhole pixel.
        worst_undistortion = std::max(worst_undistortion, (camera.undistort_pixel(uv) - Eigen::Vector2d(u, v)).norm());
        const int x = static_cast<int>(std::lround(uv.x()));
        const int y = static_cast<int>(std::lround(uv.y()));
        same_instance += distorted.instances.at<int>(y, x) == ideal.instances.at<int>(v, u) ? 1 : 0;
        same_depth += std::abs(distorted.depth.at<float>(y, x) - z) < 0.02f * z ? 1 : 0;
        cv::Mat patch;
        cv::getRectSubPix(distorted.image, cv::Size(1, 1), cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y())), patch);
        const cv::Vec3d truth(ideal.image.at<cv::Vec3b>(v, u));
        colour_error += cv::norm(cv::Vec3d(patch.at<cv::Vec3b>(0, 0)) - truth, cv::NORM_L1) / 3;
        unmoved_error += cv::norm(cv::Vec3d(distorted.image.at<cv::Vec3b>(v, u)) - truth, cv::NORM_L1) / 3;
      }
    }
    INFO(name << ": " << points << " points, " << same_instance << " same instance, " << same_depth << " same depth, "
              << "mean colour error " << colour_error / points << " (unmoved " << unmoved_error / points
              << "), worst undistortion " << worst_undistortion << " px");
    REQUIRE(points > 1500);
    CHECK(worst_undistortion < 1e-6);
    CHECK(same_instance >= 0.97 * points);
    CHECK(same_depth >= 0.95 * points);
    CHECK(colour_error < 0.5 * unmoved_error);
    // The mask is still exactly the untrusted instances (here the moving objects) of the distorted image.
    if (name != "underwater") CHECK(identical(distorted.mask, distorted.instances > 0));
    // The distorted image is not the pinhole one (barrel distortion pulls the corners in).
    CHECK(cv::PSNR(ideal.image, distorted.image) < 25.0);
  }
}

TEST_CASE("lens distortion is written to camera.yaml, and a lens that folds the image is refused", "[sim]") {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(MASKSLAM_BINARY_DIR) / "sim_test_lens";
  fs::remove_all(root);
  WorldOptions options = testing::small_options(96, 72, 2);
  options.distortion = {-0.12, 0.02, 0.0005, -0.0007, 0.001};
  write_tum_sequence(make_world("underwater", options), root.string());
  const CameraSettings settings = read_settings((root / "camera.yaml").string());
  CHECK(settings.camera.k1 == Approx(-0.12));
  CHECK(settings.camera.k2 == Approx(0.02));
  CHECK(settings.camera.p1 == Approx(0.0005));
  CHECK(settings.camera.p2 == Approx(-0.0007));
  CHECK(settings.camera.k3 == Approx(0.001));
  fs::remove_all(root);
  // k1 = -0.9 turns back on itself inside the endoscope's wide field of view.
  options.distortion = {-0.9, 0.0, 0.0, 0.0, 0.0};
  CHECK_THROWS_WITH(make_world("endoscope", options), Catch::Contains("distortion k1 = -0.9"));
}

TEST_CASE("the real look renders every effect, deterministically with any thread count", "[sim]") {
  const int threads = cv::getNumThreads();
  for (const std::string& name : testing::world_names()) {
    const WorldOptions plain = testing::small_options(160, 120, 20);
    const WorldOptions real = with_look(plain, name, Look::Real);
    INFO(name);
    CHECK(real.noise_sigma > 0);
    CHECK(real.motion_blur);
    CHECK(real.defocus_radius > 0);
    CHECK(real.gain_amplitude > 0);
    CHECK(real.white_balance_amplitude > 0);
    CHECK(real.distortion.any());
    CHECK(real.jpeg_quality > 0);
    CHECK((real.width == plain.width && real.frames == plain.frames && real.seed == plain.seed));
    const World world = make_world(name, real);
    cv::setNumThreads(1);
    const RenderedFrame serial = world.render(11);
    cv::setNumThreads(2);
    const RenderedFrame parallel = world.render(11);
    cv::setNumThreads(threads);
    CHECK(identical(serial.image, parallel.image));
    CHECK(same_ground_truth(serial, parallel));
    CHECK(cv::PSNR(serial.image, make_world(name, plain).render(11).image) < 30.0);
  }
  CHECK_THROWS_AS(with_look({}, "moon", Look::Real), InputError);
}

TEST_CASE("bad camera-effect options are InputErrors naming the value", "[sim]") {
  using testing::rejects;
  rejects("gain_amplitude", [](WorldOptions& o) { o.gain_amplitude = -0.1; });
  rejects("gain_amplitude", [](WorldOptions& o) { o.gain_amplitude = kNaN; });
  rejects("gain_amplitude", [](WorldOptions& o) { o.gain_amplitude = 1.0; });
  rejects("white_balance_amplitude", [](WorldOptions& o) { o.white_balance_amplitude = 0.6; });
  rejects("white_balance_amplitude", [](WorldOptions& o) { o.white_balance_amplitude = kNaN; });
  rejects("gain_period", [](WorldOptions& o) { o.gain_period = 0.0; });
  rejects("gain_period", [](WorldOptions& o) { o.gain_period = kNaN; });
  rejects("defocus_radius", [](WorldOptions& o) { o.defocus_radius = -1.0; });
  rejects("defocus_radius", [](WorldOptions& o) { o.defocus_radius = 25.0; });
  rejects("defocus_radius", [](WorldOptions& o) { o.defocus_radius = kNaN; });
  rejects("focus_distance", [](WorldOptions& o) { o.focus_distance = -0.5; });
  rejects("focus_distance", [](WorldOptions& o) { o.focus_distance = std::numeric_limits<double>::infinity(); });
  rejects("distortion.k1", [](WorldOptions& o) { o.distortion.k1 = kNaN; });
  rejects("distortion.p2", [](WorldOptions& o) { o.distortion.p2 = 1.5; });
  rejects("distortion.k3", [](WorldOptions& o) { o.distortion.k3 = -2.0; });
  rejects("jpeg_quality", [](WorldOptions& o) { o.jpeg_quality = -1; });
  rejects("jpeg_quality", [](WorldOptions& o) { o.jpeg_quality = 101; });
}
