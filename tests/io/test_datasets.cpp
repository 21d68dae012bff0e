#include <catch2/catch.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "maskslam/error.hpp"
#include "maskslam/io/dataset.hpp"
#include "maskslam/io/euroc.hpp"
#include "maskslam/io/image_folder.hpp"
#include "maskslam/io/kitti.hpp"
#include "maskslam/io/trajectory_io.hpp"
#include "maskslam/io/tum.hpp"
#include "maskslam/io/video.hpp"
#include "test_support.hpp"

using namespace maskslam;
namespace fs = std::filesystem;

static_assert(Sequence<TumSequence>);
static_assert(Sequence<KittiSequence>);
static_assert(Sequence<EurocSequence>);
static_assert(Sequence<ImageFolderSequence>);
static_assert(Sequence<VideoSequence>);

namespace {

// A 3-channel image whose every pixel is (value, value + 1, value + 2), so frames are told apart by value.
cv::Mat colour(int value, cv::Size size = {8, 6}) { return cv::Mat(size, CV_8UC3, cv::Scalar(value, value + 1, value + 2)); }

// The InputError `f` throws; its file must contain `file_part` and its line be `line` when given.
template <class F>
InputError error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  FAIL("expected an InputError");
  return InputError("unreachable");
}

fs::path make_tum(const std::string& name) {
  const fs::path dir = test::scratch_dir(name);
  for (int i = 0; i < 3; ++i) test::write_image(dir / "rgb" / (std::to_string(i) + ".png"), colour(10 * i));
  test::write_image(dir / "depth" / "0.png", cv::Mat(6, 8, CV_16UC1, cv::Scalar(5000)));
  test::write_image(dir / "depth" / "1.png", cv::Mat(6, 8, CV_16UC1, cv::Scalar(12345)));
  cv::Mat mask(6, 8, CV_8UC1, cv::Scalar(0));
  mask.at<uchar>(2, 3) = 1;    // faint evidence still rejects
  mask.at<uchar>(4, 5) = 255;
  test::write_image(dir / "mask" / "0.png", mask);
  test::write_text(dir / "rgb.txt", "# color images\n# timestamp filename\n1.000 rgb/0.png\n1.033 rgb/1.png\r\n1.066 rgb/2.png\n");
  test::write_text(dir / "depth.txt", "# depth maps\n1.001 depth/0.png\n1.040 depth/1.png\n");
  test::write_text(dir / "mask.txt", "1.000 mask/0.png\n");
  test::write_text(dir / "groundtruth.txt",
                   "# timestamp tx ty tz qx qy qz qw\n0.990 1 2 3 0 0 0 1\n1.030 4 5 6 0 0 0 1\n1.200 7 8 9 0 0 0 1\n");
  return dir;
}

}  // namespace

