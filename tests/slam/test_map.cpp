#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>

#include "maskslam/error.hpp"
#include "maskslam/slam/map.hpp"

using namespace maskslam;

namespace {

// A keyframe with n keypoints at octave 0 whose descriptors are all `fill`, looking down +z from `centre`.
KeyFrame make_keyframe(int n, const Eigen::Vector3d& centre, unsigned char fill = 0) {
  KeyFrame kf;
  kf.T_camera_world = SE3d(Eigen::Quaterniond::Identity(), -centre);
  kf.keypoints.assign(std::size_t(n), cv::KeyPoint(10.f, 10.f, 31.f, -1.f, 0.f, 0));
  kf.descriptors = cv::Mat(n, 32, CV_8U, cv::Scalar(fill));
  kf.map_points.assign(std::size_t(n), kNoMapPoint);
  return kf;
}

// Points 0..n-1 observed by keypoint i of every listed keyframe.
std::vector<MapPointId> share_points(Map& map, const std::vector<KeyFrameId>& keyframes, int first_index, int n) {
  std::vector<MapPointId> ids;
  for (int i = 0; i < n; ++i) {
    const MapPointId id = map.add_map_point(Eigen::Vector3d(0, 0, 5), keyframes.front());
    for (KeyFrameId kf : keyframes) map.add_observation(id, kf, first_index + i);
    ids.push_back(id);
  }
  return ids;
}

}  // namespace

TEST_CASE("Map covisibility counts shared points and ranks keyframes", "[map]") {
  Map map;
  const KeyFrameId a = map.add_keyframe(make_keyframe(100, {0, 0, 0}));
  const KeyFrameId b = map.add_keyframe(make_keyframe(100, {1, 0, 0}));
  const KeyFrameId c = map.add_keyframe(make_keyframe(100, {2, 0, 0}));
  share_points(map, {a, b}, 0, 30);
  share_points(map, {a, b, c}, 30, 20);
  share_points(map, {a, c}, 50, 5);
  for (KeyFrameId id : {a, b, c}) map.update_covisibility(id);

  CHECK(map.keyframe(a).covisibility.at(b) == 50);
  CHECK(map.keyframe(b).covisibility.at(a) == 50);
  CHECK(map.keyframe(a).covisibility.at(c) == 25);
  CHECK(map.keyframe(b).covisibility.at(c) == 20);
  CHECK(map.best_covisible(a, 5) == std::vector<KeyFrameId>{b, c});
  CHECK(map.covisible_at_least(c, 21) == std::vector<KeyFrameId>{a});
  CHECK(map.keyframe(b).parent == a);
  CHECK(map.keyframe(c).parent == a);
  CHECK(map.keyframe(a).tracked_map_points() == 55);
}

TEST_CASE("Map keeps only the strongest edge below the sharing threshold", "[map]") {
  Map map;
  const KeyFrameId a = map.add_keyframe(make_keyframe(20, {0, 0, 0}));
  const KeyFrameId b = map.add_keyframe(make_keyframe(20, {1, 0, 0}));
  const KeyFrameId c = map.add_keyframe(make_keyframe(20, {2, 0, 0}));
  share_points(map, {a, c}, 0, 4);
  share_points(map, {b, c}, 4, 6);
  map.update_covisibility(c);
  CHECK(map.keyframe(c).covisibility == std::map<KeyFrameId, int>{{b, 6}});
  CHECK(map.keyframe(c).parent == b);
}

