// Reference camera poses for ViSP-images mbt/cube (tools/visp_reference.sh): ViSP's model-based edge tracker,
// started from the package's own initial pose (cube.0.pos), follows the cube's CAD model (cube.cao). The cube
// stands still, so T_cube_camera is the camera's pose in a fixed frame, in metres. Prints one TUM line per frame
// (time = index / fps) and stops before the first frame whose projection error (mean angle between model edges
// and image gradients) exceeds MAX_DEG, where the model visibly slips off the cube; stderr gets every error.
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpQuaternionVector.h>
#include <visp3/io/vpImageIo.h>
#include <visp3/mbt/vpMbGenericTracker.h>

#include <cstdio>
#include <string>

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: visp_reference MBT_DIR FRAMES FPS MAX_DEG\n");
    return 2;
  }
  const std::string dir = argv[1];
  const int frames = std::stoi(argv[2]);
  const double fps = std::stod(argv[3]);
  const double max_deg = std::stod(argv[4]);
  vpMbGenericTracker tracker(1, vpMbGenericTracker::EDGE_TRACKER);
  tracker.loadConfigFile(dir + "/cube.xml");
  tracker.loadModel(dir + "/cube.cao");
  tracker.setDisplayFeatures(false);
  tracker.setProjectionErrorComputation(true);
  vpImage<unsigned char> image;
  char name[64];
  for (int i = 0; i < frames; ++i) {
    std::snprintf(name, sizeof name, "/cube/image%04d.pgm", i);
    vpImageIo::read(image, dir + name);
    if (i == 0) {
      tracker.initFromPose(image, dir + "/cube.0.pos");
    } else {
      tracker.track(image);
    }
    // Frame 0 is the given pose, not a tracked one: its error is not computed.
    const double error = tracker.getProjectionError();
    std::fprintf(stderr, "%d %.4f\n", i, error);
    if (i > 0 && error > max_deg) break;
    vpHomogeneousMatrix cMo;
    tracker.getPose(cMo);
    const vpHomogeneousMatrix oMc = cMo.inverse();
    vpQuaternionVector q;
    oMc.extract(q);
    const vpTranslationVector t = oMc.getTranslationVector();
    std::printf("%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", i / fps, t[0], t[1], t[2], q.x(), q.y(), q.z(), q.w());
  }
  return 0;
}
