// Seeded mutation testing of every text parser: each valid sample is corrupted thousands of ways
// (truncation, swapped fields, NaN/inf, huge numbers, binary garbage, empty lines, CRLF) and the parser
// must either succeed with output that honours its contract or throw InputError. Anything else (another
// exception type, a crash, a sanitizer report) fails.

#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>

#include "maskslam/error.hpp"
#include "maskslam/io/euroc.hpp"
#include "maskslam/io/settings_yaml.hpp"
#include "maskslam/io/trajectory_io.hpp"
#include "maskslam/io/tum.hpp"

using namespace maskslam;

namespace {

constexpr int kVariantsPerFormat = 3000;

const char* const kNastyTokens[] = {"nan", "-nan", "inf", "-inf", "infinity", "1e999", "-1e999", "1e308",
                                    "1.7976931348623157e308", "4.9e-324", "1e-400", "-0", "+", "-", ".", "e5",
                                    "0x1p3", "99999999999999999999", "-9223372036854775809", "1,5", "", "#",
                                    "\"", "[", "{", ":", "&a", "*a", "!!binary", "%YAML", "---", "..."};

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& line : lines) text += line + '\n';
  return text;
}

// Token boundaries: runs of characters that are not blanks, commas or line breaks.
std::vector<std::pair<std::size_t, std::size_t>> tokens(const std::string& text) {
  std::vector<std::pair<std::size_t, std::size_t>> spans;
  std::size_t i = 0;
  const auto separator = [](char c) { return c == ' ' || c == '\t' || c == ',' || c == '\n' || c == '\r'; };
  while (i < text.size()) {
    while (i < text.size() && separator(text[i])) ++i;
    const std::size_t start = i;
    while (i < text.size() && !separator(text[i])) ++i;
    if (i > start) spans.emplace_back(start, i - start);
  }
  return spans;
}

void mutate_once(std::string& text, std::mt19937& rng) {
  const auto pick = [&](std::size_t n) { return std::uniform_int_distribution<std::size_t>(0, n - 1)(rng); };
  const auto position = [&] { return text.empty() ? 0 : pick(text.size() + 1); };
  switch (pick(12)) {
    case 0:  // truncation
      text.resize(position());
      break;
    case 1: {  // delete a range
      const std::size_t at = position();
      text.erase(at, pick(16) + 1);
      break;
    }
    case 2: {  // binary garbage
      std::string garbage(pick(12) + 1, '\0');
      for (char& c : garbage) c = static_cast<char>(pick(256));
      text.insert(position(), garbage);
      break;
    }
    case 3:
    case 4: {  // a field replaced by a hostile token
      const auto spans = tokens(text);
      if (spans.empty()) break;
      const auto [start, length] = spans[pick(spans.size())];
      text.replace(start, length, kNastyTokens[pick(std::size(kNastyTokens))]);
      break;
    }
    case 5: {  // two fields swapped
      const auto spans = tokens(text);
      if (spans.size() < 2) break;
      auto a = spans[pick(spans.size())];
      auto b = spans[pick(spans.size())];
      if (a.first == b.first) break;
      if (a.first > b.first) std::swap(a, b);
      const std::string first = text.substr(a.first, a.second);
      const std::string second = text.substr(b.first, b.second);
      text.replace(b.first, b.second, first);
      text.replace(a.first, a.second, second);
      break;
    }
    case 6: {  // lines duplicated, dropped or swapped
      auto lines = split_lines(text);
      if (lines.empty()) break;
      const std::size_t i = pick(lines.size());
      const std::size_t j = pick(lines.size());
      switch (pick(3)) {
        case 0: lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(i), lines[j]); break;
        case 1: lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(i)); break;
        default: std::swap(lines[i], lines[j]); break;
      }
      text = join_lines(lines);
      break;
    }
    case 7: {  // empty and blank lines
      auto lines = split_lines(text);
      lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(pick(lines.size() + 1)), pick(2) ? "" : " \t ");
      text = join_lines(lines);
      break;
    }
    case 8: {  // CRLF, or a lone CR
      std::string converted;
      const bool lone = pick(2) == 0;
      for (char c : text) {
        if (c == '\n') converted += lone ? "\r" : "\r\n";
        else converted += c;
      }
      text = converted;
      break;
    }
    case 9:  // one bit flipped
      if (!text.empty()) text[pick(text.size())] ^= static_cast<char>(1 << pick(8));
      break;
    case 10: {  // a huge number
      std::string huge(pick(400) + 2, '0');
      huge.front() = '1';
      text.insert(position(), huge);
      break;
    }
    default: {  // a digit changed, which breaks monotonicity and unit norms
      std::vector<std::size_t> digits;
      for (std::size_t i = 0; i < text.size(); ++i) {
        if (text[i] >= '0' && text[i] <= '9') digits.push_back(i);
      }
      if (!digits.empty()) text[digits[pick(digits.size())]] = static_cast<char>('0' + pick(10));
      break;
    }
  }
}

