#pragma once

#include <chrono>

namespace maskslam::detail {

/// Wall time since `start`, in milliseconds: what TrackResult and LoopClosure report.
inline double milliseconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace maskslam::detail