TEST_CASE("TumSequence: association by nearest timestamp, depth in metres, binary masks", "[io][dataset]") {
  const fs::path dir = make_tum("tum_ok");
  TumSequence sequence(dir.string());
  CHECK(sequence.size() == 3);

  auto f0 = sequence.next();
  REQUIRE(f0);
  CHECK(f0->timestamp == 1.0);
  CHECK(f0->image.type() == CV_8UC3);
  CHECK(f0->image.at<cv::Vec3b>(0, 0) == cv::Vec3b(0, 1, 2));
  REQUIRE(f0->T_world_camera);  // 0.990 is 0.010 s away
  CHECK(f0->T_world_camera->translation() == Eigen::Vector3d(1, 2, 3));
  REQUIRE(f0->depth.type() == CV_32FC1);
  CHECK(f0->depth.at<float>(3, 3) == 1.0f);
  REQUIRE(f0->mask.type() == CV_8UC1);
  CHECK(f0->mask.at<uchar>(2, 3) == 255);
  CHECK(f0->mask.at<uchar>(4, 5) == 255);
  CHECK(cv::countNonZero(f0->mask) == 2);
  CHECK(f0->source == (dir / "rgb/0.png").string());

  auto f1 = sequence.next();
  REQUIRE(f1);
  CHECK(f1->image.at<cv::Vec3b>(0, 0) == cv::Vec3b(10, 11, 12));
  CHECK(f1->T_world_camera->translation() == Eigen::Vector3d(4, 5, 6));  // 0.003 s
  CHECK(f1->depth.at<float>(0, 0) == Approx(12345.0 / 5000.0).epsilon(1e-7));  // 0.007 s
  CHECK(f1->mask.empty());  // the only mask is 0.033 s away

  auto f2 = sequence.next();
  REQUIRE(f2);
  CHECK_FALSE(f2->T_world_camera);  // nearest pose 0.036 s away
  CHECK(f2->depth.empty());         // nearest depth 0.026 s away
  CHECK_FALSE(sequence.next());
  CHECK_FALSE(sequence.next());

  // A wider window picks up the far entries.
  TumSequence wide(dir.string(), {0.04});
  wide.next();
  wide.next();
  const auto far = wide.next();
  CHECK(far->T_world_camera->translation() == Eigen::Vector3d(4, 5, 6));
  CHECK(far->depth.at<float>(0, 0) == Approx(2.469f));
  CHECK(wide.ground_truth().size() == 3);
}

TEST_CASE("TumSequence: errors name the file and line", "[io][dataset]") {
  const fs::path dir = make_tum("tum_errors");
  test::write_text(dir / "depth.txt", "1.001 depth/0.png\n1.040\n");
  const InputError short_line = error_of([&] { TumSequence s(dir.string()); });
  CHECK(short_line.file() == (dir / "depth.txt").string());
  CHECK(short_line.line() == 2);

  test::write_text(dir / "depth.txt", "1.001 depth/0.png\n");
  test::write_text(dir / "rgb.txt", "1.0 rgb/0.png\n1.0 rgb/1.png\n");
  const InputError repeated = error_of([&] { TumSequence s(dir.string()); });
  CHECK(repeated.file() == (dir / "rgb.txt").string());
  CHECK(repeated.line() == 2);

  test::write_text(dir / "rgb.txt", "1.0 rgb/0.png\n1.1 rgb/missing.png\n1.2 rgb/text.png\n1.3 rgb/big.png\n");
  test::write_text(dir / "rgb/text.png", "not a png");
  test::write_image(dir / "rgb/big.png", colour(0, {9, 6}));
  TumSequence broken(dir.string());
  CHECK(broken.next());
  CHECK(error_of([&] { broken.next(); }).file() == (dir / "rgb/missing.png").string());
  CHECK(error_of([&] { broken.next(); }).file() == (dir / "rgb/text.png").string());
  CHECK_THAT(error_of([&] { broken.next(); }).what(), Catch::Contains("earlier frames are 8x6"));
  CHECK_FALSE(broken.next());

  test::write_text(dir / "rgb.txt", "1.0 rgb/0.png\n");
  test::write_image(dir / "mask/0.png", cv::Mat(5, 8, CV_8UC1, cv::Scalar(0)));
  TumSequence bad_mask(dir.string());
  CHECK(error_of([&] { bad_mask.next(); }).file() == (dir / "mask/0.png").string());

  fs::remove(dir / "mask.txt");
  test::write_image(dir / "depth/0.png", cv::Mat(6, 8, CV_8UC1, cv::Scalar(7)));
  TumSequence bad_depth(dir.string());
  CHECK_THAT(error_of([&] { bad_depth.next(); }).what(), Catch::Contains("16-bit"));

  test::write_text(dir / "groundtruth.txt", "1.0 0 0 0 0 0 0 1\n1.1 0 0 0 0 0 nan 1\n");
  CHECK(error_of([&] { TumSequence s(dir.string()); }).line() == 2);
  fs::remove(dir / "rgb.txt");
  CHECK(error_of([&] { TumSequence s(dir.string()); }).file() == (dir / "rgb.txt").string());
  CHECK_THROWS_AS(TumSequence((dir / "nowhere").string()), InputError);
  CHECK_THROWS_AS(TumSequence(dir.string(), {-1.0}), InputError);
}