void require_valid(const Trajectory& trajectory) {
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    REQUIRE(std::isfinite(trajectory[i].timestamp));
    if (i > 0) REQUIRE(trajectory[i].timestamp > trajectory[i - 1].timestamp);
    REQUIRE(trajectory[i].T_world_camera.translation().allFinite());
    REQUIRE(std::abs(trajectory[i].T_world_camera.quaternion().norm() - 1.0) < 1e-12);
  }
}

void require_valid(const std::vector<TimedFile>& files) {
  for (std::size_t i = 0; i < files.size(); ++i) {
    REQUIRE(std::isfinite(files[i].timestamp));
    if (i > 0) REQUIRE(files[i].timestamp > files[i - 1].timestamp);
    REQUIRE(!files[i].path.empty());
  }
}

// Runs `parse` on kVariantsPerFormat corruptions of `sample`; returns how many parsed successfully.
int fuzz_format(const std::string& sample, unsigned seed, const std::function<void(const std::string&)>& parse) {
  std::mt19937 rng(seed);
  int successes = 0;
  for (int variant = 0; variant < kVariantsPerFormat; ++variant) {
    std::string text = sample;
    const int mutations = std::uniform_int_distribution<int>(1, 4)(rng);
    for (int m = 0; m < mutations; ++m) mutate_once(text, rng);
    try {
      parse(text);
      ++successes;
    } catch (const InputError&) {
    } catch (const std::exception& e) {
      FAIL("variant " << variant << " threw " << e.what() << " instead of InputError");
    }
  }
  return successes;
}

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

TEST_CASE("Mutation: TUM and KITTI trajectories, timestamps", "[io][mutation]") {
  const std::string tum =
      "# timestamp tx ty tz qx qy qz qw\n1305031102.175304 1.3405 0.6266 1.6575 0.6574 0.6126 -0.2949 -0.3248\n"
      "1305031102.211214 1.3303 0.6256 1.6464 0.6579 0.6161 -0.2932 -0.3189\n"
      "1305031102.275326 1.3160 0.6254 1.6302 0.6609 0.6199 -0.2893 -0.3086\n";
  const int tum_ok = fuzz_format(tum, 1, [](const std::string& text) {
    std::istringstream in(text);
    require_valid(read_tum_trajectory(in, "tum.txt"));
  });
  const std::string kitti =
      "1.000000e+00 9.043680e-12 2.326809e-11 5.551115e-17 9.043683e-12 1.000000e+00 2.392370e-10 3.330669e-16 "
      "2.326810e-11 2.392370e-10 9.999999e-01 -4.440892e-16\n"
      "9.999978e-01 5.272628e-04 -2.066935e-03 -4.690294e-02 -5.296506e-04 9.999992e-01 -1.154865e-03 "
      "-2.839928e-02 2.066324e-03 1.155958e-03 9.999971e-01 8.586941e-01\n";
  const int kitti_ok = fuzz_format(kitti, 2, [](const std::string& text) {
    std::istringstream in(text);
    require_valid(read_kitti_trajectory(in, "00.txt"));
    std::istringstream again(text);
    require_valid(read_kitti_trajectory(again, "00.txt", {0.0, 0.1036224}));
  });
  const int times_ok = fuzz_format("0.000000e+00\n1.036224e-01\n2.072448e-01\n3.108673e-01\n", 3, [](const std::string& text) {
    std::istringstream in(text);
    const auto times = read_timestamps(in, "times.txt");
    for (std::size_t i = 1; i < times.size(); ++i) REQUIRE(times[i] > times[i - 1]);
  });
  // Both outcomes must occur, or the mutations are not reaching the parser's decisions.
  CHECK(tum_ok > 0);
  CHECK(tum_ok < kVariantsPerFormat);
  CHECK(kitti_ok > 0);
  CHECK(kitti_ok < kVariantsPerFormat);
  CHECK(times_ok > 0);
  CHECK(times_ok < kVariantsPerFormat);
}