TEST_CASE("The tied distance follows the shortest chain of covisibility, spanning-tree and loop edges", "[map]") {
  // Eight keyframes round a circle of radius 1, each sharing points with the next: a lap of chords.
  Map map;
  std::vector<KeyFrameId> ring;
  for (int k = 0; k < 8; ++k) {
    const double a = 2 * 3.14159265358979 * k / 8;
    ring.push_back(map.add_keyframe(make_keyframe(100, {std::cos(a), std::sin(a), 0})));
  }
  for (int k = 0; k + 1 < 8; ++k) share_points(map, {ring[std::size_t(k)], ring[std::size_t(k + 1)]}, 50 * (k % 2), 20);
  for (KeyFrameId id : ring) map.update_covisibility(id);
  const double chord = 2 * std::sin(3.14159265358979 / 8);
  CHECK(map.tied_distance(ring[0], ring[0]) == 0.0);
  CHECK(map.tied_distance(ring[0], ring[7]) == Approx(7 * chord));
  CHECK(map.tied_distance(ring[7], ring[0]) == Approx(7 * chord));
  // A loop edge ties the ends: the way round is then one chord, and to the middle four either way.
  CHECK(map.tied_distance(ring[0], ring[7], {{ring[7], ring[0]}}) == Approx(chord));
  CHECK(map.tied_distance(ring[1], ring[6], {{ring[7], ring[0]}}) == Approx(3 * chord));
  // Points seen from both ends tie them as a loop edge does.
  share_points(map, {ring[0], ring[7]}, 80, 20);
  map.update_covisibility(ring[7]);
  CHECK(map.tied_distance(ring[0], ring[7]) == Approx(chord));
  // A keyframe that shares nothing and has no parent is tied to nothing.
  const KeyFrameId alone = map.add_keyframe(make_keyframe(100, {5, 5, 0}));
  CHECK(std::isinf(map.tied_distance(ring[0], alone)));
  CHECK(std::isinf(map.tied_distance(ring[0], alone + 1)));
}

TEST_CASE("Erasing a keyframe removes its observations and re-parents its children", "[map]") {
  Map map;
  const KeyFrameId a = map.add_keyframe(make_keyframe(200, {0, 0, 0}));
  const KeyFrameId b = map.add_keyframe(make_keyframe(200, {1, 0, 0}));
  const KeyFrameId c = map.add_keyframe(make_keyframe(200, {2, 0, 0}));
  const KeyFrameId d = map.add_keyframe(make_keyframe(200, {3, 0, 0}));
  share_points(map, {a, b}, 0, 20);
  const auto only_bc = share_points(map, {b, c}, 20, 20);
  share_points(map, {a, c}, 40, 16);
  share_points(map, {b, d}, 60, 30);
  share_points(map, {c, d}, 100, 20);
  for (KeyFrameId id : {a, b, c, d}) map.update_covisibility(id);
  REQUIRE(map.keyframe(c).parent == b);
  REQUIRE(map.keyframe(d).parent == b);

  map.erase_keyframe(b);
  CHECK_FALSE(map.has_keyframe(b));
  // Points seen only by b and one other keyframe drop below two observations and go with it.
  for (MapPointId id : only_bc) CHECK_FALSE(map.has_point(id));
  CHECK(map.keyframe(c).tracked_map_points() == 16 + 20);
  CHECK(map.keyframe(a).covisibility.count(b) == 0);
  // c shares 16 points with a (the erased keyframe's parent); d reaches the tree only through c.
  CHECK(map.keyframe(c).parent == a);
  CHECK(map.keyframe(d).parent == c);
}

TEST_CASE("Replacing a map point moves its observations", "[map]") {
  Map map;
  const KeyFrameId a = map.add_keyframe(make_keyframe(10, {0, 0, 0}));
  const KeyFrameId b = map.add_keyframe(make_keyframe(10, {1, 0, 0}));
  const KeyFrameId c = map.add_keyframe(make_keyframe(10, {2, 0, 0}));
  const MapPointId keep = share_points(map, {a, b}, 0, 1).front();
  const MapPointId fused = share_points(map, {b, c}, 1, 1).front();
  map.replace_map_point(fused, keep);
  CHECK_FALSE(map.has_point(fused));
  const MapPoint& p = map.point(keep);
  CHECK(p.observations == std::map<KeyFrameId, int>{{a, 0}, {b, 0}, {c, 1}});
  CHECK(map.keyframe(b).map_points[1] == kNoMapPoint);
  CHECK(map.keyframe(c).map_points[1] == keep);
}

TEST_CASE("A point's descriptor is the observation with the least median distance", "[map]") {
  Map map;
  // Hamming distances between all-0x00, all-0x01 and all-0xFF rows: 32, 256 and 224 bits.
  const KeyFrameId a = map.add_keyframe(make_keyframe(1, {0, 0, 0}, 0x00));
  const KeyFrameId b = map.add_keyframe(make_keyframe(1, {1, 0, 0}, 0x01));
  const KeyFrameId c = map.add_keyframe(make_keyframe(1, {2, 0, 0}, 0xFF));
  const MapPointId id = share_points(map, {a, b, c}, 0, 1).front();
  map.update_descriptor(id);
  // Medians over {0, d1, d2}: 0x00 -> 32, 0x01 -> 32, 0xFF -> 224; the first minimum wins.
  CHECK(map.point(id).descriptor.at<unsigned char>(0, 0) == 0x00);
}

