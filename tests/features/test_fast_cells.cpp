#include <catch2/catch.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "maskslam/error.hpp"
#include "maskslam/features/fast_cells.hpp"
#include "maskslam/testing/synthetic_texture.hpp"

namespace {

// What ORB-SLAM2 does per cell: cv::FAST on the cell with 3 pixels of context, moved to image coordinates.
std::vector<cv::KeyPoint> fast_on_cell_alone(const cv::Mat& image, cv::Rect cell, int threshold) {
  const cv::Rect view(cell.x - 3, cell.y - 3, cell.width + 6, cell.height + 6);
  std::vector<cv::KeyPoint> corners;
  cv::FAST(image(view), corners, threshold, true);
  for (cv::KeyPoint& corner : corners) corner.pt += cv::Point2f(static_cast<float>(view.x), static_cast<float>(view.y));
  return corners;
}

// Corners, pt, size, angle, response, octave and order, compared field by field; the count of mismatches.
int differences(const std::vector<cv::KeyPoint>& a, const std::vector<cv::KeyPoint>& b) {
  if (a.size() != b.size()) return 1 + static_cast<int>(std::max(a.size(), b.size()));
  int different = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    different += a[i].pt != b[i].pt || a[i].size != b[i].size || a[i].angle != b[i].angle ||
                 a[i].response != b[i].response || a[i].octave != b[i].octave || a[i].class_id != b[i].class_id;
  }
  return different;
}

cv::Mat real_frame() {
  const cv::Mat image = cv::imread(MASKSLAM_SOURCE_DIR "/tests/data/real/visp-mbt-cube/images/000100.png",
                                   cv::IMREAD_GRAYSCALE);
  REQUIRE_FALSE(image.empty());
  return image;
}

cv::Mat noise(cv::Size size, int blur) {
  cv::Mat image(size, CV_8UC1);
  cv::RNG rng(7);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  if (blur > 1) cv::blur(image, image, cv::Size(blur, blur));
  return image;
}

}  // namespace

TEST_CASE("CellFast gives every cell exactly the corners cv::FAST finds in it alone", "[fast]") {
  // Renders, a real camera frame, and noise (raw noise ties scores everywhere, which tests the strict maximum).
  const std::vector<std::pair<std::string, cv::Mat>> images = {
      {"texture", maskslam::synthetic_texture(cv::Size(640, 480), 4)},
      {"real", real_frame()},
      {"noise", noise(cv::Size(200, 150), 1)},
      {"blurred noise", noise(cv::Size(200, 150), 3)},
  };
  cv::RNG rng(11);
  for (const auto& [name, image] : images) {
    for (const int threshold : {1, 7, 20, 60}) {
      // The detection area as the extractor takes it (19 pixels in), cut into cells of random sizes, and
      // random cells anywhere inside the area.
      const cv::Rect area(19, 19, image.cols - 38, image.rows - 38);
      const maskslam::CellFast fast(image, area, threshold);
      std::vector<cv::Rect> cells;
      for (int y = area.y; y < area.br().y;) {
        const int height = std::min(area.br().y - y, rng.uniform(1, 40));
        for (int x = area.x; x < area.br().x;) {
          const int width = std::min(area.br().x - x, rng.uniform(1, 40));
          cells.emplace_back(x, y, width, height);
          x += width;
        }
        y += height;
      }
      for (int i = 0; i < 50; ++i) {
        const int x = rng.uniform(area.x, area.br().x);
        const int y = rng.uniform(area.y, area.br().y);
        cells.emplace_back(x, y, rng.uniform(1, area.br().x - x + 1), rng.uniform(1, area.br().y - y + 1));
      }
      int compared = 0;
      int different = 0;
      for (const cv::Rect& cell : cells) {
        const std::vector<cv::KeyPoint> expected = fast_on_cell_alone(image, cell, threshold);
        compared += static_cast<int>(expected.size());
        different += differences(fast.corners(cell), expected);
      }
      INFO(name << ", threshold " << threshold << ": " << cells.size() << " cells, " << compared << " corners");
      CHECK(different == 0);
      if (threshold <= 20) CHECK(compared > 100);
    }
  }
}

TEST_CASE("CellFast refuses areas and cells it cannot search", "[fast]") {
  const cv::Mat image = noise(cv::Size(60, 40), 3);
  CHECK_THROWS_AS(maskslam::CellFast(image, cv::Rect(2, 3, 20, 20), 20), maskslam::InputError);
  CHECK_THROWS_AS(maskslam::CellFast(image, cv::Rect(3, 3, 55, 20), 20), maskslam::InputError);
  CHECK_THROWS_AS(maskslam::CellFast(image, cv::Rect(3, 3, 20, 20), 0), maskslam::InputError);
  CHECK_THROWS_AS(maskslam::CellFast(image, cv::Rect(3, 3, 20, 20), 256), maskslam::InputError);
  cv::Mat colour;
  cv::cvtColor(image, colour, cv::COLOR_GRAY2BGR);
  CHECK_THROWS_AS(maskslam::CellFast(colour, cv::Rect(3, 3, 20, 20), 20), maskslam::InputError);
  const maskslam::CellFast fast(image, cv::Rect(3, 3, 54, 34), 20);
  CHECK_NOTHROW(fast.corners(cv::Rect(3, 3, 54, 34)));
  CHECK_THROWS_AS(fast.corners(cv::Rect(2, 3, 10, 10)), maskslam::InputError);
  CHECK_THROWS_AS(fast.corners(cv::Rect(50, 30, 8, 4)), maskslam::InputError);
}
