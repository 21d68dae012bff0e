#include <catch2/catch.hpp>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>

#include "maskslam/error.hpp"
#include "maskslam/io/dataset.hpp"
#include "maskslam/io/euroc.hpp"
#include "maskslam/io/image_folder.hpp"
#include "maskslam/io/kitti.hpp"
#include "maskslam/io/tum.hpp"
#include "maskslam/io/video.hpp"
#include "maskslam/sim/synthetic_sequence.hpp"
#include "maskslam/testing/sequence_conformance.hpp"
#include "test_support.hpp"

using namespace maskslam;
using maskslam::testing::check_sequence_conformance;
using maskslam::testing::SequenceExpectation;
namespace fs = std::filesystem;

namespace {

const cv::Size kSize(32, 24);

// Noise of a fixed seed per frame, so that every frame differs and a mix-up shows.
cv::Mat noise_image(int seed, int type) {
  cv::Mat image(kSize, type);
  cv::RNG rng(static_cast<std::uint64_t>(1000 + seed));
  rng.fill(image, cv::RNG::UNIFORM, cv::Scalar::all(0), cv::Scalar::all(256));
  return image;
}

// A mask with anti-aliased edges (values between 0 and 255), which readers must binarise.
cv::Mat soft_mask(int seed) {
  cv::Mat mask(kSize, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(2 + seed, 3, 10, 8)).setTo(255);
  mask.at<uchar>(12, 20) = 1;
  mask.at<uchar>(13, 20) = 128;
  return mask;
}

std::string frame_name(int index) {
  char name[16];
  std::snprintf(name, sizeof name, "%06d.png", index);
  return name;
}

// 4 colour frames; depth for 3 of them, masks for 2, ground truth within 20 ms of 3.
fs::path write_tum(const std::string& name) {
  const fs::path dir = test::scratch_dir(name);
  std::string rgb, depth, mask;
  for (int i = 0; i < 4; ++i) {
    const std::string stamp = std::to_string(10.0 + 0.05 * i);
    test::write_image(dir / "rgb" / frame_name(i), noise_image(i, CV_8UC3));
    rgb += stamp + " rgb/" + frame_name(i) + "\n";
    if (i != 2) {
      test::write_image(dir / "depth" / frame_name(i), cv::Mat(kSize, CV_16UC1, cv::Scalar(5000 + 1000 * i)));
      depth += stamp + " depth/" + frame_name(i) + "\n";
    }
    if (i < 2) {
      test::write_image(dir / "mask" / frame_name(i), soft_mask(i));
      mask += stamp + " mask/" + frame_name(i) + "\n";
    }
  }
  test::write_text(dir / "rgb.txt", "# timestamp filename\n" + rgb);
  test::write_text(dir / "depth.txt", depth);
  test::write_text(dir / "mask.txt", mask);
  test::write_text(dir / "groundtruth.txt",
                   "# timestamp tx ty tz qx qy qz qw\n"
                   "9.995 0.1 0.2 0.3 0.1 0.2 0.3 0.927362\n"
                   "10.06 0.2 0.2 0.3 0.0 0.7071068 0.0 0.7071068\n"
                   "10.148 0.3 0.1 0.3 -0.2 0.1 0.05 0.973\n");
  return dir;
}

SequenceExpectation tum_expectation() {
  SequenceExpectation expected;
  expected.frames = 4;
  expected.image_size = kSize;
  expected.image_type = CV_8UC3;
  expected.frames_with_pose = 3;
  expected.frames_with_mask = 2;
  expected.frames_with_depth = 3;
  return expected;
}

// dataset/sequences/07 with 3 grey frames and poses printed to KITTI's precision.
fs::path write_kitti(const std::string& name) {
  const fs::path root = test::scratch_dir(name);
  const fs::path sequence = root / "dataset" / "sequences" / "07";
  for (int i = 0; i < 3; ++i) test::write_image(sequence / "image_0" / frame_name(i), noise_image(i, CV_8UC1));
  test::write_text(sequence / "times.txt", "0.000000e+00\n1.036200e-01\n2.072400e-01\n");
  test::write_text(root / "dataset" / "poses" / "07.txt",
                   "1.000000e+00 0.000000e+00 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00 "
                   "0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n"
                   "9.999500e-01 0.000000e+00 9.999833e-03 1.200000e-02 0.000000e+00 1.000000e+00 0.000000e+00 "
                   "-3.000000e-03 -9.999833e-03 0.000000e+00 9.999500e-01 8.500000e-01\n"
                   "9.998000e-01 0.000000e+00 1.999867e-02 2.500000e-02 0.000000e+00 1.000000e+00 0.000000e+00 "
                   "-5.000000e-03 -1.999867e-02 0.000000e+00 9.998000e-01 1.700000e+00\n");
  return sequence;
}

// mav0/cam0 with 3 grey frames, the machine-hall extrinsic, ground truth near the first two.
fs::path write_euroc(const std::string& name) {
  const fs::path dir = test::scratch_dir(name);
  const fs::path cam0 = dir / "mav0" / "cam0";
  const char* const stamps[] = {"1403636579763555584", "1403636579813555456", "1403636579863555584"};
  std::string csv = "#timestamp [ns],filename\n";
  for (int i = 0; i < 3; ++i) {
    test::write_image(cam0 / "data" / (std::string(stamps[i]) + ".png"), noise_image(10 + i, CV_8UC1));
    csv += std::string(stamps[i]) + "," + stamps[i] + ".png\n";
  }
  test::write_text(cam0 / "data.csv", csv);
  test::write_text(cam0 / "sensor.yaml",
                   "sensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n"
                   "  data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,\n"
                   "         0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,\n"
                   "        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,\n"
                   "         0.0, 0.0, 0.0, 1.0]\n");
  test::write_text(dir / "mav0" / "state_groundtruth_estimate0" / "data.csv",
                   "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n"
                   "1403636579758555392,4.688319,-1.786938,0.783338,0.534108,-0.153029,-0.827383,-0.082152\n"
                   "1403636579808555520,4.688986,-1.786294,0.787695,0.534640,-0.152990,-0.826976,-0.082868\n");
  return dir;
}

// 3 grey images with masks of the same stems and a timestamps file.
fs::path write_folder(const std::string& name) {
  const fs::path dir = test::scratch_dir(name);
  for (int i = 0; i < 3; ++i) {
    const std::string stem = "frame_" + std::to_string(i);
    test::write_image(dir / "images" / (stem + ".png"), noise_image(20 + i, CV_8UC1));
    test::write_image(dir / "masks" / (stem + ".png"), soft_mask(i));
  }
  test::write_text(dir / "times.txt", "0.5\n0.75\n1.125\n");
  return dir;
}

// 6 frames of MJPEG in AVI through FFmpeg, as test_datasets.cpp writes them.
std::string write_video(const std::string& name) {
  const fs::path dir = test::scratch_dir(name);
  const std::string path = (dir / "clip.avi").string();
  cv::VideoWriter writer(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, {64, 48});
  REQUIRE(writer.isOpened());
  for (int i = 0; i < 6; ++i) {
    cv::Mat frame(48, 64, CV_8UC3, cv::Scalar(30 * i, 200 - 20 * i, 90));
    cv::circle(frame, cv::Point(10 + 8 * i, 24), 6, cv::Scalar(255, 255, 255), cv::FILLED);
    writer.write(frame);
  }
  return path;
}

SequenceExpectation grey_expectation(std::size_t frames, std::size_t with_pose, std::size_t with_mask) {
  SequenceExpectation expected;
  expected.frames = frames;
  expected.image_size = kSize;
  expected.image_type = CV_8UC1;
  expected.frames_with_pose = with_pose;
  expected.frames_with_mask = with_mask;
  return expected;
}

SequenceExpectation video_expectation() {
  SequenceExpectation expected;
  expected.frames = 6;
  expected.image_size = cv::Size(64, 48);
  expected.image_type = CV_8UC3;
  return expected;
}

WorldOptions tiny_world() {
  WorldOptions options;
  options.width = 48;
  options.height = 36;
  options.frames = 4;
  return options;
}

}  // namespace

