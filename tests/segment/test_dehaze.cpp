#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/segment/dehaze.hpp"
#include "maskslam/segment/guided_filter.hpp"
#include "maskslam/sim/underwater_world.hpp"
#include "suim.hpp"
#include "synthetic_scenes.hpp"

using namespace maskslam;

namespace {

// The guided filter written out from its definition, window by window, in double precision.
cv::Mat guided_filter_by_definition(const cv::Mat& guide, const cv::Mat& input, int radius, double eps) {
  const int rows = guide.rows, cols = guide.cols;
  cv::Mat a(rows, cols, CV_64FC1), b(rows, cols, CV_64FC1);
  const auto window = [&](int y, int x) {
    return cv::Rect(cv::Point(std::max(0, x - radius), std::max(0, y - radius)),
                    cv::Point(std::min(cols, x + radius + 1), std::min(rows, y + radius + 1)));
  };
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const cv::Rect w = window(y, x);
      double sum_i = 0, sum_p = 0, sum_ii = 0, sum_ip = 0;
      for (int v = w.y; v < w.br().y; ++v) {
        for (int u = w.x; u < w.br().x; ++u) {
          const double i = guide.at<float>(v, u), p = input.at<float>(v, u);
          sum_i += i;
          sum_p += p;
          sum_ii += i * i;
          sum_ip += i * p;
        }
      }
      const double n = w.area(), mean_i = sum_i / n, mean_p = sum_p / n;
      a.at<double>(y, x) = (sum_ip / n - mean_i * mean_p) / (sum_ii / n - mean_i * mean_i + eps);
      b.at<double>(y, x) = mean_p - a.at<double>(y, x) * mean_i;
    }
  }
  cv::Mat q(rows, cols, CV_32FC1);
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const cv::Rect w = window(y, x);
      const double mean_a = cv::mean(a(w))[0], mean_b = cv::mean(b(w))[0];
      q.at<float>(y, x) = static_cast<float>(mean_a * guide.at<float>(y, x) + mean_b);
    }
  }
  return q;
}

struct HazyScene {
  cv::Mat clear, hazy, transmission;
  cv::Scalar light;
};

// I = J t + A (1 - t): t falls from 0.9 at the bottom to 0.35 near the top, and the top rows are open
// water (t = 0.02), where the atmospheric light shows itself.
HazyScene hazy_scene(cv::Size size, unsigned seed) {
  cv::RNG rng(seed);
  HazyScene scene;
  // Saturated colours, as the dark channel prior assumes of a haze-free scene: some channel is dark in every
  // patch.
  std::vector<cv::Mat> hsv = {test::smooth_noise(rng, size, 16) * 180.0, test::smooth_noise(rng, size, 4) * 25.0 + 230.0,
                              test::smooth_noise(rng, size, 2) * 195.0 + 60.0};
  cv::Mat hsv_image;
  cv::merge(hsv, hsv_image);
  hsv_image.convertTo(hsv_image, CV_8UC3);
  cv::cvtColor(hsv_image, scene.clear, cv::COLOR_HSV2BGR);
  scene.light = cv::Scalar(210, 180, 90);
  scene.transmission.create(size, CV_32FC1);
  scene.hazy.create(size, CV_8UC3);
  for (int y = 0; y < size.height; ++y) {
    const float t = y < size.height / 8 ? 0.02f : 0.35f + 0.55f * float(y) / float(size.height - 1);
    for (int x = 0; x < size.width; ++x) {
      scene.transmission.at<float>(y, x) = t;
      const cv::Vec3b j = scene.clear.at<cv::Vec3b>(y, x);
      cv::Vec3b& i = scene.hazy.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) i[c] = cv::saturate_cast<uchar>(j[c] * t + scene.light[c] * (1.0f - t));
    }
  }
  return scene;
}

// High enough never to bind, so the count measures how many corners pass FAST's contrast test.
constexpr int kOrbCap = 1000000;