TEST_CASE("KittiSequence: times.txt and poses/NN.txt in the odometry layout", "[io][dataset]") {
  const fs::path root = test::scratch_dir("kitti_ok");
  const fs::path sequence_dir = root / "dataset" / "sequences" / "04";
  for (int i = 0; i < 3; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "%06d.png", i);
    test::write_image(sequence_dir / "image_0" / name, cv::Mat(6, 8, CV_8UC1, cv::Scalar(40 * i)));
  }
  test::write_text(sequence_dir / "times.txt", "0.000000e+00\n1.036224e-01\n2.072448e-01\n");
  test::write_text(root / "dataset" / "poses" / "04.txt",
                   "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0.5 0 1 0 0 0 0 1 1.5\n0 -1 0 0 1 0 0 0 0 0 1 3\n");
  KittiSequence sequence(sequence_dir.string());
  REQUIRE(sequence.size() == 3);
  const auto f0 = sequence.next();
  CHECK(f0->image.type() == CV_8UC1);
  CHECK(f0->timestamp == 0.0);
  const auto f1 = sequence.next();
  CHECK(f1->image.at<uchar>(0, 0) == 40);
  CHECK(f1->timestamp == 0.1036224);
  CHECK(f1->T_world_camera->translation() == Eigen::Vector3d(0.5, 0, 1.5));
  const auto f2 = sequence.next();
  CHECK((f2->T_world_camera->rotation() * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(0, 1, 0)).norm() < 1e-15);
  CHECK_FALSE(sequence.next());

  test::write_text(root / "dataset" / "poses" / "04.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n");
  const InputError few_poses = error_of([&] { KittiSequence s(sequence_dir.string()); });
  CHECK(few_poses.file() == (root / "dataset" / "poses" / "04.txt").string());
  fs::remove(root / "dataset" / "poses" / "04.txt");
  CHECK_FALSE(KittiSequence(sequence_dir.string()).next()->T_world_camera);  // poses are optional
  const std::string three_poses = "1 0 0 7 0 1 0 0 0 0 1 0\n1 0 0 8 0 1 0 0 0 0 1 0\n1 0 0 9 0 1 0 0 0 0 1 0\n";
  test::write_text(sequence_dir / "poses" / "04.txt", three_poses);
  CHECK(KittiSequence(sequence_dir.string()).next()->T_world_camera->translation().x() == 7.0);
  test::write_text(root / "elsewhere.txt", "1 0 0 -1 0 1 0 0 0 0 1 0\n" + three_poses.substr(three_poses.find('\n') + 1));
  CHECK(KittiSequence(sequence_dir.string(), {"image_0", (root / "elsewhere.txt").string()})
            .next()->T_world_camera->translation().x() == -1.0);
  test::write_text(sequence_dir / "times.txt", "0\n0.1\n");
  CHECK(error_of([&] { KittiSequence s(sequence_dir.string()); }).file() == (sequence_dir / "times.txt").string());
  test::write_text(sequence_dir / "times.txt", "0\n0.1\n0.1\n");
  CHECK(error_of([&] { KittiSequence s(sequence_dir.string()); }).line() == 3);
  CHECK_THROWS_AS(KittiSequence(sequence_dir.string(), {"image_2", ""}), InputError);
}