TEST_CASE("Mutation: TUM file lists and EuRoC csv files", "[io][mutation]") {
  const int list_ok = fuzz_format(
      "# color images\n# timestamp filename\n1305031102.175304 rgb/1305031102.175304.png\n"
      "1305031102.211214 rgb/1305031102.211214.png\n1305031102.243211 rgb/1305031102.243211.png\n",
      4, [](const std::string& text) {
        std::istringstream in(text);
        require_valid(read_tum_file_list(in, "rgb.txt"));
      });
  const int images_ok = fuzz_format(
      "#timestamp [ns],filename\n1403636579763555584,1403636579763555584.png\n"
      "1403636579813555456,1403636579813555456.png\n1403636579863555584,1403636579863555584.png\n",
      5, [](const std::string& text) {
        std::istringstream in(text);
        require_valid(read_euroc_image_list(in, "data.csv"));
      });
  const int truth_ok = fuzz_format(
      "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n"
      "1403636580838555648,4.688319,-1.786938,0.783338,0.534108,-0.153029,-0.827383,-0.082152,-0.027876,0.033207\n"
      "1403636580843555328,4.688177,-1.786770,0.787350,0.534640,-0.152990,-0.826976,-0.082863,-0.029272,0.033992\n",
      6, [](const std::string& text) {
        std::istringstream in(text);
        require_valid(read_euroc_groundtruth(in, "data.csv"));
      });
  CHECK(list_ok > 0);
  CHECK(list_ok < kVariantsPerFormat);
  CHECK(images_ok > 0);
  CHECK(images_ok < kVariantsPerFormat);
  CHECK(truth_ok > 0);
  CHECK(truth_ok < kVariantsPerFormat);
}

TEST_CASE("Mutation: settings YAML and EuRoC sensor.yaml through cv::FileStorage", "[io][mutation]") {
  const std::string settings = file_text(MASKSLAM_SOURCE_DIR "/tests/data/settings/orbslam3_TUM1.yaml");
  REQUIRE(settings.size() > 1000);
  const int settings_ok = fuzz_format(settings, 7, [](const std::string& text) {
    const CameraSettings s = read_settings_from_string(text, "TUM1.yaml");
    REQUIRE(s.camera.fx > 0);
    REQUIRE(s.camera.fy > 0);
    REQUIRE(std::isfinite(s.camera.cx + s.camera.cy + s.camera.k1 + s.camera.k2 + s.camera.p1 + s.camera.p2 + s.camera.k3));
    REQUIRE(s.fps > 0);
    REQUIRE(s.orb.scale_factor.value_or(2) > 1);
    REQUIRE(s.orb.n_levels.value_or(1) >= 1);
  });
  const int sensor_ok = fuzz_format(
      "sensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n"
      "  data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,\n"
      "         0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,\n"
      "        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,\n"
      "         0.0, 0.0, 0.0, 1.0]\nrate_hz: 20\n",
      8, [](const std::string& text) {
        const SE3d T = read_euroc_extrinsic(text, "sensor.yaml");
        REQUIRE(T.translation().allFinite());
      });
  CHECK(settings_ok > 0);
  CHECK(settings_ok < kVariantsPerFormat);
  CHECK(sensor_ok > 0);
  CHECK(sensor_ok < kVariantsPerFormat);
}
