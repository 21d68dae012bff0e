#pragma once

/// The command line shared by maskslam-slam (apps/maskslam_slam.cpp) and the domain programs endoscope-slam,
/// driving-slam and underwater-slam (apps/endoscope_slam.cpp, driving_slam.cpp, underwater_slam.cpp):
///
///   APP --dataset tum:DIR|kitti:DIR|euroc:DIR|folder:DIR|video:FILE [--settings camera.yaml]
///       [--preset endoscope|driving|underwater|generic]
///       [--segmenter none|gt|endoscope|motion|underwater|ternausnet|icnet|fcn8s] [--model FILE]
///       [--segmentation-size WxH] [--rejector none|mask|epipolar|mask+epipolar]
///       [--backend ceres|none] [--no-loop-closing] [--deterministic] [--max-frames N] [--strict] [--quiet]
///       --out OUTDIR
///
/// The preset (presets.hpp) gives the segmenter, rejector, backend and SystemOptions; --segmenter,
/// --rejector and --backend override its choices, and the camera settings file its config
/// (apply_settings). ternausnet, icnet and fcn8s run the domain networks through OnnxSegmenter
/// (segment/network_presets.hpp), from models/ unless --model names another file, at their manifest's input size
/// unless --segmentation-size gives another. The names map onto
/// policies through app/policy_registry.hpp. Outputs in OUTDIR:
/// trajectory.txt and keyframes.txt (TUM, T_world_camera), map.ply, report.json, frames.csv (one row per frame:
/// exact timestamp, state, tracked points, whether it made a keyframe or waited for a busy mapper to make one,
/// timings, the FAST corners the mask removed, the median depth and the motion over it, why it was not
/// tracked) and trajectory.png (top view against ground truth when the dataset has it). docs/slam.md, "What
/// a run reports", says what the shares, warnings and drift check in report.json mean.

#include <string>

namespace maskslam {

/// What a program is called and which preset (presets.hpp, find_preset) it runs unless --preset names another.
struct SlamAppDefaults {
  std::string program;
  std::string preset = "generic";
};

/// Runs the program; returns the process exit code: 0 ok, 1 bad input or an error during the run, 2 bad
/// arguments, 3 the run tracked fewer than 10 % of its frames (none, say), so that a script does not take a
/// failed run for a result, 128 + N stopped by signal N (SIGINT, SIGTERM). Once the run has started its
/// outputs are written whatever ends it (docs/slam.md, "What a run reports"). Warnings (implausible
/// intrinsics, skipped frames, an ATE over too few frames, drift) go to stderr and report.json's "warnings".
int run_slam_app(const SlamAppDefaults& defaults, int argc, char** argv);

}  // namespace maskslam
