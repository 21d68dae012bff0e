#pragma once

// How many threads the test process has, for checks that a one-thread configuration starts none. Thread
// pools (libgomp's, TBB's) keep their workers after a parallel region, so a region that ran shows in the count.

#include <cstddef>
#include <filesystem>
#include <iterator>
#include <optional>

namespace maskslam::test_support {

/// The entries of /proc/self/task, or nullopt where the system has no such listing (not Linux).
inline std::optional<std::size_t> process_threads() {
  std::error_code error;
  std::filesystem::directory_iterator tasks("/proc/self/task", error);
  if (error) return std::nullopt;
  return static_cast<std::size_t>(std::distance(tasks, std::filesystem::directory_iterator{}));
}

}  // namespace maskslam::test_support