TEST_CASE("Scale-invariance distances follow the observing octave", "[map]") {
  Map map(1.2, 8);
  KeyFrame kf = make_keyframe(1, {0, 0, 0});
  kf.keypoints[0].octave = 2;
  const KeyFrameId a = map.add_keyframe(kf);
  const KeyFrameId b = map.add_keyframe(make_keyframe(1, {2, 0, 0}));
  const MapPointId id = map.add_map_point(Eigen::Vector3d(0, 0, 4), a);
  map.add_observation(id, a, 0);
  map.add_observation(id, b, 0);
  map.update_normal_and_depth(id);
  const MapPoint& p = map.point(id);
  CHECK(p.max_distance == Approx(4.0 * 1.44));
  CHECK(p.min_distance == Approx(4.0 * 1.44 / std::pow(1.2, 7)));
  const Eigen::Vector3d expected = (Eigen::Vector3d(0, 0, 1) + Eigen::Vector3d(-2, 0, 4).normalized()) / 2.0;
  CHECK((p.normal - expected).norm() < 1e-12);
  CHECK(map.predict_octave(p, 4.0) == 2);
  CHECK(map.predict_octave(p, 4.0 * 1.44) == 0);
  CHECK(map.predict_octave(p, 0.01) == 7);
}

TEST_CASE("What was made after a snapshot follows the correction of the keyframes the snapshot held", "[map]") {
  Map map;
  const KeyFrameId a = map.add_keyframe(make_keyframe(40, {0, 0, 0}));
  const KeyFrameId b = map.add_keyframe(make_keyframe(40, {1, 0, 0}));
  share_points(map, {a, b}, 0, 20);
  const MapPointId old_point = map.add_map_point(Eigen::Vector3d(0.5, 0.2, 4), a);
  map.add_observation(old_point, a, 39);
  // Made while a background solve ran: c under b, d under c, and their points, anchored to b, c and d.
  const MapPointId first_new_point = old_point + 1;
  const KeyFrameId c = map.add_keyframe(make_keyframe(40, {2, 0, 0}));
  share_points(map, {b, c}, 20, 18);
  const KeyFrameId d = map.add_keyframe(make_keyframe(40, {3, 0.5, 0}));
  share_points(map, {c, d}, 0, 16);
  for (KeyFrameId id : {a, b, c, d}) map.update_covisibility(id);
  REQUIRE(map.keyframe(c).parent == b);
  REQUIRE(map.keyframe(d).parent == c);
  const MapPointId by_d = map.add_map_point(Eigen::Vector3d(3, 1, 5), d);
  map.add_observation(by_d, d, 39);
  std::map<MapPointId, Eigen::Vector3d> made;
  for (auto it = map.points().lower_bound(first_new_point); it != map.points().end(); ++it) {
    made.emplace(it->first, it->second.position_world);
  }
  REQUIRE(made.size() == 18 + 16 + 1);

  std::map<KeyFrameId, SE3d> before;
  for (const auto& [id, keyframe] : map.keyframes()) before.emplace(id, keyframe.T_camera_world);
  // The solve moved the snapshot's keyframes as if the world had turned 10 degrees about z and shifted:
  // a camera sees at W X what it saw at X.
  const SE3d W(Eigen::Quaterniond(Eigen::AngleAxisd(0.1745, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(0.5, -0.2, 0.1));
  for (KeyFrameId id : {a, b}) map.keyframe(id).T_camera_world = before.at(id) * W.inverse();

  CHECK(map.carry_along_correction(before, c, first_new_point) == 2);
  for (KeyFrameId id : {c, d}) {
    const SE3d expected = before.at(id) * W.inverse();
    CHECK((map.keyframe(id).T_camera_world.matrix() - expected.matrix()).norm() < 1e-12);
  }
  for (const auto& [id, position] : made) CHECK((map.point(id).position_world - W * position).norm() < 1e-12);
  // The solve placed the points it held itself.
  CHECK(map.point(old_point).position_world == Eigen::Vector3d(0.5, 0.2, 4));

  before.erase(b);
  CHECK_THROWS_WITH(map.carry_along_correction(before, c, first_new_point),
                    Catch::Contains("no pose before the correction for keyframe 1"));
}

TEST_CASE("A keyframe's geometry scale follows the change of depth a correction made around it", "[map]") {
  Map map;
  const KeyFrameId a = map.add_keyframe(make_keyframe(10, {0, 0, 0}));
  const KeyFrameId b = map.add_keyframe(make_keyframe(10, {1, 0, 0}));
  const KeyFrameId lone = map.add_keyframe(make_keyframe(10, {2, 0, 0}));
  // a sees five points at depths 2..6 (median 4), b sees three of them.
  std::vector<MapPointId> points;
  for (int i = 0; i < 5; ++i) {
    points.push_back(map.add_map_point(Eigen::Vector3d(0.1 * i, 0, 2 + i), a));
    map.add_observation(points.back(), a, i);
    if (i >= 2) map.add_observation(points.back(), b, i);
  }
  map.keyframe(a).geometry_scale = 0.5;
  const std::map<KeyFrameId, double> before = map.median_depths();
  CHECK(before.at(a) == 4.0);
  CHECK(before.at(b) == 5.0);
  CHECK(before.at(lone) == 0.0);

  // The correction scaled a's surroundings by 1.5 about a's centre, and moved b a metre back along z.
  for (MapPointId id : points) map.point(id).position_world *= 1.5;
  map.keyframe(b).T_camera_world = SE3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-1, 0, 1));
  map.follow_scale_change(before);
  CHECK(map.keyframe(a).geometry_scale == Approx(0.75));
  // b's points now lie at depths 7, 8.5 and 10 from the camera a metre further back: median 8.5, against 5.
  CHECK(map.keyframe(b).geometry_scale == Approx(8.5 / 5.0));
  CHECK(map.keyframe(lone).geometry_scale == 1.0);
  // A keyframe that saw points and sees none now keeps its scale rather than taking 0.
  for (MapPointId id : points) map.erase_map_point(id);
  map.follow_scale_change(before);
  CHECK(map.keyframe(a).geometry_scale == Approx(0.75));
}

