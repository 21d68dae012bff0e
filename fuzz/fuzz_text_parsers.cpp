// libFuzzer target for every text parser of maskslam/io. The first input byte picks the format, the rest
// is the file content. A parser may succeed or throw InputError; any other exception, crash or sanitizer
// report is a bug.
//
//   CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DMASKSLAM_BUILD_FUZZERS=ON -DMASKSLAM_BUILD_TESTS=OFF \
//     -DMASKSLAM_BUILD_APPS=OFF -DMASKSLAM_BUILD_BENCH=OFF -DCMAKE_CXX_FLAGS=-fsanitize=fuzzer-no-link
//   cmake --build build-fuzz --target fuzz_text_parsers && build-fuzz/bin/fuzz_text_parsers -max_total_time=60

#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "maskslam/error.hpp"
#include "maskslam/io/euroc.hpp"
#include "maskslam/io/settings_yaml.hpp"
#include "maskslam/io/trajectory_io.hpp"
#include "maskslam/io/tum.hpp"

namespace {

void parse(std::uint8_t format, const std::string& text) {
  std::istringstream in(text);
  switch (format % 9) {
    case 0: maskslam::read_tum_trajectory(in, "fuzz"); break;
    case 1: maskslam::read_kitti_trajectory(in, "fuzz"); break;
    case 2: maskslam::read_kitti_trajectory(in, "fuzz", {0.0, 0.1, 0.2}); break;
    case 3: maskslam::read_timestamps(in, "fuzz"); break;
    case 4: maskslam::read_tum_file_list(in, "fuzz"); break;
    case 5: maskslam::read_euroc_image_list(in, "fuzz"); break;
    case 6: maskslam::read_euroc_groundtruth(in, "fuzz"); break;
    case 7: maskslam::read_euroc_extrinsic(text, "fuzz"); break;
    default: maskslam::read_settings_from_string(text, "fuzz"); break;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  try {
    parse(data[0], std::string(reinterpret_cast<const char*>(data) + 1, size - 1));
  } catch (const maskslam::InputError&) {
  }
  return 0;
}
