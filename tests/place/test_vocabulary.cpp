#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include "maskslam/error.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/place/vocabulary.hpp"
#include "maskslam/sim/world.hpp"

using namespace maskslam;

namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("maskslam_test_vocabulary_" + name)).string();
}

std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

/// Four random 256-bit prototypes and copies of them with three bits flipped; image i holds copies of
/// prototype 0 always, of prototype 1 in even images, of 2 in image 0 only, of 3 in images 0 and 1.
struct ClusteredImages {
  std::vector<cv::Mat> images;
  std::vector<cv::Mat> prototypes;
};

ClusteredImages clustered_images() {
  std::mt19937 engine(7);
  ClusteredImages data;
  for (int p = 0; p < 4; ++p) {
    cv::Mat prototype(1, 32, CV_8UC1);
    for (int b = 0; b < 32; ++b) prototype.at<std::uint8_t>(b) = std::uint8_t(engine() & 0xff);
    data.prototypes.push_back(prototype);
  }
  const auto noisy_copy = [&](int p) {
    cv::Mat copy = data.prototypes[std::size_t(p)].clone();
    for (int flip = 0; flip < 3; ++flip) {
      const unsigned bit = engine() % 256;
      copy.at<std::uint8_t>(int(bit / 8)) ^= std::uint8_t(1u << (bit % 8));
    }
    return copy;
  };
  for (int image = 0; image < 8; ++image) {
    cv::Mat rows;
    for (int copy = 0; copy < 10; ++copy) {
      rows.push_back(noisy_copy(0));
      if (image % 2 == 0) rows.push_back(noisy_copy(1));
      if (image == 0) rows.push_back(noisy_copy(2));
      if (image <= 1) rows.push_back(noisy_copy(3));
    }
    data.images.push_back(rows);
  }
  return data;
}

}  // namespace

TEST_CASE("bow_similarity is DBoW2's L1 score", "[vocabulary]") {
  const BowVector a{{{1, 0.5}, {2, 0.5}}};
  const BowVector b{{{2, 0.25}, {3, 0.75}}};
  // 1 - (|0.5 - 0| + |0.5 - 0.25| + |0 - 0.75|) / 2 = 1 - 1.5 / 2
  CHECK(bow_similarity(a, b) == Approx(0.25));
  CHECK(bow_similarity(b, a) == Approx(0.25));
  CHECK(bow_similarity(a, a) == Approx(1.0));
  CHECK(bow_similarity(a, BowVector{{{9, 1.0}}}) == 0.0);
  CHECK(bow_similarity(a, BowVector{}) == 0.0);
}

TEST_CASE("A trained vocabulary gives each cluster its word and weights words by inverse document frequency",
          "[vocabulary]") {
  const ClusteredImages data = clustered_images();
  VocabularyOptions options;
  options.branching = 4;
  options.depth = 1;
  const Vocabulary vocabulary = Vocabulary::train(data.images, options);
  REQUIRE(vocabulary.word_count() == 4);
  std::vector<WordId> word(4);
  for (std::size_t p = 0; p < 4; ++p) word[p] = vocabulary.word_of(data.prototypes[p].ptr<std::uint8_t>());
  for (std::size_t p = 0; p < 4; ++p) {
    for (std::size_t q = p + 1; q < 4; ++q) CHECK(word[p] != word[q]);
  }
  // Every noisy copy lands on its prototype's word.
  for (const cv::Mat& image : data.images) {
    for (int r = 0; r < image.rows; ++r) {
      const WordId w = vocabulary.word_of(image.ptr<std::uint8_t>(r));
      CHECK(std::find(word.begin(), word.end(), w) != word.end());
    }
  }
  // log(8 images / images with the word): in all 8, in 4, in 1, in 2.
  CHECK(vocabulary.word_weight(word[0]) == Approx(0.0).margin(1e-7));
  CHECK(vocabulary.word_weight(word[1]) == Approx(std::log(2.0)));
  CHECK(vocabulary.word_weight(word[2]) == Approx(std::log(8.0)));
  CHECK(vocabulary.word_weight(word[3]) == Approx(std::log(4.0)));

  // Image 0 has ten copies of each prototype: tf-idf weights 10 log 2, 10 log 8, 10 log 4 (prototype 0
  // weighs nothing), divided by their sum 10 log 64.
  const BowVector bow = vocabulary.transform(data.images[0]);
  REQUIRE(bow.words.size() == 3);
  double total = 0.0;
  for (const auto& [w, weight] : bow.words) {
    total += weight;
    if (w == word[1]) CHECK(weight == Approx(std::log(2.0) / std::log(64.0)));
    if (w == word[2]) CHECK(weight == Approx(std::log(8.0) / std::log(64.0)));
    if (w == word[3]) CHECK(weight == Approx(std::log(4.0) / std::log(64.0)));
  }
  CHECK(total == Approx(1.0));
  CHECK(std::is_sorted(bow.words.begin(), bow.words.end()));
  CHECK(bow_similarity(bow, vocabulary.transform(data.images[0])) == Approx(1.0));
  // Image 3 holds only prototype 0, which every image has: nothing distinguishes it.
  CHECK(vocabulary.transform(data.images[3]).empty());
  CHECK(vocabulary.transform(cv::Mat()).empty());
}

