#include "maskslam/place/vocabulary.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>

#include "maskslam/error.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/io/checksum.hpp"
#include "maskslam/model_files.hpp"

namespace maskslam {
namespace {

using Bits = std::array<std::uint64_t, 4>;
static_assert(sizeof(Bits) == kOrbDescriptorBytes);

constexpr char kMagic[8] = {'M', 'S', 'L', 'M', 'V', 'O', 'C', '1'};
// Far above any useful tree (ORB-SLAM's has 1.1e6 nodes), low enough that a corrupt count cannot ask for
// gigabytes before the size check.
constexpr std::uint32_t kMaxNodes = 1u << 24;

Bits bits_of(const std::uint8_t* descriptor) {
  Bits bits;
  std::memcpy(bits.data(), descriptor, sizeof(Bits));
  return bits;
}

int hamming(const Bits& a, const Bits& b) {
  return std::popcount(a[0] ^ b[0]) + std::popcount(a[1] ^ b[1]) + std::popcount(a[2] ^ b[2]) +
         std::popcount(a[3] ^ b[3]);
}

void check_descriptors(const cv::Mat& descriptors, const char* where) {
  if (descriptors.empty()) return;
  if (descriptors.type() != CV_8UC1 || descriptors.cols != kOrbDescriptorBytes || descriptors.dims != 2) {
    throw InputError(std::string(where) + ": descriptors must be N x " + std::to_string(kOrbDescriptorBytes) +
                     " CV_8U ORB rows, got " + std::to_string(descriptors.rows) + " x " +
                     std::to_string(descriptors.cols) + " of type " + std::to_string(descriptors.type()));
  }
}

/// A uniform double in [0, 1) from the engine's raw bits, so that the same seed draws the same centres with
/// every standard library (std::uniform_real_distribution's algorithm is unspecified).
double uniform(std::mt19937_64& engine) { return double(engine() >> 11) * 0x1.0p-53; }

/// The bitwise majority of the members: the binary centre that minimises the summed Hamming distance.
Bits majority(const std::vector<Bits>& descriptors, const std::vector<std::uint32_t>& members) {
  std::array<std::uint32_t, 256> ones{};
  for (std::uint32_t m : members) {
    const Bits& d = descriptors[m];
    for (int word = 0; word < 4; ++word) {
      std::uint64_t v = d[std::size_t(word)];
      while (v != 0) {
        ones[std::size_t(word * 64 + std::countr_zero(v))] += 1;
        v &= v - 1;
      }
    }
  }
  Bits centre{};
  for (std::size_t bit = 0; bit < 256; ++bit) {
    if (2 * ones[bit] > members.size()) centre[bit / 64] |= std::uint64_t{1} << (bit % 64);
  }
  return centre;
}

/// k-means++ seeds: the first uniformly, each next one with probability proportional to its squared
/// distance from the nearest seed so far.
std::vector<Bits> seed_centres(const std::vector<Bits>& descriptors, const std::vector<std::uint32_t>& members,
                               int k, std::mt19937_64& engine) {
  std::vector<Bits> centres;
  centres.push_back(descriptors[members[std::size_t(uniform(engine) * double(members.size()))]]);
  std::vector<double> nearest(members.size(), std::numeric_limits<double>::max());
  while (int(centres.size()) < k) {
    double total = 0.0;
    for (std::size_t i = 0; i < members.size(); ++i) {
      const double d = hamming(descriptors[members[i]], centres.back());
      nearest[i] = std::min(nearest[i], d * d);
      total += nearest[i];
    }
    if (total == 0.0) break;
    double target = uniform(engine) * total;
    std::size_t chosen = members.size() - 1;
    for (std::size_t i = 0; i < members.size(); ++i) {
      target -= nearest[i];
      if (target < 0.0) {
        chosen = i;
        break;
      }
    }
    centres.push_back(descriptors[members[chosen]]);
  }
  return centres;
}

std::size_t nearest_centre(const Bits& d, const std::vector<Bits>& centres) {
  std::size_t best = 0;
  int best_distance = std::numeric_limits<int>::max();
  for (std::size_t c = 0; c < centres.size(); ++c) {
    const int distance = hamming(d, centres[c]);
    if (distance < best_distance) {
      best_distance = distance;
      best = c;
    }
  }
  return best;
}

/// k-medians of the members; clusters that end empty are dropped.
std::vector<std::pair<Bits, std::vector<std::uint32_t>>> cluster(const std::vector<Bits>& descriptors,
                                                                  const std::vector<std::uint32_t>& members,
                                                                  const VocabularyOptions& options,
                                                                  std::mt19937_64& engine) {
  std::vector<Bits> centres = seed_centres(descriptors, members, options.branching, engine);
  std::vector<std::size_t> assignment(members.size(), centres.size());
  std::vector<std::vector<std::uint32_t>> groups;
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    bool changed = false;
    for (std::size_t i = 0; i < members.size(); ++i) {
      const std::size_t c = nearest_centre(descriptors[members[i]], centres);
      changed = changed || c != assignment[i];
      assignment[i] = c;
    }
    groups.assign(centres.size(), {});
    for (std::size_t i = 0; i < members.size(); ++i) groups[assignment[i]].push_back(members[i]);
    if (!changed) break;
    for (std::size_t c = 0; c < centres.size(); ++c) {
      if (!groups[c].empty()) centres[c] = majority(descriptors, groups[c]);
    }
  }
  std::vector<std::pair<Bits, std::vector<std::uint32_t>>> clusters;
  for (std::size_t c = 0; c < centres.size(); ++c) {
    if (!groups[c].empty()) clusters.emplace_back(centres[c], std::move(groups[c]));
  }
  return clusters;
}

template <class T>
void write_value(std::ofstream& out, const T& value) {
  out.write(reinterpret_cast<const char*>(&value), sizeof(T));
}

template <class T>
T read_value(std::ifstream& in, const std::string& path) {
  T value{};
  if (!in.read(reinterpret_cast<char*>(&value), sizeof(T))) throw InputError("vocabulary file truncated", path);
  return value;
}

}  // namespace