TEST_CASE("TumSequence and open_dataset(\"tum:\") pass the sequence conformance suite", "[io][conformance]") {
  const fs::path dir = write_tum("conformance_tum");
  check_sequence_conformance([&] { return TumSequence(dir.string()); }, tum_expectation());
  check_sequence_conformance([&] { return open_dataset("tum:" + dir.string()); }, tum_expectation());
}

TEST_CASE("KittiSequence and open_dataset(\"kitti:\") pass the sequence conformance suite", "[io][conformance]") {
  const fs::path sequence = write_kitti("conformance_kitti");
  check_sequence_conformance([&] { return KittiSequence(sequence.string()); }, grey_expectation(3, 3, 0));
  check_sequence_conformance([&] { return open_dataset("kitti:" + sequence.string()); }, grey_expectation(3, 3, 0));
}

TEST_CASE("EurocSequence and open_dataset(\"euroc:\") pass the sequence conformance suite", "[io][conformance]") {
  const fs::path dir = write_euroc("conformance_euroc");
  check_sequence_conformance([&] { return EurocSequence(dir.string()); }, grey_expectation(3, 2, 0));
  check_sequence_conformance([&] { return open_dataset("euroc:" + dir.string()); }, grey_expectation(3, 2, 0));
}

TEST_CASE("ImageFolderSequence and open_dataset(\"folder:\") pass the sequence conformance suite",
          "[io][conformance]") {
  const fs::path dir = write_folder("conformance_folder");
  const std::string images = (dir / "images").string();
  const ImageFolderOptions with_masks{(dir / "masks").string(), (dir / "times.txt").string(), 30.0};
  check_sequence_conformance([&] { return ImageFolderSequence(images, with_masks); }, grey_expectation(3, 0, 3));
  check_sequence_conformance([&] { return ImageFolderSequence(images); }, grey_expectation(3, 0, 0));
  DatasetOptions options;
  options.mask_directory = (dir / "masks").string();
  options.fps = 12.5;
  check_sequence_conformance([&] { return open_dataset("folder:" + images, options); }, grey_expectation(3, 0, 3));
}

