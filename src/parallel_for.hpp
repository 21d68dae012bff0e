#pragma once

// cv::parallel_for_ for the library's own loop bodies. Internal to src/.

#include <opencv2/core/utility.hpp>

#if defined(MASKSLAM_TSAN_ANNOTATE)
#include <sanitizer/tsan_interface.h>
#endif

namespace maskslam::detail {

#if defined(MASKSLAM_TSAN_ANNOTATE)
/// A body that declares OpenCV's hand-off to ThreadSanitizer: the pool (TBB) is not instrumented, so its
/// synchronisation is invisible. The object's own address stands for "started", the next byte for "finished",
/// so that nothing is read before the acquire, and one body finishing orders nothing before another.
template <class Body>
class AnnotatedBody final : public cv::ParallelLoopBody {
 public:
  explicit AnnotatedBody(const Body& body) : body_(body) {}
  void operator()(const cv::Range& part) const override {
    __tsan_acquire(started());
    body_(part);
    __tsan_release(finished());
  }
  void* started() const { return const_cast<AnnotatedBody*>(this); }
  void* finished() const { return reinterpret_cast<char*>(started()) + 1; }

 private:
  const Body& body_;
};
#endif

/// cv::parallel_for_(range, body); under ThreadSanitizer the caller's writes happen before every body and
/// every body before the call returns, while a race between two bodies is still reported.
template <class Body>
void parallel_for(const cv::Range& range, const Body& body) {
#if defined(MASKSLAM_TSAN_ANNOTATE)
  const AnnotatedBody<Body> annotated(body);
  __tsan_release(annotated.started());
  cv::parallel_for_(range, annotated);
  __tsan_acquire(annotated.finished());
#else
  cv::parallel_for_(range, body);
#endif
}

}  // namespace maskslam::detail
