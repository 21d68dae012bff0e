#include <catch2/catch.hpp>
#include <limits>

#include "maskslam/error.hpp"
#include "maskslam/eval/association.hpp"

using maskslam::associate_timestamps;
using maskslam::TimestampMatch;

namespace {

std::vector<std::pair<std::size_t, std::size_t>> pairs_of(const std::vector<TimestampMatch>& matches) {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (const TimestampMatch& match : matches) pairs.emplace_back(match.first, match.second);
  return pairs;
}

using Pairs = std::vector<std::pair<std::size_t, std::size_t>>;

}  // namespace

TEST_CASE("association takes the closest pairs first, each timestamp once", "[eval][association]") {
  // Candidates: (1.00, 1.015) 0.015, (1.03, 1.015) 0.015, (1.03, 1.04) 0.01. Greedy takes 0.01 first, which
  // frees 1.015 for 1.00; a per-element nearest search would give both 1.00 and 1.03 to 1.015.
  CHECK(pairs_of(associate_timestamps({1.00, 1.03}, {1.015, 1.04}, 0.02)) == Pairs{{0, 0}, {1, 1}});
  // 5.0 is 0.5 from 5.5, not strictly below max_difference = 0.5: left out, as the TUM tools do.
  CHECK(pairs_of(associate_timestamps({0.0, 5.0}, {0.25, 5.5}, 0.5)) == Pairs{{0, 0}});
  // An exact tie (dyadic values) goes to the earlier first timestamp.
  CHECK(pairs_of(associate_timestamps({1.0, 1.5}, {1.25}, 0.5)) == Pairs{{0, 0}});
}

TEST_CASE("association handles offsets, unsorted input and unmatched poses", "[eval][association]") {
  const std::vector<double> first{10.0, 10.1, 10.2, 10.3, 10.4};
  // The second clock runs 2 s behind, shuffled, with 10.2 missing and an extra stamp far away.
  const std::vector<double> second{8.305, 8.0, 20.0, 8.102, 8.396};
  CHECK(pairs_of(associate_timestamps(first, second, 0.02, 2.0)) == Pairs{{0, 1}, {1, 3}, {3, 0}, {4, 4}});
  CHECK(associate_timestamps(first, second, 0.02).empty());
  CHECK(associate_timestamps({}, second).empty());
}

TEST_CASE("association rejects bad arguments", "[eval][association]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(associate_timestamps({1.0}, {1.0}, 0.0), maskslam::InputError);
  CHECK_THROWS_AS(associate_timestamps({1.0}, {1.0}, -1.0), maskslam::InputError);
  CHECK_THROWS_AS(associate_timestamps({1.0, nan}, {1.0}), maskslam::InputError);
  CHECK_THROWS_AS(associate_timestamps({1.0}, {1.0}, 0.02, nan), maskslam::InputError);
}
