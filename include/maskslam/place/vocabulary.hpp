#pragma once

// A visual vocabulary of ORB descriptors, as DBoW2 builds for ORB-SLAM: a tree of binary cluster centres
// whose leaves are the words. An image becomes a bag of words weighted by tf-idf, and two bags compare in
// constant time per shared word, which is what lets relocalisation and place recognition skip the
// keyframes that share nothing with a frame instead of matching descriptors against every one of them.
//
//   const Vocabulary vocabulary = Vocabulary::load(default_vocabulary_path());
//   const BowVector a = vocabulary.transform(frame_a.descriptors);
//   const double s = bow_similarity(a, vocabulary.transform(frame_b.descriptors));  // 0 .. 1

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

namespace maskslam {

using WordId = std::uint32_t;

/// An image as a bag of visual words: (word, weight) pairs sorted by word, positive weights summing to 1.
struct BowVector {
  std::vector<std::pair<WordId, double>> words;

  bool empty() const { return words.empty(); }
};

/// DBoW2's L1 score of two bags, 1 - |a - b|_1 / 2: 1 for the same bag, 0 when no word is shared.
double bow_similarity(const BowVector& a, const BowVector& b);

/// Settings of Vocabulary::train. The shipped vocabulary uses the defaults: 10 x 10 x 10 x 10 = 10^4 words.
struct VocabularyOptions {
  int branching = 10;  ///< children per node, >= 2
  int depth = 4;       ///< levels below the root, >= 1
  int max_iterations = 10;
  std::uint64_t seed = 1;
};

class Vocabulary {
 public:
  /// Hierarchical k-medians (k-means++ seeding, bitwise-majority centres) over the rows of every image's
  /// N x 32 CV_8U ORB descriptors; each leaf's weight is log(images / images that contain the word).
  /// Deterministic for given options. InputError for malformed descriptors or fewer than two images.
  static Vocabulary train(const std::vector<cv::Mat>& descriptors_per_image, const VocabularyOptions& options = {});
  /// Reads a file written by save(). InputError naming the path for a missing, truncated or corrupt file.
  static Vocabulary load(const std::string& path);
  void save(const std::string& path) const;

  /// The tf-idf bag of the descriptors, L1-normalised; empty for no descriptors.
  /// InputError unless descriptors are N x 32 CV_8U (or empty).
  BowVector transform(const cv::Mat& descriptors) const;
  /// The word a single 32-byte descriptor falls into.
  WordId word_of(const std::uint8_t* descriptor) const;

  /// Identifies the tree and its weights: a map file records the fingerprint of the vocabulary its
  /// keyframes were indexed with, and refuses to load with another.
  std::uint64_t fingerprint() const;

  std::size_t word_count() const { return word_nodes_.size(); }
  std::size_t node_count() const { return nodes_.size(); }
  double word_weight(WordId word) const { return nodes_[word_nodes_[word]].weight; }

 private:
  using Bits = std::array<std::uint64_t, 4>;
  struct Node {
    Bits centre{};
    std::uint32_t first_child = 0;
    std::uint32_t child_count = 0;
    WordId word = 0;
    float weight = 0.0f;
  };

  Vocabulary() = default;
  void index_words();

  std::vector<Node> nodes_;  ///< nodes_[0] is the root; a node's children are contiguous
  std::vector<std::uint32_t> word_nodes_;
};

/// model_directory() / "orb_vocabulary.bin", the vocabulary `maskslam-vocab` trains on the synthetic worlds;
/// InputError naming the path when it is missing.
std::string default_vocabulary_path();

}  // namespace maskslam
