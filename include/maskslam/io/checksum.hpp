#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace maskslam {

/// 64-bit FNV-1a of the bytes: a file's integrity check and a fingerprint of what a file was made with
/// (not a defence against deliberate tampering). Continue a running hash by passing it as `hash`.
inline std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t hash = 0xcbf29ce484222325ull) {
  for (const char c : bytes) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 0x100000001b3ull;
  }
  return hash;
}

}  // namespace maskslam
