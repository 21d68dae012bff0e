#include "maskslam/slam/map_file.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <system_error>

#include "maskslam/error.hpp"
#include "maskslam/features/orb_extractor.hpp"
#include "maskslam/io/checksum.hpp"

namespace maskslam {
namespace {

static_assert(std::endian::native == std::endian::little, "map files are written little-endian as in memory");

constexpr char kMagic[8] = {'M', 'S', 'L', 'M', 'M', 'A', 'P', '\0'};
constexpr std::size_t kHeaderBytes = sizeof(kMagic) + 4 + 8 + 8;
// The least a keypoint (floats, octave, class id, undistorted pixel, colour, point id, descriptor) and an
// observation take, by which the counts are bounded before anything is allocated.
constexpr std::size_t kKeypointBytes = 5 * 4 + 2 * 4 + 2 * 8 + 3 + 4 + kOrbDescriptorBytes;
constexpr std::size_t kObservationBytes = 8;
constexpr std::size_t kKeyframeBytes = 4 + 8 + 7 * 8 + 1 + 4 + 1 + 8 + 4 + 4;
constexpr std::size_t kPointBytes = 4 + 3 * 8 + kOrbDescriptorBytes + 4 + 3 * 8 + 2 * 8 + 4 + 2 * 4 + 3 + 1;

class Writer {
 public:
  template <class T>
  void put(const T& value) {
    static_assert(std::is_arithmetic_v<T>);
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void put_bytes(const void* data, std::size_t n) { bytes_.append(static_cast<const char*>(data), n); }
  void put_count(std::size_t n) { put(std::uint32_t(n)); }
  std::string& bytes() { return bytes_; }

 private:
  std::string bytes_;
};

// Within a few percent of the payload's size, so that writing it grows the buffer once.
std::size_t payload_size_estimate(const Map& map) {
  std::size_t bytes = 256;
  for (const auto& [id, keyframe] : map.keyframes()) {
    bytes += kKeyframeBytes + keyframe.keypoints.size() * kKeypointBytes + keyframe.covisibility.size() * 8;
  }
  for (const auto& [id, point] : map.points()) bytes += kPointBytes + point.observations.size() * kObservationBytes;
  return bytes;
}

class Reader {
 public:
  Reader(const std::string& bytes, std::size_t begin, const std::string& source)
      : bytes_(bytes), position_(begin), source_(source) {}

  template <class T>
  T get() {
    static_assert(std::is_arithmetic_v<T>);
    T value{};
    std::memcpy(&value, take(sizeof(T)), sizeof(T));
    return value;
  }
  const char* take(std::size_t n) {
    if (n > bytes_.size() - position_) fail("truncated");
    const char* data = bytes_.data() + position_;
    position_ += n;
    return data;
  }
  /// A count of items that take at least `item_bytes` each, refused when the bytes left cannot hold them.
  std::size_t count(std::size_t item_bytes, const char* what) {
    const auto n = get<std::uint32_t>();
    if (std::size_t(n) * item_bytes > bytes_.size() - position_) {
      fail("truncated or corrupt: " + std::to_string(n) + " " + what);
    }
    return n;
  }
  double finite() {
    const double value = get<double>();
    if (!std::isfinite(value)) fail("a value that is not finite");
    return value;
  }
  bool at_end() const { return position_ == bytes_.size(); }
  [[noreturn]] void fail(const std::string& what) const { throw InputError("map file " + what, source_); }

