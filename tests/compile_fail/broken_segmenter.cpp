// Must NOT compile: the segmenter's segment() returns the wrong type. The ctest entry expects the
// static_assert message of concepts/segmenter.hpp, one readable line, instead of a template backtrace.
#include "maskslam/backend/ceres_backend.hpp"
#include "maskslam/reject/mask_rejector.hpp"
#include "maskslam/slam/system.hpp"

struct BrokenSegmenter {
  int segment(const maskslam::SegmentationInput&) { return 0; }
};

// Completing the type instantiates the class and with it the concept checks.
int main() { return sizeof(maskslam::System<BrokenSegmenter, maskslam::MaskRejector, maskslam::CeresBackend>) > 0 ? 0 : 1; }