TEST_CASE("Training is deterministic and a saved vocabulary loads back identical", "[vocabulary]") {
  const ClusteredImages data = clustered_images();
  VocabularyOptions options;
  options.branching = 3;
  options.depth = 3;
  const std::string a = temp_path("a.bin");
  const std::string b = temp_path("b.bin");
  const std::string c = temp_path("c.bin");
  Vocabulary::train(data.images, options).save(a);
  Vocabulary::train(data.images, options).save(b);
  CHECK(file_bytes(a) == file_bytes(b));
  const Vocabulary loaded = Vocabulary::load(a);
  loaded.save(c);
  CHECK(file_bytes(a) == file_bytes(c));
  const Vocabulary trained = Vocabulary::train(data.images, options);
  CHECK(loaded.word_count() == trained.word_count());
  for (const cv::Mat& image : data.images) {
    const BowVector x = loaded.transform(image);
    const BowVector y = trained.transform(image);
    CHECK(x.words == y.words);
  }
  std::filesystem::remove(a);
  std::filesystem::remove(b);
  std::filesystem::remove(c);
}

TEST_CASE("Malformed descriptors and vocabulary files give InputError", "[vocabulary]") {
  const ClusteredImages data = clustered_images();
  VocabularyOptions options;
  options.branching = 2;
  options.depth = 2;
  const Vocabulary vocabulary = Vocabulary::train(data.images, options);
  CHECK_THROWS_AS(vocabulary.transform(cv::Mat(5, 32, CV_32FC1, cv::Scalar(0))), InputError);
  CHECK_THROWS_WITH(vocabulary.transform(cv::Mat(5, 16, CV_8UC1, cv::Scalar(0))), Catch::Contains("N x 32 CV_8U"));
  CHECK_THROWS_AS(Vocabulary::train({data.images[0]}, options), InputError);
  CHECK_THROWS_AS(Vocabulary::train({cv::Mat(), cv::Mat()}, options), InputError);
  options.branching = 1;
  CHECK_THROWS_AS(Vocabulary::train(data.images, options), InputError);

  const std::string path = temp_path("corrupt.bin");
  vocabulary.save(path);
  const std::string good = file_bytes(path);
  CHECK_THROWS_WITH(Vocabulary::load(temp_path("missing.bin")), Catch::Contains("cannot open"));
  write_bytes(path, "not a vocabulary at all");
  CHECK_THROWS_WITH(Vocabulary::load(path), Catch::Contains("bad magic"));
  write_bytes(path, good.substr(0, good.size() / 2));
  CHECK_THROWS_WITH(Vocabulary::load(path), Catch::Contains("truncated"));
  write_bytes(path, good + "x");
  CHECK_THROWS_WITH(Vocabulary::load(path), Catch::Contains("trailing"));
  // The root's first_child (bytes 12 + 32 onwards) pointing at itself would make every descent loop.
  std::string cyclic = good;
  cyclic[12 + 32] = 0;
  write_bytes(path, cyclic);
  CHECK_THROWS_WITH(Vocabulary::load(path), Catch::Contains("malformed children"));
  std::filesystem::remove(path);
}

TEST_CASE("The shipped vocabulary tells a nearby view from a distant one in every world", "[vocabulary]") {
  const Vocabulary vocabulary = Vocabulary::load(default_vocabulary_path());
  CHECK(vocabulary.word_count() == 10000);
  const OrbExtractor extractor;
  for (const char* kind : {"endoscope", "driving", "underwater"}) {
    WorldOptions options;
    options.seed = 5;
    options.frames = 300;
    options.moving_objects = false;
    const World world = make_world(kind, options);
    const auto bag = [&](int frame) { return vocabulary.transform(extractor.extract(world.render(frame).image).descriptors); };
    const BowVector here = bag(100);
    const double near = bag(103).empty() ? 0.0 : bow_similarity(here, bag(103));
    const double far = bow_similarity(here, bag(250));
    INFO(kind << ": similarity 3 frames on " << near << ", 150 frames on " << far);
    // Measured: 0.223 / 0.134 endoscope, 0.213 / 0.134 driving, 0.220 / 0.152 underwater. The worlds'
    // procedural textures repeat, so a distant view still shares many words.
    CHECK(near > 1.3 * far);
    CHECK(near > 0.15);
  }
}
