#include "maskslam/presets.hpp"

namespace maskslam {

template class System<EndoscopeSegmenter, MaskRejector, CeresBackend>;
template class System<MotionSegmenter, MaskRejector, CeresBackend>;
template class System<UnderwaterSegmenter, MaskRejector, CeresBackend>;
template class System<GroundTruthMasks, MaskRejector, CeresBackend>;
template class System<NoSegmenter, NoRejector, CeresBackend>;

}  // namespace maskslam