 private:
  const std::string& bytes_;
  std::size_t position_;
  const std::string& source_;
};

void put_pose(Writer& out, const SE3d& T) {
  const Eigen::Quaterniond& q = T.quaternion();
  for (double v : {q.x(), q.y(), q.z(), q.w()}) out.put(v);
  for (int i = 0; i < 3; ++i) out.put(T.translation()[i]);
}

SE3d get_pose(Reader& in) {
  const double x = in.finite(), y = in.finite(), z = in.finite(), w = in.finite();
  const Eigen::Quaterniond q(w, x, y, z);
  if (std::abs(q.norm() - 1.0) > 1e-6) in.fail("corrupt: a rotation that is not of unit norm");
  Eigen::Vector3d t;
  for (int i = 0; i < 3; ++i) t[i] = in.finite();
  return SE3d::from_unit_quaternion(q, t);
}

void put_vector3(Writer& out, const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) out.put(v[i]);
}

Eigen::Vector3d get_vector3(Reader& in) {
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = in.finite();
  return v;
}

void put_camera(Writer& out, const PinholeCamera& c) {
  for (double v : {c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2, c.k3}) out.put(v);
  out.put(std::int32_t(c.width));
  out.put(std::int32_t(c.height));
}

PinholeCamera get_camera(Reader& in) {
  PinholeCamera c;
  for (double* v : {&c.fx, &c.fy, &c.cx, &c.cy, &c.k1, &c.k2, &c.p1, &c.p2, &c.k3}) *v = in.finite();
  c.width = in.get<std::int32_t>();
  c.height = in.get<std::int32_t>();
  return c;
}

std::string describe(const PinholeCamera& c) {
  return std::to_string(c.width) + "x" + std::to_string(c.height) + " fx " + std::to_string(c.fx) + " fy " +
         std::to_string(c.fy) + " cx " + std::to_string(c.cx) + " cy " + std::to_string(c.cy);
}

void put_keyframe(Writer& out, const KeyFrame& kf) {
  out.put(kf.id);
  out.put(kf.timestamp);
  put_pose(out, kf.T_camera_world);
  out.put(std::uint8_t(kf.has_parent));
  out.put(kf.parent);
  out.put(std::uint8_t(kf.bad));
  out.put(kf.geometry_scale);
  out.put_count(kf.keypoints.size());
  for (std::size_t i = 0; i < kf.keypoints.size(); ++i) {
    const cv::KeyPoint& kp = kf.keypoints[i];
    for (float v : {kp.pt.x, kp.pt.y, kp.size, kp.angle, kp.response}) out.put(v);
    out.put(std::int32_t(kp.octave));
    out.put(std::int32_t(kp.class_id));
    out.put(kf.undistorted[i].x());
    out.put(kf.undistorted[i].y());
    out.put_bytes(&kf.colours_bgr[i][0], 3);
    out.put(kf.map_points[i]);
    out.put_bytes(kf.descriptors.ptr(int(i)), kOrbDescriptorBytes);
  }
  out.put_count(kf.covisibility.size());
  for (const auto& [other, shared] : kf.covisibility) {
    out.put(other);
    out.put(std::int32_t(shared));
  }
}

KeyFrame get_keyframe(Reader& in) {
  KeyFrame kf;
  kf.id = in.get<KeyFrameId>();
  kf.timestamp = in.finite();
  kf.T_camera_world = get_pose(in);
  kf.has_parent = in.get<std::uint8_t>() != 0;
  kf.parent = in.get<KeyFrameId>();
  kf.bad = in.get<std::uint8_t>() != 0;
  kf.geometry_scale = in.finite();
  const std::size_t n = in.count(kKeypointBytes, "keypoints");
  kf.keypoints.resize(n);
  kf.undistorted.resize(n);
  kf.colours_bgr.resize(n);
  kf.map_points.resize(n);
  kf.descriptors.create(int(n), kOrbDescriptorBytes, CV_8U);
  for (std::size_t i = 0; i < n; ++i) {
    cv::KeyPoint& kp = kf.keypoints[i];
    for (float* v : {&kp.pt.x, &kp.pt.y, &kp.size, &kp.angle, &kp.response}) *v = in.get<float>();
    kp.octave = in.get<std::int32_t>();
    kp.class_id = in.get<std::int32_t>();
    kf.undistorted[i].x() = in.finite();
    kf.undistorted[i].y() = in.finite();
    std::memcpy(&kf.colours_bgr[i][0], in.take(3), 3);
    kf.map_points[i] = in.get<MapPointId>();
    std::memcpy(kf.descriptors.ptr(int(i)), in.take(kOrbDescriptorBytes), kOrbDescriptorBytes);
  }
  const std::size_t links = in.count(kObservationBytes, "covisibility links");
  for (std::size_t k = 0; k < links; ++k) {
    const auto other = in.get<KeyFrameId>();
    kf.covisibility[other] = in.get<std::int32_t>();
  }
  return kf;
}

void put_point(Writer& out, const MapPoint& p) {
  out.put(p.id);
  put_vector3(out, p.position_world);
  out.put_bytes(p.descriptor.ptr(), kOrbDescriptorBytes);
  out.put_count(p.observations.size());
  for (const auto& [keyframe, keypoint] : p.observations) {
    out.put(keyframe);
    out.put(std::int32_t(keypoint));
  }
  put_vector3(out, p.normal);
  out.put(p.min_distance);
  out.put(p.max_distance);
  out.put(p.first_keyframe);
  out.put(std::int32_t(p.visible));
  out.put(std::int32_t(p.found));
  out.put_bytes(&p.colour_bgr[0], 3);
  out.put(std::uint8_t(p.bad));
}

MapPoint get_point(Reader& in) {
  MapPoint p;
  p.id = in.get<MapPointId>();
  p.position_world = get_vector3(in);
  p.descriptor.create(1, kOrbDescriptorBytes, CV_8U);
  std::memcpy(p.descriptor.ptr(), in.take(kOrbDescriptorBytes), kOrbDescriptorBytes);
  const std::size_t n = in.count(kObservationBytes, "observations");
  for (std::size_t k = 0; k < n; ++k) {
    const auto keyframe = in.get<KeyFrameId>();
    if (!p.observations.emplace(keyframe, in.get<std::int32_t>()).second) {
      in.fail("corrupt: point " + std::to_string(p.id) + " lists keyframe " + std::to_string(keyframe) + " twice");
    }
  }
  p.normal = get_vector3(in);
  p.min_distance = in.finite();
  p.max_distance = in.finite();
  p.first_keyframe = in.get<KeyFrameId>();
  p.visible = in.get<std::int32_t>();
  p.found = in.get<std::int32_t>();
  std::memcpy(&p.colour_bgr[0], in.take(3), 3);
  p.bad = in.get<std::uint8_t>() != 0;
  return p;
}

}  // namespace

std::string encode_map(const Map& map, const MapFileExtras& extras) {
  Writer payload;
  payload.bytes().reserve(payload_size_estimate(map) + extras.loop_edges.size() * 8);
  put_camera(payload, extras.camera);
  payload.put(map.scale_factor());
  payload.put(std::int32_t(map.n_levels()));
  payload.put(std::uint64_t(map.vocabulary() != nullptr ? map.vocabulary()->fingerprint() : 0));
  payload.put(map.next_keyframe_id());
  payload.put(map.next_point_id());
  payload.put_count(map.keyframe_count());
  for (const auto& [id, keyframe] : map.keyframes()) put_keyframe(payload, keyframe);
  payload.put_count(map.point_count());
  for (const auto& [id, point] : map.points()) put_point(payload, point);
  payload.put_count(extras.loop_edges.size());
  for (const auto& [current, loop] : extras.loop_edges) {
    payload.put(current);
    payload.put(loop);
  }

  Writer file;
  file.bytes().reserve(kHeaderBytes + payload.bytes().size());
  file.put_bytes(kMagic, sizeof(kMagic));
  file.put(kMapFileVersion);
  file.put(std::uint64_t(payload.bytes().size()));
  file.put(fnv1a64(payload.bytes()));
  file.bytes() += payload.bytes();
  return std::move(file.bytes());
}

void save_map(const std::string& path, const Map& map, const MapFileExtras& extras) {
  const std::string bytes = encode_map(map, extras);
  const std::string partial = path + ".partial";
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError("cannot write the map file", partial);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    out.close();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(partial, ignored);
      throw InputError("writing the map file failed (disk full?)", partial);
    }
  }
  std::error_code error;
  std::filesystem::rename(partial, path, error);
  if (error) {
    std::filesystem::remove(partial, error);
    throw InputError("cannot put the map file in place", path);
  }
}