double bow_similarity(const BowVector& a, const BowVector& b) {
  // For bags that each sum to 1, 1 - |a - b|_1 / 2 equals the sum over shared words of min(a_w, b_w).
  double score = 0.0;
  auto i = a.words.begin();
  auto j = b.words.begin();
  while (i != a.words.end() && j != b.words.end()) {
    if (i->first < j->first) {
      ++i;
    } else if (j->first < i->first) {
      ++j;
    } else {
      score += std::min(i->second, j->second);
      ++i;
      ++j;
    }
  }
  return score;
}

Vocabulary Vocabulary::train(const std::vector<cv::Mat>& descriptors_per_image, const VocabularyOptions& options) {
  if (options.branching < 2 || options.depth < 1 || options.max_iterations < 1) {
    throw InputError("Vocabulary::train: branching must be >= 2, depth and max_iterations >= 1");
  }
  if (std::pow(double(options.branching), double(options.depth)) > double(kMaxNodes)) {
    throw InputError("Vocabulary::train: branching^depth exceeds " + std::to_string(kMaxNodes) + " words");
  }
  if (descriptors_per_image.size() < 2) {
    throw InputError("Vocabulary::train: needs at least two images to weight the words");
  }
  std::vector<Bits> descriptors;
  for (const cv::Mat& image : descriptors_per_image) {
    check_descriptors(image, "Vocabulary::train");
    for (int r = 0; r < image.rows; ++r) descriptors.push_back(bits_of(image.ptr<std::uint8_t>(r)));
  }
  if (descriptors.empty()) throw InputError("Vocabulary::train: no descriptors");

  Vocabulary vocabulary;
  vocabulary.nodes_.emplace_back();
  std::vector<std::uint32_t> all(descriptors.size());
  for (std::uint32_t i = 0; i < all.size(); ++i) all[i] = i;
  // Breadth first, so that every node's children are appended next to each other.
  struct Pending {
    std::uint32_t node;
    int level;
    std::vector<std::uint32_t> members;
  };
  std::vector<Pending> queue;
  queue.push_back({0, 0, std::move(all)});
  std::mt19937_64 engine(options.seed);
  for (std::size_t next = 0; next < queue.size(); ++next) {
    Pending pending = std::move(queue[next]);
    if (pending.level == options.depth || pending.members.size() <= 1) continue;
    auto clusters = cluster(descriptors, pending.members, options, engine);
    if (clusters.size() <= 1) continue;
    Node& parent = vocabulary.nodes_[pending.node];
    parent.first_child = std::uint32_t(vocabulary.nodes_.size());
    parent.child_count = std::uint32_t(clusters.size());
    for (auto& [centre, members] : clusters) {
      Node child;
      child.centre = centre;
      vocabulary.nodes_.push_back(child);
      queue.push_back({std::uint32_t(vocabulary.nodes_.size() - 1), pending.level + 1, std::move(members)});
    }
  }
  vocabulary.index_words();

  // Inverse document frequency over the training images, counted with the same descent transform() uses.
  std::vector<std::uint32_t> images_with_word(vocabulary.word_count(), 0);
  for (const cv::Mat& image : descriptors_per_image) {
    std::vector<WordId> words;
    for (int r = 0; r < image.rows; ++r) words.push_back(vocabulary.word_of(image.ptr<std::uint8_t>(r)));
    std::sort(words.begin(), words.end());
    words.erase(std::unique(words.begin(), words.end()), words.end());
    for (WordId w : words) ++images_with_word[w];
  }
  const double images = double(descriptors_per_image.size());
  for (WordId w = 0; w < vocabulary.word_count(); ++w) {
    // A word no training image reached (possible after the final reassignment) is as rare as can be.
    const double containing = std::max<std::uint32_t>(images_with_word[w], 1);
    vocabulary.nodes_[vocabulary.word_nodes_[w]].weight = float(std::log(images / containing));
  }
  return vocabulary;
}