TEST_CASE("The median depth of a frame's points skips those the map no longer holds", "[map]") {
  Map map;
  const KeyFrameId a = map.add_keyframe(make_keyframe(10, {0, 0, 0}));
  std::vector<MapPointId> points;
  for (int i = 0; i < 5; ++i) {
    points.push_back(map.add_map_point(Eigen::Vector3d(0.1 * i, 0, 2 + i), a));  // depths 2..6 from a
    map.add_observation(points.back(), a, i);
  }
  // A camera half a metre ahead of a, and two more slots: an unmatched keypoint and a point erased since.
  const SE3d ahead(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -0.5));
  std::vector<MapPointId> seen = points;
  seen.push_back(kNoMapPoint);
  CHECK(map.median_depth(ahead, seen) == 3.5);
  map.erase_map_point(points[0]);
  map.erase_map_point(points[1]);
  CHECK(map.median_depth(ahead, seen) == 4.5);  // depths 3.5, 4.5, 5.5 left
  CHECK(map.median_depth(a) == 5.0);
  CHECK(map.median_depth(ahead, {kNoMapPoint, points[0]}) == 0.0);
}

TEST_CASE("Map rejects inconsistent input with InputError", "[map]") {
  Map map;
  KeyFrame kf = make_keyframe(3, {0, 0, 0});
  kf.map_points.pop_back();
  CHECK_THROWS_AS(map.add_keyframe(kf), InputError);
  const KeyFrameId a = map.add_keyframe(make_keyframe(3, {0, 0, 0}));
  CHECK_THROWS_AS(map.add_map_point(Eigen::Vector3d(0, std::nan(""), 1), a), InputError);
  const MapPointId id = map.add_map_point(Eigen::Vector3d(0, 0, 1), a);
  CHECK_THROWS_AS(map.add_observation(id, a, 3), InputError);
  CHECK_THROWS_AS(map.keyframe(99), InputError);
  CHECK_THROWS_AS(Map(1.0, 8), InputError);
}