TEST_CASE("EurocSequence: nanoseconds, body ground truth times T_body_cam0", "[io][dataset]") {
  const fs::path dir = test::scratch_dir("euroc_ok");
  const fs::path cam0 = dir / "mav0" / "cam0";
  test::write_image(cam0 / "data" / "1403636579763555584.png", cv::Mat(6, 8, CV_8UC1, cv::Scalar(1)));
  test::write_image(cam0 / "data" / "1403636579813555456.png", cv::Mat(6, 8, CV_8UC1, cv::Scalar(2)));
  test::write_text(cam0 / "data.csv",
                   "#timestamp [ns],filename\r\n1403636579763555584,1403636579763555584.png\r\n"
                   "1403636579813555456,1403636579813555456.png\r\n");
  // cam0 sensor.yaml of the EuRoC machine hall sequences.
  test::write_text(cam0 / "sensor.yaml",
                   "# General sensor definitions.\nsensor_type: camera\ncomment: VI-Sensor cam0 (MT9M034)\n\n"
                   "# Sensor extrinsics wrt. the body-frame.\nT_BS:\n  cols: 4\n  rows: 4\n"
                   "  data: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,\n"
                   "         0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,\n"
                   "        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,\n"
                   "         0.0, 0.0, 0.0, 1.0]\n\n# Camera specific definitions.\nrate_hz: 20\nresolution: [752, 480]\n"
                   "camera_model: pinhole\nintrinsics: [458.654, 457.296, 367.215, 248.375] #fu, fv, cu, cv\n"
                   "distortion_model: radial-tangential\n"
                   "distortion_coefficients: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]\n");
  test::write_text(dir / "mav0" / "state_groundtruth_estimate0" / "data.csv",
                   "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
                   "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], "
                   "b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], "
                   "b_a_RS_S_z [m s^-2]\n"
                   "1403636579758555392,4.688319,-1.786938,0.783338,0.534108,-0.153029,-0.827383,-0.082152,"
                   "-0.027876,0.033207,0.800006,-0.003172,0.021267,0.078502,-0.025266,0.136696,0.075593\n");
  EurocSequence sequence(dir.string());
  REQUIRE(sequence.size() == 2);
  const auto f0 = sequence.next();
  CHECK(f0->timestamp == Approx(1403636579.763555584).margin(1e-6));
  REQUIRE(f0->T_world_camera);  // ground truth 5 ms earlier
  Eigen::Matrix4d T_body_cam;
  T_body_cam << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008,
      0.0149672133247, 0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797, 0.999660727178,
      0.00981073058949, 0, 0, 0, 1;
  Eigen::Matrix4d T_world_body = Eigen::Matrix4d::Identity();
  T_world_body.topLeftCorner<3, 3>() =
      Eigen::Quaterniond(0.534108, -0.153029, -0.827383, -0.082152).normalized().toRotationMatrix();
  T_world_body.topRightCorner<3, 1>() = Eigen::Vector3d(4.688319, -1.786938, 0.783338);
  CHECK((f0->T_world_camera->matrix() - T_world_body * T_body_cam).cwiseAbs().maxCoeff() < 1e-9);
  const auto f1 = sequence.next();
  CHECK(f1->image.at<uchar>(0, 0) == 2);
  CHECK(f1->timestamp - f0->timestamp == Approx(0.049999872).margin(1e-6));
  CHECK_FALSE(f1->T_world_camera);  // 55 ms from the only pose
  CHECK(EurocSequence((dir / "mav0").string()).size() == 2);  // the mav0 folder itself

  fs::remove(cam0 / "sensor.yaml");
  CHECK(error_of([&] { EurocSequence s(dir.string()); }).file() == (cam0 / "sensor.yaml").string());
  test::write_text(cam0 / "sensor.yaml", "T_BS:\n  cols: 4\n  rows: 4\n  data: [2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n");
  CHECK_THAT(error_of([&] { EurocSequence s(dir.string()); }).what(), Catch::Contains("not a rotation"));
  test::write_text(cam0 / "sensor.yaml", "T_BS:\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1]\n");
  CHECK_THAT(error_of([&] { EurocSequence s(dir.string()); }).what(), Catch::Contains("last row"));
  test::write_text(cam0 / "sensor.yaml", "T_BS:\n  data: [1, 0, 0, \"x\", 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\n");
  CHECK_THAT(error_of([&] { EurocSequence s(dir.string()); }).what(), Catch::Contains("entry 3 is not a number"));
  test::write_text(cam0 / "sensor.yaml", "- 1\n- 2\n");
  CHECK_THAT(error_of([&] { EurocSequence s(dir.string()); }).what(), Catch::Contains("not a map"));
  test::write_text(cam0 / "sensor.yaml", "T_BS:\n  data: [1, 0, 0]\n");
  CHECK_THAT(error_of([&] { EurocSequence s(dir.string()); }).what(), Catch::Contains("16 numbers"));
  test::write_text(cam0 / "data.csv", "1403636579813555456,a.png\n1403636579763555584,b.png\n");
  CHECK(error_of([&] { EurocSequence s(dir.string()); }).line() == 2);
  test::write_text(cam0 / "data.csv", "1403636579813555456.5,a.png\n");
  CHECK(error_of([&] { EurocSequence s(dir.string()); }).line() == 1);
  test::write_text(cam0 / "data.csv", "99999999999999999999,a.png\n");
  CHECK_THAT(error_of([&] { EurocSequence s(dir.string()); }).what(), Catch::Contains("out of range"));
  test::write_text(cam0 / "data.csv", "1403636579813555456,\n");
  CHECK(error_of([&] { EurocSequence s(dir.string()); }).line() == 1);
  std::istringstream short_truth("1403636579758555392,4.6,-1.7,0.7,0.5,-0.1,-0.8\n");
  CHECK(error_of([&] { read_euroc_groundtruth(short_truth, "gt.csv"); }).line() == 1);
}

