#include <catch2/catch.hpp>
#include <algorithm>
#include <opencv2/features2d.hpp>

#include "support.hpp"

using namespace maskslam;

// The static background must carry enough well-spread corners for an ORB-SLAM-style tracker at 640x480,
// with the default 30 % of the image on moving objects.
TEST_CASE("ORB finds at least 800 keypoints on the static part of every world", "[sim][accuracy]") {
  const cv::Ptr<cv::ORB> orb = cv::ORB::create(1000, 1.2f, 8);
  for (const std::string& name : testing::world_names()) {
    const World world = make_world(name, testing::small_options(640, 480, 300));
    for (const int frame : {0, 150, 299}) {
      const RenderedFrame rendered = world.render(frame);
      cv::Mat static_part;
      cv::bitwise_not(rendered.mask, static_part);
      std::vector<cv::KeyPoint> keypoints;
      orb->detect(testing::grey(rendered.image), keypoints, static_part);
      // Spread: keypoints in at least 8 of the 16 cells of a 4x4 grid.
      std::vector<int> cells(16, 0);
      for (const auto& k : keypoints) ++cells[static_cast<std::size_t>(static_cast<int>(k.pt.y / 120) * 4 + static_cast<int>(k.pt.x / 160))];
      const auto occupied = std::count_if(cells.begin(), cells.end(), [](int c) { return c > 0; });
      INFO(name << " frame " << frame << ": " << keypoints.size() << " keypoints in " << occupied << " cells");
      CHECK(keypoints.size() >= 800);
      CHECK(occupied >= 8);
    }
  }
}

// The moving objects must mislead a tracker that does not mask them, as real instruments, cars and fish
// do: they carry at least their share of the strongest ORB corners of the whole image.
TEST_CASE("moving objects carry at least their area's share of ORB keypoints", "[sim][accuracy]") {
  const cv::Ptr<cv::ORB> orb = cv::ORB::create(1000, 1.2f, 8);
  for (const std::string& name : testing::world_names()) {
    const RenderedFrame rendered = make_world(name, testing::small_options(640, 480, 300)).render(150);
    std::vector<cv::KeyPoint> keypoints;
    orb->detect(testing::grey(rendered.image), keypoints);
    REQUIRE(keypoints.size() > 500);
    const cv::Mat moving = rendered.instances > 0;
    const auto on_moving = std::count_if(keypoints.begin(), keypoints.end(), [&](const cv::KeyPoint& k) {
      return moving.at<uchar>(cvRound(k.pt.y), cvRound(k.pt.x)) != 0;
    });
    const double share = static_cast<double>(on_moving) / static_cast<double>(keypoints.size());
    INFO(name << ": " << on_moving << " of " << keypoints.size() << " keypoints on moving objects covering "
              << rendered.dynamic_fraction << " of the image");
    CHECK(share >= rendered.dynamic_fraction);
  }
}
