// Must NOT compile: the rejector has no keep(). The ctest entry expects the static_assert message of
// concepts/rejector.hpp.
#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/segment/no_segmenter.hpp"
#include "maskslam/slam/system.hpp"

struct BrokenRejector {
  std::vector<bool> drop(const std::vector<cv::KeyPoint>& keypoints) { return std::vector<bool>(keypoints.size()); }
};

// Completing the type instantiates the class and with it the concept checks.
int main() { return sizeof(maskslam::System<maskslam::NoSegmenter, BrokenRejector, maskslam::CeresBackend>) > 0 ? 0 : 1; }
