#pragma once

// The ids of keyframes and map points, apart from the types they name, so that the place-recognition
// database and the map share them without including each other.

#include <cstdint>

namespace maskslam {

using KeyFrameId = std::uint32_t;
using MapPointId = std::uint32_t;
inline constexpr MapPointId kNoMapPoint = 0xffffffffu;

}  // namespace maskslam