TEST_CASE("ImageFolderSequence: sorted names, masks by stem, timestamps from file or fps", "[io][dataset]") {
  const fs::path dir = test::scratch_dir("folder_ok");
  test::write_image(dir / "images" / "f_002.png", colour(20));
  test::write_image(dir / "images" / "f_000.jpg", colour(0));
  test::write_image(dir / "images" / "f_001.PNG", colour(10));
  test::write_text(dir / "images" / "notes.txt", "not an image");
  cv::Mat mask(6, 8, CV_8UC1, cv::Scalar(0));
  mask.at<uchar>(1, 1) = 255;
  for (const char* stem : {"f_000", "f_001", "f_002"}) test::write_image(dir / "masks" / (std::string(stem) + ".png"), mask);

  ImageFolderSequence by_fps((dir / "images").string(), {"", "", 20.0});
  REQUIRE(by_fps.size() == 3);
  const auto f0 = by_fps.next();
  CHECK(f0->source == (dir / "images" / "f_000.jpg").string());
  CHECK(f0->timestamp == 0.0);
  CHECK(f0->mask.empty());
  CHECK(by_fps.next()->timestamp == 0.05);
  const auto f2 = by_fps.next();
  CHECK(f2->timestamp == 0.1);
  CHECK(f2->image.at<cv::Vec3b>(0, 0) == cv::Vec3b(20, 21, 22));  // lossless PNG

  test::write_text(dir / "times.txt", "10.5\n10.75\n11\n");
  ImageFolderSequence with_masks((dir / "images").string(),
                                 {(dir / "masks").string(), (dir / "times.txt").string(), 30.0});
  const auto m0 = with_masks.next();
  CHECK(m0->timestamp == 10.5);
  CHECK(m0->mask.at<uchar>(1, 1) == 255);
  CHECK(cv::countNonZero(m0->mask) == 1);

  test::write_text(dir / "times.txt", "10.5\n10.75\n");
  CHECK(error_of([&] { ImageFolderSequence s((dir / "images").string(), {"", (dir / "times.txt").string(), 30}); })
            .file() == (dir / "times.txt").string());
  fs::remove(dir / "masks" / "f_001.png");
  CHECK(error_of([&] { ImageFolderSequence s((dir / "images").string(), {(dir / "masks").string(), "", 30}); })
            .file() == (dir / "images" / "f_001.PNG").string());
  test::write_image(dir / "masks" / "f_002.jpg", mask);
  CHECK_THAT(error_of([&] { ImageFolderSequence s((dir / "images").string(), {(dir / "masks").string(), "", 30}); })
                 .what(),
             Catch::Contains("share the stem"));
  CHECK_THROWS_AS(ImageFolderSequence((dir / "images").string(), {"", "", 0.0}), InputError);
  CHECK_THROWS_AS(ImageFolderSequence((dir / "masks_missing").string()), InputError);
  fs::create_directories(dir / "empty");
  CHECK_THROWS_AS(ImageFolderSequence((dir / "empty").string()), InputError);
}