TEST_CASE("VideoSequence and open_dataset(\"video:\") pass the sequence conformance suite", "[io][conformance]") {
  const std::string path = write_video("conformance_video");
  check_sequence_conformance([&] { return VideoSequence(path); }, video_expectation());
  check_sequence_conformance([&] { return open_dataset("video:" + path); }, video_expectation());
}

TEST_CASE("SyntheticSequence of every world passes the sequence conformance suite", "[io][conformance][sim]") {
  for (const char* kind : {"endoscope", "driving", "underwater"}) {
    INFO("world " << kind);
    const World world = make_world(kind, tiny_world());
    SequenceExpectation expected;
    expected.frames = 4;
    expected.image_size = cv::Size(48, 36);
    expected.image_type = CV_8UC3;
    expected.frames_with_pose = 4;
    expected.frames_with_mask = 4;
    expected.frames_with_depth = 4;
    check_sequence_conformance([&] { return SyntheticSequence(world); }, expected);
    check_sequence_conformance([&] { return AnySequence(SyntheticSequence(world)); }, expected);

    // The world behind the sequence is indexed: frames outside 0 .. frame_count() - 1 do not exist.
    CHECK_THROWS_AS(world.render(-1), InputError);
    CHECK_THROWS_AS(world.render(world.frame_count()), InputError);
    CHECK_THROWS_AS(world.T_world_camera(world.frame_count()), InputError);
  }
}
