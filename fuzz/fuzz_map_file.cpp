// libFuzzer target for the map-file decoder. The input is a map file's payload: the header (magic,
// version, size, checksum) is put in front of it so that the fuzzer reaches the parser rather than the
// checksum. The decoder may load a map or throw InputError; any other exception, crash or sanitizer report
// is a bug. Built as fuzz_text_parsers is (see its header), then:
//   build-fuzz/bin/fuzz_map_file -max_total_time=60

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "maskslam/error.hpp"
#include "maskslam/io/checksum.hpp"
#include "maskslam/slam/map.hpp"
#include "maskslam/slam/map_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string payload(reinterpret_cast<const char*>(data), size);
  std::string file = "MSLMMAP";
  file.push_back('\0');
  const std::uint32_t version = maskslam::kMapFileVersion;
  const std::uint64_t bytes = payload.size();
  const std::uint64_t checksum = maskslam::fnv1a64(payload);
  file.append(reinterpret_cast<const char*>(&version), sizeof version);
  file.append(reinterpret_cast<const char*>(&bytes), sizeof bytes);
  file.append(reinterpret_cast<const char*>(&checksum), sizeof checksum);
  file += payload;
  maskslam::Map map;  // no vocabulary: its fingerprint is 0, which a payload can state
  try {
    maskslam::decode_map(file, map, nullptr, "fuzz");
  } catch (const maskslam::InputError&) {
  }
  return 0;
}