void Vocabulary::index_words() {
  word_nodes_.clear();
  for (std::uint32_t n = 0; n < nodes_.size(); ++n) {
    if (nodes_[n].child_count != 0) continue;
    nodes_[n].word = WordId(word_nodes_.size());
    word_nodes_.push_back(n);
  }
}

WordId Vocabulary::word_of(const std::uint8_t* descriptor) const {
  const Bits bits = bits_of(descriptor);
  std::uint32_t node = 0;
  while (nodes_[node].child_count != 0) {
    const Node& parent = nodes_[node];
    std::uint32_t best = parent.first_child;
    int best_distance = std::numeric_limits<int>::max();
    for (std::uint32_t c = parent.first_child; c < parent.first_child + parent.child_count; ++c) {
      const int distance = hamming(bits, nodes_[c].centre);
      if (distance < best_distance) {
        best_distance = distance;
        best = c;
      }
    }
    node = best;
  }
  return nodes_[node].word;
}

BowVector Vocabulary::transform(const cv::Mat& descriptors) const {
  check_descriptors(descriptors, "Vocabulary::transform");
  BowVector bow;
  if (descriptors.empty()) return bow;
  std::vector<WordId> words;
  words.reserve(std::size_t(descriptors.rows));
  for (int r = 0; r < descriptors.rows; ++r) words.push_back(word_of(descriptors.ptr<std::uint8_t>(r)));
  std::sort(words.begin(), words.end());
  double total = 0.0;
  for (std::size_t i = 0; i < words.size();) {
    std::size_t j = i;
    while (j < words.size() && words[j] == words[i]) ++j;
    // tf-idf: the word's share of the image times its weight; words in every training image weigh 0.
    const double weight = double(j - i) * word_weight(words[i]);
    if (weight > 0.0) {
      bow.words.emplace_back(words[i], weight);
      total += weight;
    }
    i = j;
  }
  for (auto& entry : bow.words) entry.second /= total;
  return bow;
}

void Vocabulary::save(const std::string& path) const {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw InputError("cannot write the vocabulary", path);
  out.write(kMagic, sizeof(kMagic));
  write_value(out, std::uint32_t(nodes_.size()));
  for (const Node& node : nodes_) {
    out.write(reinterpret_cast<const char*>(node.centre.data()), sizeof(Bits));
    write_value(out, node.first_child);
    write_value(out, node.child_count);
    write_value(out, node.weight);
  }
  if (!out) throw InputError("cannot write the vocabulary", path);
}

Vocabulary Vocabulary::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open the vocabulary file", path);
  char magic[sizeof(kMagic)];
  if (!in.read(magic, sizeof(magic)) || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0) {
    throw InputError("not a maskslam vocabulary file (bad magic)", path);
  }
  const auto count = read_value<std::uint32_t>(in, path);
  if (count == 0 || count > kMaxNodes) {
    throw InputError("vocabulary file corrupt: " + std::to_string(count) + " nodes", path);
  }
  Vocabulary vocabulary;
  vocabulary.nodes_.resize(count);
  for (Node& node : vocabulary.nodes_) {
    if (!in.read(reinterpret_cast<char*>(node.centre.data()), sizeof(Bits))) {
      throw InputError("vocabulary file truncated", path);
    }
    node.first_child = read_value<std::uint32_t>(in, path);
    node.child_count = read_value<std::uint32_t>(in, path);
    node.weight = read_value<float>(in, path);
  }
  if (in.peek() != std::ifstream::traits_type::eof()) throw InputError("vocabulary file has trailing bytes", path);
  // A tree laid out breadth first: children come after their parent, contiguous, each node has exactly
  // one parent. Anything else would make word_of loop or read out of bounds.
  std::uint32_t expected_child = 1;
  for (std::uint32_t n = 0; n < count; ++n) {
    const Node& node = vocabulary.nodes_[n];
    if (node.child_count == 0) {
      if (!std::isfinite(node.weight) || node.weight < 0.0f) {
        throw InputError("vocabulary file corrupt: word weight " + std::to_string(node.weight), path);
      }
      continue;
    }
    if (node.child_count == 1 || node.first_child != expected_child || node.child_count > count - expected_child) {
      throw InputError("vocabulary file corrupt: node " + std::to_string(n) + " has malformed children", path);
    }
    expected_child += node.child_count;
  }
  if (expected_child != count) throw InputError("vocabulary file corrupt: unreachable nodes", path);
  vocabulary.index_words();
  return vocabulary;
}

std::uint64_t Vocabulary::fingerprint() const {
  std::uint64_t hash = fnv1a64({});
  for (const Node& node : nodes_) {
    hash = fnv1a64({reinterpret_cast<const char*>(node.centre.data()), sizeof(Bits)}, hash);
    const std::uint32_t links[] = {node.first_child, node.child_count};
    hash = fnv1a64({reinterpret_cast<const char*>(links), sizeof links}, hash);
    hash = fnv1a64({reinterpret_cast<const char*>(&node.weight), sizeof node.weight}, hash);
  }
  return hash;
}

std::string default_vocabulary_path() { return default_model_path("orb_vocabulary.bin"); }

}  // namespace maskslam