int orb_keypoints(const cv::Mat& image) {
  std::vector<cv::KeyPoint> keypoints;
  cv::ORB::create(kOrbCap)->detect(image, keypoints);
  return static_cast<int>(keypoints.size());
}

double mean_abs_difference(const cv::Mat& a, const cv::Mat& b, const cv::Rect& where) {
  return cv::norm(a(where), b(where), cv::NORM_L1) / (where.area() * a.channels());
}

}  // namespace

TEST_CASE("guided_filter matches its window-by-window definition", "[segment][dehaze]") {
  cv::RNG rng(5);
  cv::Mat guide(23, 31, CV_32FC1), input(23, 31, CV_32FC1);
  rng.fill(guide, cv::RNG::UNIFORM, 0.0f, 1.0f);
  rng.fill(input, cv::RNG::UNIFORM, 0.0f, 1.0f);
  for (int radius : {1, 3, 8}) {
    for (double eps : {1e-4, 1e-2}) {
      const cv::Mat fast = guided_filter(guide, input, radius, eps);
      const cv::Mat slow = guided_filter_by_definition(guide, input, radius, eps);
      INFO("radius " << radius << ", eps " << eps);
      CHECK(cv::norm(fast, slow, cv::NORM_INF) < 1e-4);
    }
  }
}

TEST_CASE("guided_filter keeps an edge of the guide that a box filter blurs", "[segment][dehaze]") {
  cv::Mat step(40, 40, CV_32FC1, cv::Scalar(0.2f));
  step.colRange(20, 40).setTo(0.8f);
  const cv::Mat filtered = guided_filter(step, step, 6, 1e-4);
  CHECK(std::abs(filtered.at<float>(20, 19) - 0.2f) < 0.01f);
  CHECK(std::abs(filtered.at<float>(20, 20) - 0.8f) < 0.01f);
  REQUIRE_THROWS_AS(guided_filter(step, cv::Mat(step.size(), CV_8UC1), 6, 1e-4), InputError);
  REQUIRE_THROWS_AS(guided_filter(step, step, 0, 1e-4), InputError);
  REQUIRE_THROWS_AS(guided_filter(step, step, 3, 0.0), InputError);
}

TEST_CASE("Dehazer recovers the atmospheric light and the transmission of a synthetic haze", "[segment][dehaze]") {
  const HazyScene scene = hazy_scene(cv::Size(320, 240), 3);
  const Dehazer dehazer;
  const Dehazer::Estimate estimate = dehazer.estimate(scene.hazy);
  for (int c = 0; c < 3; ++c) CHECK(std::abs(estimate.atmospheric_light[c] - scene.light[c]) < 6.0);
  // With omega = 0.5 the method removes half the haze: t_estimated = 1 - 0.5 (1 - t) where the dark
  // channel of the clear scene is ~0.
  const cv::Rect seabed(20, 60, 280, 160);
  const cv::Mat expected = 1.0 - 0.5 * (1.0 - scene.transmission);
  const double error = cv::mean(cv::abs(estimate.transmission(seabed) - expected(seabed)))[0];
  INFO("mean transmission error " << error);
  CHECK(error < 0.04);
  const cv::Mat recovered = dehazer.recover(scene.hazy, estimate);
  CHECK(mean_abs_difference(recovered, scene.clear, seabed) < 0.8 * mean_abs_difference(scene.hazy, scene.clear, seabed));
}

