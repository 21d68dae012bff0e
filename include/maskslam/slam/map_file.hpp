#pragma once

/// Maps that outlive a run: a versioned binary file holding the keyframes (poses, keypoints, descriptors,
/// map-point links, covisibility and spanning-tree parents), the map points (positions, descriptors,
/// observations, viewing ranges), the loop edges, the camera, the extractor's scale pyramid and the
/// fingerprint of the vocabulary the keyframes were indexed with. Bags of words are not stored: they are
/// recomputed from the descriptors with that vocabulary, which gives the same bags.
///
/// Layout (little-endian): 8 bytes "MSLMMAP\0", u32 version, u64 payload size, u64 FNV-1a of the payload,
/// then the payload. Every count read is checked against the bytes that are left before anything is
/// allocated, so a corrupt file is refused rather than asking for gigabytes.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "maskslam/geometry/camera.hpp"
#include "maskslam/slam/ids.hpp"
#include "maskslam/slam/map.hpp"

namespace maskslam {

inline constexpr std::uint32_t kMapFileVersion = 1;

/// How a System uses a loaded map: tracking only against it as it is, or mapping on from it.
enum class LoadedMapUse { Localisation, Continuation };

/// What a map file holds besides the map.
struct MapFileExtras {
  PinholeCamera camera;
  /// (current, loop) keyframes of each loop closed, for the essential graph of later loops.
  std::vector<std::pair<KeyFrameId, KeyFrameId>> loop_edges;
};

/// The file's bytes. Hold map.mutex() while another thread may change the map.
std::string encode_map(const Map& map, const MapFileExtras& extras);
/// Writes encode_map's bytes to `path` atomically (PATH.partial, then renamed), so that a crash never
/// leaves half a map under the final name. InputError naming the path when it cannot be written.
void save_map(const std::string& path, const Map& map, const MapFileExtras& extras);

/// Reads bytes written by encode_map into `map`, which must be empty and built with the same scale
/// pyramid and vocabulary the file was made with. The camera must be the file's (same size and
/// intrinsics) unless `expected_camera` is null. InputError naming `source` and the problem (truncated,
/// bad magic, unknown version, checksum mismatch, another vocabulary, pyramid or camera, dangling ids);
/// the map is left empty then.
MapFileExtras decode_map(const std::string& bytes, Map& map, const PinholeCamera* expected_camera,
                         const std::string& source);
/// decode_map of the file at `path`.
MapFileExtras load_map(const std::string& path, Map& map, const PinholeCamera* expected_camera);

}  // namespace maskslam