TEST_CASE("VideoSequence: frames and timestamps of an MJPEG file", "[io][dataset]") {
  const fs::path dir = test::scratch_dir("video_ok");
  const std::string path = (dir / "clip.avi").string();
  {
    cv::VideoWriter writer(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, {64, 48});
    REQUIRE(writer.isOpened());
    for (int i = 0; i < 6; ++i) writer.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(40 * i, 40 * i, 40 * i)));
  }
  VideoSequence video(path);
  CHECK(video.fps() == Approx(25.0));
  REQUIRE(video.size());
  CHECK(*video.size() == 6);
  int count = 0;
  while (auto frame = video.next()) {
    CHECK(frame->image.type() == CV_8UC3);
    CHECK(frame->image.size() == cv::Size(64, 48));
    CHECK(frame->timestamp == Approx(count / 25.0).margin(1e-12));
    CHECK(cv::mean(frame->image)[0] == Approx(40.0 * count).margin(3.0));  // JPEG is lossy
    CHECK(frame->source == "video:" + path + "#" + std::to_string(count));
    ++count;
  }
  CHECK(count == 6);
  CHECK_FALSE(video.next());
  CHECK(VideoSequence(path, {10.0}).next().has_value());
  VideoSequence slow(path, {10.0});
  slow.next();
  CHECK(slow.next()->timestamp == Approx(0.1));
  CHECK_THROWS_AS(VideoSequence((dir / "none.avi").string()), InputError);
  test::write_text(dir / "garbage.avi", std::string(4096, 'x'));
  CHECK_THROWS_AS(VideoSequence((dir / "garbage.avi").string()), InputError);
  CHECK_THROWS_AS(VideoSequence(path, {-1.0}), InputError);
}

TEST_CASE("open_dataset: every prefix yields the same frames as its reader", "[io][dataset]") {
  const fs::path tum = make_tum("open_tum");
  AnySequence any = open_dataset("tum:" + tum.string());
  CHECK(any.size() == std::optional<std::size_t>(3));
  CHECK(any.ground_truth().size() == 2);
  std::vector<double> timestamps;
  while (auto frame = any.next()) timestamps.push_back(frame->timestamp);
  CHECK(timestamps == std::vector<double>{1.0, 1.033, 1.066});

  DatasetOptions options;
  options.fps = 5.0;
  AnySequence folder = open_dataset("folder:" + (tum / "rgb").string(), options);
  folder.next();
  CHECK(folder.next()->timestamp == 0.2);
  CHECK(folder.ground_truth().empty());

  CHECK_THROWS_AS(open_dataset("kitti:" + (tum / "nowhere").string()), InputError);
  CHECK_THROWS_AS(open_dataset("euroc:" + (tum / "nowhere").string()), InputError);
  CHECK_THROWS_AS(open_dataset("video:" + (tum / "none.mp4").string()), InputError);
  CHECK_THAT(error_of([] { open_dataset("tumx:/tmp"); }).what(), Catch::Contains("unknown dataset kind 'tumx'"));
  CHECK_THROWS_AS(open_dataset("/just/a/path"), InputError);
  CHECK_THROWS_AS(open_dataset("tum:"), InputError);
}
