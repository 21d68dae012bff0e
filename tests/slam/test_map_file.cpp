#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <string>
#include <system_error>
#include <unistd.h>

#include "../support/small_worlds.hpp"
#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/error.hpp"
#include "maskslam/eval/ate.hpp"
#include "maskslam/io/checksum.hpp"
#include "maskslam/reject/no_rejector.hpp"
#include "maskslam/segment/no_segmenter.hpp"
#include "maskslam/sim/world.hpp"
#include "maskslam/slam/map_file.hpp"
#include "maskslam/slam/system.hpp"

using namespace maskslam;
namespace fs = std::filesystem;

namespace {

using Slam = System<NoSegmenter, NoRejector, CeresBackend>;
constexpr std::size_t kHeader = 28;

// One folder per process, removed when it ends: ctest runs the cases at once, each in its own process, and
// each makes its maps.
struct ScratchFolder {
  fs::path path = fs::temp_directory_path() / ("maskslam_test_map_file_" + std::to_string(::getpid()));
  ~ScratchFolder() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};

fs::path scratch(const std::string& name) {
  static const ScratchFolder folder;
  fs::create_directories(folder.path);
  return folder.path / name;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

// A field overwritten in place. string::replace rather than memcpy into data(): GCC 12 cannot rule out the
// short-string buffer there and reports -Warray-bounds once the tests are built with a precompiled header.
template <typename T>
void put(std::string& bytes, std::size_t at, const T& value) {
  bytes.replace(at, sizeof value, reinterpret_cast<const char*>(&value), sizeof value);
}

// The payload changed and the checksum made to fit, so that the check behind the checksum is reached.
std::string with_checksum(std::string bytes) {
  put(bytes, 20, fnv1a64(std::string_view(bytes).substr(kHeader)));
  return bytes;
}

WorldOptions circuit(int frames) {
  WorldOptions options = test_support::small_world(frames, false);
  options.path = CameraPath::Loop;
  return options;
}

SystemOptions config_for(const World& world) { return test_support::deterministic_config(world, 800); }

struct Run {
  Trajectory trajectory;
  Trajectory ground_truth;
  int tracked = 0;
  std::optional<std::uint64_t> first_tracked;
  std::size_t keyframes = 0;
};

// Tracks frames [first, world end) of the world, into `slam`.
Run drive(Slam& slam, const World& world, int first) {
  Run run;
  for (int k = first; k < world.options().frames; ++k) {
    const RenderedFrame frame = world.render(k);
    run.ground_truth.push_back({world.timestamp(k), frame.T_world_camera});
    run.tracked += slam.track(frame.image, world.timestamp(k)).state == TrackingState::Ok;
  }
  slam.finish();
  run.trajectory = slam.trajectory();
  run.first_tracked = slam.initialization_frame();
  run.keyframes = slam.map().keyframe_count();
  return run;
}

// A saved map of the circuit's first `frames` frames of a 300-frame lap (the whole lap for the accuracy
// tests, a fifth of it for the file checks), made once per test program.
fs::path mapped(int frames) {
  static std::map<int, fs::path> made;
  if (const auto it = made.find(frames); it != made.end()) return it->second;
  WorldOptions options = circuit(300);
  const World world = make_world("endoscope", options);
  Slam slam(world.camera(), config_for(world));
  for (int k = 0; k < frames; ++k) slam.track(world.render(k).image, world.timestamp(k));
  slam.finish();
  const fs::path file = scratch("circuit_" + std::to_string(frames) + ".map");
  slam.save_map(file.string());
  return made[frames] = file;
}

fs::path mapped_lap() { return mapped(300); }
fs::path mapped_stretch() { return mapped(60); }

}  // namespace

TEST_CASE("A saved map loads back equal, and saving it again gives the same bytes", "[map_file]") {
  const World world = make_world("endoscope", circuit(300));
  const std::string saved = read_bytes(mapped_stretch());
  REQUIRE(saved.size() > kHeader);

  Slam slam(world.camera(), config_for(world));
  slam.load_map(mapped_stretch().string(), LoadedMapUse::Continuation);
  const fs::path again = scratch("lap_again.map");
  slam.save_map(again.string());
  CHECK(read_bytes(again) == saved);
  CHECK_FALSE(fs::exists(again.string() + ".partial"));

  // Independently of the encoder: what the map holds after loading is what the run made.
  const Vocabulary vocabulary = Vocabulary::load(default_vocabulary_path());
  Map loaded(config_for(world).extractor.scale_factor, config_for(world).extractor.n_levels, &vocabulary);
  load_map(mapped_stretch().string(), loaded, &world.camera());
  const Map& map = slam.map();
  INFO(map.keyframe_count() << " keyframes, " << map.point_count() << " points");
  REQUIRE(map.keyframe_count() >= 10);
  REQUIRE(map.keyframe_count() == loaded.keyframe_count());
  REQUIRE(map.point_count() == loaded.point_count());
  for (const auto& [id, keyframe] : loaded.keyframes()) {
    const KeyFrame& original = map.keyframe(id);
    CHECK(keyframe.T_camera_world.translation() == original.T_camera_world.translation());
    CHECK(keyframe.map_points == original.map_points);
    CHECK(keyframe.covisibility == original.covisibility);
    CHECK(cv::norm(keyframe.descriptors, original.descriptors, cv::NORM_HAMMING) == 0);
    CHECK(keyframe.bow.words == original.bow.words);
  }
  for (const auto& [id, point] : loaded.points()) {
    CHECK(point.position_world == map.point(id).position_world);
    CHECK(point.observations == map.point(id).observations);
  }
  // Ids go on where the saved run stopped, never reusing one.
  CHECK(loaded.next_keyframe_id() == map.next_keyframe_id());
  CHECK(loaded.next_point_id() == map.next_point_id());
}

TEST_CASE("Localisation in a saved map: a later pass over the circuit, started elsewhere, tracks in the map's frame "
          "and leaves the map as it was",
          "[map_file][accuracy]") {
  // The same circuit sampled at 270 frames a lap instead of 300: other camera positions and other wobble of
  // the view, entered half-way round.
  const World mapping_world = make_world("endoscope", circuit(300));
  const World world = make_world("endoscope", circuit(270));
  const std::string before = read_bytes(mapped_lap());

  Slam localised(mapping_world.camera(), config_for(mapping_world));
  localised.load_map(mapped_lap().string(), LoadedMapUse::Localisation);
  const std::size_t keyframes = localised.map().keyframe_count();
  const std::size_t points = localised.map().point_count();
  constexpr int kStart = 135;
  const Run run = drive(localised, world, kStart);
  const int frames = world.options().frames - kStart;
  const AteResult ate = compute_ate(run.ground_truth, run.trajectory);
  INFO("localised " << run.tracked << " of " << frames << " frames, first at frame " << run.first_tracked.value_or(999)
                    << ", ATE " << ate.error.rmse << " m over " << ate.error.n << ", scale " << ate.scale);
  REQUIRE(run.first_tracked.has_value());
  CHECK(*run.first_tracked <= 5);
  CHECK(run.tracked >= frames * 9 / 10);
  CHECK(localised.map().keyframe_count() == keyframes);
  CHECK(localised.map().point_count() == points);
  // The circuit is about 0.46 m round; the static world's bound is 1 % of it.
  CHECK(ate.error.rmse < 0.0046);
  CHECK(read_bytes(mapped_lap()) == before);

  // The scale of the poses is the map's: the same Sim3 scale as when the map was made.
  Slam original(mapping_world.camera(), config_for(mapping_world));
  const Run made = drive(original, mapping_world, 0);
  const double made_scale = compute_ate(made.ground_truth, made.trajectory).scale;
  CHECK(ate.scale == Approx(made_scale).epsilon(0.05));
}

TEST_CASE("Continuation: a loaded map is extended, its ids go on and its old keyframes stay",
          "[map_file][accuracy]") {
  const World world = make_world("endoscope", circuit(270));
  Slam slam(world.camera(), config_for(world));
  slam.load_map(mapped_lap().string(), LoadedMapUse::Continuation);
  std::set<KeyFrameId> old;
  for (const auto& [id, keyframe] : slam.map().keyframes()) old.insert(id);
  const KeyFrameId next = slam.map().next_keyframe_id();
  const Run run = drive(slam, world, 135);
  INFO(run.tracked << " tracked, " << run.keyframes << " keyframes after, " << old.size() << " before");
  CHECK(run.tracked >= (270 - 135) * 9 / 10);
  CHECK(run.keyframes > old.size());
  CHECK(slam.map().keyframes().rbegin()->first >= next);
}

TEST_CASE("A bad map file is refused with InputError naming it and the problem, and the map stays empty",
          "[map_file]") {
  const World world = make_world("endoscope", circuit(300));
  const std::string good = read_bytes(mapped_stretch());
  const auto refused = [&](const std::string& bytes, const std::string& expected, const PinholeCamera& camera) {
    const fs::path path = scratch("bad.map");
    write_bytes(path, bytes);
    Slam slam(camera, config_for(world));
    INFO("expecting: " << expected);
    CHECK_THROWS_WITH(slam.load_map(path.string(), LoadedMapUse::Localisation),
                      Catch::Contains(expected) && Catch::Contains(path.string()));
    CHECK(slam.map().keyframe_count() == 0);
    CHECK(slam.map().point_count() == 0);
    CHECK(slam.state() == TrackingState::Initializing);
  };
  refused(good.substr(0, 10), "truncated (no header)", world.camera());
  refused(good.substr(0, good.size() / 2), "truncated or padded", world.camera());
  refused(good + "x", "truncated or padded", world.camera());
  refused("NOTAMAP!" + good.substr(8), "bad magic", world.camera());
  std::string version = good;
  version[8] = 2;
  refused(version, "version 2, this build reads version 1", world.camera());
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  refused(flipped, "checksum mismatch", world.camera());
  PinholeCamera other = world.camera();
  other.width = 640;
  refused(good, "another camera", other);
  // The saved payload cut short, with its header and checksum made to fit.
  std::string cut = good.substr(0, good.size() - 100);
  const std::uint64_t size = cut.size() - kHeader;
  put(cut, 12, size);
  refused(with_checksum(cut), "truncated", world.camera());

  SECTION("another vocabulary") {
    const fs::path path = scratch("vocabulary.map");
    write_bytes(path, good);
    std::vector<cv::Mat> images;
    for (int k = 0; k < 4; ++k) {
      cv::Mat descriptors(50, 32, CV_8U);
      cv::randu(descriptors, 0, 256);
      images.push_back(descriptors);
    }
    VocabularyOptions small;
    small.branching = 3;
    small.depth = 2;
    const Vocabulary vocabulary = Vocabulary::train(images, small);
    Map map(1.2, 8, &vocabulary);
    CHECK_THROWS_WITH(load_map(path.string(), map, &world.camera()), Catch::Contains("another vocabulary"));
    CHECK(map.keyframe_count() == 0);
  }
  SECTION("another scale pyramid") {
    SystemOptions config = config_for(world);
    config.extractor.n_levels = 6;
    Slam slam(world.camera(), config);
    CHECK_THROWS_WITH(slam.load_map(mapped_stretch().string(), LoadedMapUse::Localisation),
                      Catch::Contains("another scale pyramid"));
  }
  SECTION("a dangling id") {
    // The first keyframe's first keypoint names a point that is not there. Its map-point field lies past
    // the header (28), camera (80), pyramid (12), vocabulary (8), next ids (8), keyframe count (4), the
    // keyframe's own fields (82) and keypoint count (4), and the keypoint's floats, octave, class id,
    // undistorted pixel and colour (47).
    std::string dangling = good;
    const std::size_t field = kHeader + 80 + 12 + 8 + 8 + 4 + 82 + 4 + 47;
    const std::uint32_t missing = 0xfffffff0u;
    put(dangling, field, missing);
    refused(with_checksum(dangling), "observes point 4294967280, which does not exist", world.camera());
  }
  SECTION("a map is loaded before the first frame only") {
    Slam slam(world.camera(), config_for(world));
    slam.track(world.render(0).image, 0.0);
    CHECK_THROWS_WITH(slam.load_map(mapped_stretch().string(), LoadedMapUse::Localisation),
                      Catch::Contains("before the first frame"));
  }
  Map empty;
  CHECK_THROWS_WITH(load_map(scratch("missing.map").string(), empty, nullptr), Catch::Contains("cannot open"));
}

TEST_CASE("Mutated map files load as a consistent map or throw InputError, nothing else", "[map_file]") {
  // The mutation harness of the text parsers, for the binary format: bytes flipped, runs overwritten,
  // counts enlarged, pieces cut out, each with the checksum made to fit so that the parser is reached.
  const World world = make_world("endoscope", circuit(300));
  const std::string good = read_bytes(mapped_stretch());
  const Vocabulary vocabulary = Vocabulary::load(default_vocabulary_path());
  std::mt19937 rng(5);
  const auto pick = [&](std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); };
  constexpr int kVariants = 300;
  int loaded = 0;
  int refused = 0;
  for (int variant = 0; variant < kVariants; ++variant) {
    std::string bytes = good;
    for (int edit = 1 + int(pick(3)); edit > 0; --edit) {
      const std::size_t at = kHeader + pick(bytes.size() - kHeader);
      switch (pick(4)) {
        case 0: bytes[at] = char(bytes[at] ^ (1 << pick(8))); break;
        case 1: {
          const std::uint32_t huge = std::uint32_t(0xffffffffu >> pick(16));
          if (at + 4 <= bytes.size()) put(bytes, at, huge);
          break;
        }
        case 2: bytes.erase(at, std::min<std::size_t>(1 + pick(64), bytes.size() - at)); break;
        default: bytes.insert(at, std::string(1 + pick(16), char(pick(256)))); break;
      }
    }
    const std::uint64_t size = bytes.size() - kHeader;
    put(bytes, 12, size);
    Map map(1.2, 8, &vocabulary);
    try {
      decode_map(with_checksum(bytes), map, &world.camera(), "mutant");
      ++loaded;
      // What loads honours the map's links both ways.
      for (const auto& [id, point] : map.points()) {
        for (const auto& [keyframe, keypoint] : point.observations) {
          REQUIRE(map.has_keyframe(keyframe));
          REQUIRE(map.keyframe(keyframe).map_points.at(std::size_t(keypoint)) == id);
        }
      }
    } catch (const InputError& error) {
      ++refused;
      CHECK(map.keyframe_count() == 0);
      CHECK(std::string(error.what()).find("mutant") != std::string::npos);
    }
  }
  INFO(loaded << " mutants loaded, " << refused << " refused");
  CHECK(loaded + refused == kVariants);
  CHECK(refused > 0);
}