TEST_CASE("The fast guided filter stays close to the exact one on a smooth transmission", "[segment][dehaze]") {
  const HazyScene scene = hazy_scene(cv::Size(320, 240), 5);
  const Dehazer exact({.guided_subsample = 1});
  const Dehazer fast({.guided_subsample = 4});
  const Dehazer::Estimate a = exact.estimate(scene.hazy), b = fast.estimate(scene.hazy);
  CHECK(a.atmospheric_light == b.atmospheric_light);
  CHECK(cv::norm(a.dark_channel, b.dark_channel, cv::NORM_INF) == 0.0);
  const double mean_difference = cv::mean(cv::abs(a.transmission - b.transmission))[0];
  const double largest_difference = cv::norm(a.transmission, b.transmission, cv::NORM_INF);
  std::printf("Dehazer transmission, fast (subsample 4) vs exact guided filter, 320x240: mean |diff| %.4f, max %.4f\n",
              mean_difference, largest_difference);
  CHECK(mean_difference < 0.01);
  CHECK(largest_difference < 0.1);
  const cv::Mat recovered_exact = exact.recover(scene.hazy, a), recovered_fast = fast.recover(scene.hazy, b);
  CHECK(mean_abs_difference(recovered_exact, recovered_fast, cv::Rect(0, 0, 320, 240)) < 1.0);
  REQUIRE_THROWS_AS(Dehazer({.guided_subsample = 0}), InputError);
  REQUIRE_THROWS_AS(guided_filter(a.transmission, a.transmission, 8, 1e-3, 0), InputError);
}

TEST_CASE("Dehazer rejects bad options and input", "[segment][dehaze]") {
  REQUIRE_THROWS_AS(Dehazer({.patch_size = 14}), InputError);
  REQUIRE_THROWS_AS(Dehazer({.omega = 1.5}), InputError);
  REQUIRE_THROWS_AS(Dehazer({.bright_fraction = 0.0}), InputError);
  REQUIRE_THROWS_AS(Dehazer().dehaze(cv::Mat()), InputError);
  REQUIRE_THROWS_AS(Dehazer().dehaze(cv::Mat(10, 10, CV_32FC3)), InputError);
  const cv::Mat grey(40, 40, CV_8UC1, cv::Scalar(128));
  const cv::Mat dehazed = Dehazer().dehaze(grey);
  CHECK(dehazed.type() == CV_8UC1);
  CHECK(dehazed.size() == grey.size());
}

namespace {

struct KeypointFigures {
  int synthetic_hazy = 0, synthetic_dehazed = 0, synthetic_clear = 0, suim_hazy = 0, suim_dehazed = 0;
  int world_hazy = 0, world_dehazed = 0;
};

KeypointFigures keypoint_figures() {
  KeypointFigures figures;
  const HazyScene scene = hazy_scene(cv::Size(640, 480), 8);
  figures.synthetic_hazy = orb_keypoints(scene.hazy);
  figures.synthetic_dehazed = orb_keypoints(Dehazer().dehaze(scene.hazy));
  figures.synthetic_clear = orb_keypoints(scene.clear);
  for (const test::SuimSample& sample : test::suim_samples()) {
    figures.suim_hazy += orb_keypoints(sample.image);
    figures.suim_dehazed += orb_keypoints(Dehazer().dehaze(sample.image));
  }
  // Held-out seed of the underwater world, whose haze is the renderer's t = exp(-beta d) per channel.
  WorldOptions world_options;
  world_options.seed = 101;
  const UnderwaterWorld world(world_options);
  for (int frame : {0, 100, 200}) {
    const cv::Mat image = world.render(frame).image;
    figures.world_hazy += orb_keypoints(image);
    figures.world_dehazed += orb_keypoints(Dehazer().dehaze(image));
  }
  return figures;
}

}  // namespace

TEST_CASE("Dehazing raises the ORB keypoint count on hazy images", "[segment][dehaze]") {
  const KeypointFigures figures = keypoint_figures();
  std::printf("ORB keypoints (cv::ORB, FAST threshold 20, uncapped), without -> with dehazing: synthetic haze 640x480 %d -> %d "
              "(haze-free %d); 8 SUIM photographs, total %d -> %d; underwater world seed 101, frames 0, 100, 200, "
              "total %d -> %d\n",
              figures.synthetic_hazy, figures.synthetic_dehazed, figures.synthetic_clear, figures.suim_hazy,
              figures.suim_dehazed, figures.world_hazy, figures.world_dehazed);
  CHECK(figures.synthetic_dehazed > figures.synthetic_hazy);
  CHECK(figures.suim_dehazed > figures.suim_hazy);
}
