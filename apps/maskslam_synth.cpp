// maskslam-synth: renders a synthetic sequence with exact ground truth in TUM RGB-D layout.

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "maskslam/error.hpp"
#include "maskslam/io/command_line.hpp"
#include "maskslam/sim/tum_writer.hpp"
#include "maskslam/sim/world.hpp"

namespace {

constexpr const char* kUsage =
    "usage: maskslam-synth --world endoscope|driving|underwater --frames N --seed S --out DIR\n"
    "                      [--width W --height H --fps F] [--dynamic-fraction X | --static]\n"
    "                      [--path open|loop] [--objects N] [--object-speed X] [--object-size X]\n"
    "                      [--camera-speed X] [--camera-offset X,Y,Z] [--camera-pitch DEG]\n"
    "                      [--look clean|real] [--noise SIGMA] [--no-overlay] [--no-vignetting]\n"
    "                      [--motion-blur | --no-motion-blur] [--exposure X] [--gain A] [--white-balance A]\n"
    "                      [--gain-period S] [--defocus R] [--focus D] [--distortion K1,K2,P1,P2[,K3]]\n"
    "                      [--jpeg Q] [--image-circle X] [--haze D] [--wet S] [--turbidity X] [--caustics S]\n"
    "                      [--marine-snow N] [--cloud-shadows S] [--photos PATH[,PATH...]]\n"
    "                      [--photo-strength S] [--photo-replace] [--preview FRAME PNG]\n"
    "Same arguments give byte-identical output. --static: the same camera path without moving objects.\n"
    "--dynamic-fraction X: target share of the image on moving objects (default 0.3); negative: none.\n"
    "--camera-speed X in [0, 1] of the path's pace (0: still); --camera-offset: metres in the camera's axes\n"
    "  (x right, y down, z forward), each within 10; --camera-pitch DEG in [-90, 90], positive looks down.\n"
    "--look: clean (default) renders without camera effects; real sets the world's preset of noise, motion\n"
    "  blur, defocus, gain drift, lens distortion and JPEG, and of its scene effects (docs/worlds.md); the\n"
    "  flags below override it.\n"
    "--motion-blur: average five instants over the exposure (X of the frame interval, default 0.5).\n"
    "--gain A, --white-balance A: auto-exposure and per-channel drift amplitudes; --gain-period S seconds.\n"
    "--defocus R: disc blur of R pixels (at infinity with --focus D metres); --jpeg Q: quality 1..100, 0 none.\n"
    "--distortion: OpenCV's k1,k2,p1,p2[,k3], written to camera.yaml; ground truth resampled alike.\n"
    "--image-circle X: black beyond X of half the diagonal (masked); --haze D: smoke of density D per metre.\n"
    "--wet S: endoscope glints; --turbidity X: underwater attenuation times X; --caustics S: underwater\n"
    "  sunlight; --marine-snow N: flakes (masked); --cloud-shadows S: driving. 0 (turbidity 1) is none.\n"
    "--photos: real photographs (files, or folders of them) laid over the textures, chosen per surface from\n"
    "  the seed; --photo-strength S in [0, 1] (default 1); they lend their detail to the world's colours, or\n"
    "  with --photo-replace replace the textures, colours and all.\n"
    "--preview FRAME PNG: only write image | mask overlay | depth of one frame to PNG (no --out needed).\n";

std::vector<double> parse_numbers(const std::string& flag, const std::string& value) {
  std::vector<double> numbers;
  std::stringstream list(value);
  for (std::string item; std::getline(list, item, ',');) numbers.push_back(maskslam::parse_number(flag, item));
  return numbers;
}

// The five coefficients of --distortion, comma-separated (k3 optional).
maskslam::LensDistortion parse_distortion(const std::string& flag, const std::string& value) {
  std::vector<double> numbers = parse_numbers(flag, value);
  if (numbers.size() != 4 && numbers.size() != 5) throw maskslam::UsageError(flag + ": '" + value + "' is not K1,K2,P1,P2[,K3]");
  numbers.resize(5, 0.0);
  return {numbers[0], numbers[1], numbers[2], numbers[3], numbers[4]};
}

// The look's preset goes under every other flag, whatever their order, so it is found first.
maskslam::WorldOptions look_options(int argc, char** argv) {
  std::string world;
  maskslam::Look look = maskslam::Look::Clean;
  for (int i = 1; i + 1 < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--world") world = argv[i + 1];
    if (flag != "--look") continue;
    const std::string value = argv[i + 1];
    if (value == "real") look = maskslam::Look::Real;
    else if (value != "clean") throw maskslam::UsageError("--look: '" + value + "' is neither clean nor real");
  }
  if (look == maskslam::Look::Clean || world.empty()) return {};
  return maskslam::with_look({}, world, look);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    maskslam::WorldOptions options = look_options(argc, argv);
    std::string world_name;
    std::string out;
    bool seed_given = false;
    bool frames_given = false;
    int preview_frame = -1;
    std::string preview_path;
    for (int i = 1; i < argc; ++i) {
      const std::string flag = argv[i];
      if (flag == "--help" || flag == "-h") {
        std::cout << kUsage;
        return 0;
      }
      if (flag == "--static") {
        options.moving_objects = false;
        continue;
      }
      if (flag == "--no-overlay") {
        options.overlay_text = false;
        continue;
      }
      if (flag == "--no-vignetting") {
        options.vignetting = false;
        continue;
      }
      if (flag == "--photo-replace") {
        options.photo_replace = true;
        continue;
      }
      if (flag == "--motion-blur" || flag == "--no-motion-blur") {
        options.motion_blur = flag == "--motion-blur";
        continue;
      }
      if (flag == "--preview") {
        if (i + 2 >= argc) throw maskslam::UsageError("--preview needs a frame index and a PNG path");
        preview_frame = maskslam::parse_integer(flag, argv[++i]);
        preview_path = argv[++i];
        continue;
      }
      if (i + 1 >= argc) throw maskslam::UsageError(flag + " needs a value (or is unknown)");
      const std::string value = argv[++i];
      if (flag == "--world") world_name = value;
      else if (flag == "--look") continue;  // read by look_options
      else if (flag == "--out") out = value;
      else if (flag == "--frames") options.frames = maskslam::parse_integer(flag, value), frames_given = true;
      else if (flag == "--seed") {
        const double seed = maskslam::parse_number(flag, value);
        if (seed < 0 || seed != static_cast<double>(static_cast<std::uint64_t>(seed)))
          throw maskslam::InputError("--seed: '" + value + "' is not a non-negative integer");
        options.seed = static_cast<std::uint64_t>(seed);
        seed_given = true;
      } else if (flag == "--width") options.width = maskslam::parse_integer(flag, value);
      else if (flag == "--height") options.height = maskslam::parse_integer(flag, value);
      else if (flag == "--fps") options.fps = maskslam::parse_number(flag, value);
      else if (flag == "--dynamic-fraction") options.dynamic_fraction = maskslam::parse_number(flag, value);
      else if (flag == "--objects") options.object_count = maskslam::parse_integer(flag, value);
      else if (flag == "--object-speed") options.object_speed = maskslam::parse_number(flag, value);
      else if (flag == "--object-size") options.object_size = maskslam::parse_number(flag, value);
      else if (flag == "--camera-speed") options.camera_speed = maskslam::parse_number(flag, value);
      else if (flag == "--camera-pitch") options.camera_pitch = maskslam::parse_number(flag, value);
      else if (flag == "--camera-offset") {
        const std::vector<double> xyz = parse_numbers(flag, value);
        if (xyz.size() != 3) throw maskslam::UsageError(flag + ": '" + value + "' is not X,Y,Z");
        options.camera_offset = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
      }
      else if (flag == "--noise") options.noise_sigma = maskslam::parse_number(flag, value);
      else if (flag == "--exposure") options.exposure = maskslam::parse_number(flag, value);
      else if (flag == "--gain") options.gain_amplitude = maskslam::parse_number(flag, value);
      else if (flag == "--white-balance") options.white_balance_amplitude = maskslam::parse_number(flag, value);
      else if (flag == "--gain-period") options.gain_period = maskslam::parse_number(flag, value);
      else if (flag == "--defocus") options.defocus_radius = maskslam::parse_number(flag, value);
      else if (flag == "--focus") options.focus_distance = maskslam::parse_number(flag, value);
      else if (flag == "--distortion") options.distortion = parse_distortion(flag, value);
      else if (flag == "--jpeg") options.jpeg_quality = maskslam::parse_integer(flag, value);
      else if (flag == "--image-circle") options.image_circle = maskslam::parse_number(flag, value);
      else if (flag == "--haze") options.haze_density = maskslam::parse_number(flag, value);
      else if (flag == "--wet") options.wet_specular = maskslam::parse_number(flag, value);
      else if (flag == "--turbidity") options.water_turbidity = maskslam::parse_number(flag, value);
      else if (flag == "--caustics") options.caustics = maskslam::parse_number(flag, value);
      else if (flag == "--marine-snow") options.marine_snow = maskslam::parse_integer(flag, value);
      else if (flag == "--cloud-shadows") options.cloud_shadows = maskslam::parse_number(flag, value);
      else if (flag == "--photo-strength") options.photo_strength = maskslam::parse_number(flag, value);
      else if (flag == "--photos") {
        for (std::string& path : maskslam::split_list(value)) options.photo_textures.push_back(std::move(path));
      }
      else if (flag == "--path") {
        if (value == "open") options.path = maskslam::CameraPath::Open;
        else if (value == "loop") options.path = maskslam::CameraPath::Loop;
        else throw maskslam::UsageError("--path: '" + value + "' is neither open nor loop");
      } else {
        throw maskslam::UsageError("unknown option " + flag);
      }
    }
    if (world_name.empty() || (out.empty() && preview_path.empty()) || !seed_given || !frames_given) {
      std::cerr << kUsage;
      return 2;
    }
    const maskslam::World world = maskslam::make_world(world_name, options);
    if (!preview_path.empty()) {
      const maskslam::RenderedFrame frame = world.render(preview_frame);
      if (!cv::imwrite(preview_path, maskslam::preview_image(frame))) throw maskslam::InputError("cannot write", preview_path);
      std::cout << world.name() << " frame " << preview_frame << ": dynamic fraction " << frame.dynamic_fraction
                << ", mask fraction " << frame.mask_fraction << "\n";
      return 0;
    }
    const auto start = std::chrono::steady_clock::now();
    double fraction_sum = 0.0;
    double fraction_min = 1.0;
    double fraction_max = 0.0;
    maskslam::write_tum_sequence(world, out, [&](const maskslam::RenderedFrame& frame) {
      fraction_sum += frame.dynamic_fraction;
      fraction_min = std::min(fraction_min, frame.dynamic_fraction);
      fraction_max = std::max(fraction_max, frame.dynamic_fraction);
      if ((frame.index + 1) % 50 == 0) std::cerr << "frame " << frame.index + 1 << " / " << world.frame_count() << "\n";
    });
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cout << world.name() << ": " << world.frame_count() << " frames " << options.width << "x" << options.height
              << " written to " << out << " in " << seconds << " s; dynamic fraction mean "
              << fraction_sum / world.frame_count() << " min " << fraction_min << " max " << fraction_max << "\n";
    return 0;
  } catch (const maskslam::UsageError& e) {
    std::cerr << "maskslam-synth: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "maskslam-synth: " << e.what() << "\n";
    return 1;
  }
}
