#include "photo_textures.hpp"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "maskslam/error.hpp"
#include "maskslam/io/file_sequence.hpp"
#include "render_core.hpp"

namespace maskslam::detail {
namespace {

// A crop of (cols + cols/8) x (rows + rows/8), its last eighth faded into its first along each axis, so the
// tile repeats without a seam and without the mirror symmetry of a reflected tile.
cv::Mat seamless(const cv::Mat& crop, int cols, int rows) {
  cv::Mat wide = crop.colRange(0, cols).clone();
  for (int x = 0, band = crop.cols - cols; x < band; ++x) {
    const double w = (x + 0.5) / band;
    cv::Mat column = wide.col(x);
    cv::addWeighted(crop.col(x), w, crop.col(x + cols), 1.0 - w, 0.0, column);
  }
  cv::Mat tile = wide.rowRange(0, rows).clone();
  for (int y = 0, band = crop.rows - rows; y < band; ++y) {
    const double w = (y + 0.5) / band;
    cv::Mat row = tile.row(y);
    cv::addWeighted(wide.row(y), w, wide.row(y + rows), 1.0 - w, 0.0, row);
  }
  return tile;
}

}  // namespace

PhotoTextures::PhotoTextures(const WorldOptions& options)
    : files_(image_files(options.photo_textures, "photo_textures")),
      seed_(options.seed),
      strength_(options.photo_strength),
      replace_(options.photo_replace) {}

const cv::Mat& PhotoTextures::photo(std::size_t index) {
  auto found = loaded_.find(index);
  if (found != loaded_.end()) return found->second;
  const std::string name = files_[index].string();
  cv::Mat image = cv::imread(name, cv::IMREAD_COLOR);
  if (image.empty()) throw InputError("photo_textures: cannot decode " + name);
  // Textures are at most 2048 texels a side; a wallpaper's 5120 columns would only cost memory.
  const double scale = 2048.0 / std::max(image.cols, image.rows);
  if (scale < 1.0) cv::resize(image, image, cv::Size(), scale, scale, cv::INTER_AREA);
  return loaded_.emplace(index, std::move(image)).first->second;
}

cv::Mat PhotoTextures::apply(const cv::Mat& procedural, int slot) {
  CV_Assert(procedural.type() == CV_8UC3);
  if (files_.empty() || strength_ <= 0.0) return procedural;
  const auto pick = [&](int draw) { return cell_uniform(seed_, slot, draw, 0x5107); };
  const std::size_t index = std::min(files_.size() - 1, static_cast<std::size_t>(pick(0) * static_cast<double>(files_.size())));
  const cv::Mat& source = photo(index);
  // The crop keeps the tile's aspect and spans 30-100 % of the photograph's limiting side.
  const int cols = procedural.cols, rows = procedural.rows;
  const double aspect = static_cast<double>(cols + cols / 8) / (rows + rows / 8);
  const double fit = std::min(static_cast<double>(source.cols), source.rows * aspect);
  const double span = (0.3 + 0.7 * pick(1)) * fit;
  const int cw = std::max(1, static_cast<int>(span)), ch = std::max(1, static_cast<int>(span / aspect));
  const cv::Rect window(static_cast<int>(pick(2) * (source.cols - cw + 1)), static_cast<int>(pick(3) * (source.rows - ch + 1)),
                        cw, ch);
  cv::Mat crop;
  cv::resize(source(window), crop, cv::Size(cols + cols / 8, rows + rows / 8), 0, 0,
             cw > cols ? cv::INTER_AREA : cv::INTER_LINEAR);
  const cv::Mat tile = seamless(crop, cols, rows);

  const auto s = static_cast<float>(strength_);
  cv::Mat out;
  if (replace_) {
    cv::addWeighted(procedural, 1.0 - strength_, tile, strength_, 0.0, out);
    return out;
  }
  // The photograph's luminance, normalised to mean 1, modulates the texture: its detail, not its colours.
  cv::Mat grey;
  cv::cvtColor(tile, grey, cv::COLOR_BGR2GRAY);
  const double mean = cv::mean(grey)[0];
  if (mean < 1.0) return procedural;  // a black photograph has no detail to lend
  const auto inverse_mean = static_cast<float>(1.0 / mean);
  out.create(procedural.size(), CV_8UC3);
  for (int y = 0; y < rows; ++y) {
    const auto* in = procedural.ptr<cv::Vec3b>(y);
    const auto* luminance = grey.ptr<std::uint8_t>(y);
    auto* result = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < cols; ++x) {
      const float gain = 1.0f + s * (static_cast<float>(luminance[x]) * inverse_mean - 1.0f);
      for (int c = 0; c < 3; ++c) result[x][c] = cv::saturate_cast<std::uint8_t>(static_cast<float>(in[x][c]) * gain);
    }
  }
  return out;
}

}  // namespace maskslam::detail