MapFileExtras decode_map(const std::string& bytes, Map& map, const PinholeCamera* expected_camera,
                         const std::string& source) {
  if (bytes.size() < kHeaderBytes) throw InputError("map file truncated (no header)", source);
  if (std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    throw InputError("not a maskslam map file (bad magic)", source);
  }
  Reader header(bytes, sizeof(kMagic), source);
  const auto version = header.get<std::uint32_t>();
  if (version != kMapFileVersion) {
    throw InputError("map file version " + std::to_string(version) + ", this build reads version " +
                         std::to_string(kMapFileVersion),
                     source);
  }
  const auto payload_bytes = header.get<std::uint64_t>();
  const auto checksum = header.get<std::uint64_t>();
  if (payload_bytes != bytes.size() - kHeaderBytes) {
    throw InputError("map file truncated or padded: the header promises " + std::to_string(payload_bytes) +
                         " bytes, " + std::to_string(bytes.size() - kHeaderBytes) + " follow",
                     source);
  }
  if (fnv1a64(std::string_view(bytes).substr(kHeaderBytes)) != checksum) {
    throw InputError("map file corrupt: checksum mismatch", source);
  }

  Reader in(bytes, kHeaderBytes, source);
  MapFileExtras extras;
  extras.camera = get_camera(in);
  if (expected_camera != nullptr && extras.camera != *expected_camera) {
    in.fail("was made with another camera (" + describe(extras.camera) + ", this run " + describe(*expected_camera) +
            ")");
  }
  const double scale_factor = in.finite();
  const auto n_levels = in.get<std::int32_t>();
  if (scale_factor != map.scale_factor() || n_levels != map.n_levels()) {
    in.fail("was made with another scale pyramid (" + std::to_string(n_levels) + " levels, factor " +
            std::to_string(scale_factor) + "; this run " + std::to_string(map.n_levels()) + ", " +
            std::to_string(map.scale_factor()) + ")");
  }
  const auto fingerprint = in.get<std::uint64_t>();
  const std::uint64_t ours = map.vocabulary() != nullptr ? map.vocabulary()->fingerprint() : 0;
  if (fingerprint != ours) in.fail("was indexed with another vocabulary than this run's");
  const auto next_keyframe = in.get<KeyFrameId>();
  const auto next_point = in.get<MapPointId>();

  std::vector<KeyFrame> keyframes(in.count(kKeyframeBytes, "keyframes"));
  for (KeyFrame& keyframe : keyframes) keyframe = get_keyframe(in);
  std::vector<MapPoint> points(in.count(kPointBytes, "points"));
  for (MapPoint& point : points) point = get_point(in);
  const std::size_t edges = in.count(kObservationBytes, "loop edges");
  for (std::size_t k = 0; k < edges; ++k) {
    const auto current = in.get<KeyFrameId>();
    extras.loop_edges.emplace_back(current, in.get<KeyFrameId>());
  }
  if (!in.at_end()) in.fail("has bytes after the loop edges");
  for (const auto& [current, loop] : extras.loop_edges) {
    if (current >= next_keyframe || loop >= next_keyframe) in.fail("inconsistent: a loop edge names an unknown keyframe");
  }
  map.restore(std::move(keyframes), std::move(points), next_keyframe, next_point, source);
  return extras;
}

MapFileExtras load_map(const std::string& path, Map& map, const PinholeCamera* expected_camera) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot open the map file", path);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError("cannot read the map file", path);
  return decode_map(bytes, map, expected_camera, path);
}

}  // namespace maskslam
