// What the ROS-free tools read from a user: frames (VideoInput: a folder, a
// glob, a video, an image) and intrinsics (a camera_calibration YAML, explicit
// numbers, a field of view), with one clear error for each bad input.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "centerpose_track/io/camera_info_file.h"
#include "centerpose_track/io/video_input.h"

namespace fs = std::filesystem;
using namespace centerpose_track;

namespace {

fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("cpt_tool_inputs_" + std::to_string(getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Frame i: grey level 20 i, so the order can be read back.
cv::Mat frame(int i, cv::Size size = {64, 48}) { return cv::Mat(size, CV_8UC3, cv::Scalar::all(20 * i)); }

void writeFile(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

const char* kCalibration = R"(image_width: 640
image_height: 480
camera_name: test_camera
camera_matrix:
  rows: 3
  cols: 3
  data: [520.5, 0, 321.25, 0, 519.0, 241.5, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.1, 0.02, 0.001, -0.002, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [510, 0, 320, 0, 0, 510, 240, 0, 0, 0, 1, 0]
)";

}  // namespace

TEST(VideoInputTest, FolderAndGlobReadImagesInNameOrder) {
  const fs::path dir = freshDir("folder");
  for (int i : {2, 0, 1}) cv::imwrite((dir / ("f" + std::to_string(i) + ".png")).string(), frame(i));
  writeFile(dir / "notes.txt", "not an image");
  for (const std::string& input : {dir.string(), (dir / "f*.png").string()}) {
    std::string error;
    auto video = VideoInput::open(input, 10.0, &error);
    ASSERT_TRUE(video) << error;
    EXPECT_EQ(video->frameCountHint(), 3);
    cv::Mat f;
    double stamp = -1;
    for (int i = 0; i < 3; ++i) {
      ASSERT_TRUE(video->read(&f, &stamp));
      EXPECT_EQ(f.at<cv::Vec3b>(0, 0)[0], 20 * i);
      EXPECT_DOUBLE_EQ(stamp, i / 10.0);
    }
    EXPECT_FALSE(video->read(&f, &stamp));
  }
}

TEST(VideoInputTest, VideoFileIsDecodedFrameByFrame) {
  const fs::path dir = freshDir("video");
  const std::string path = (dir / "clip.avi").string();
  cv::VideoWriter writer(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0, cv::Size(64, 48));
  ASSERT_TRUE(writer.isOpened());
  for (int i = 0; i < 5; ++i) writer.write(frame(i + 1));
  writer.release();
  std::string error;
  auto video = VideoInput::open(path, 0.0, &error);
  ASSERT_TRUE(video) << error;
  EXPECT_NEAR(video->framesPerSecond(), 25.0, 1e-6);
  cv::Mat f;
  double stamp = 0;
  int n = 0;
  while (video->read(&f, &stamp)) {
    EXPECT_NEAR(f.at<cv::Vec3b>(10, 10)[1], 20 * (n + 1), 4);  // MJPG is lossy
    EXPECT_NEAR(stamp, n / 25.0, 1e-9);
    ++n;
  }
  EXPECT_EQ(n, 5);
}

TEST(VideoInputTest, BadInputsSayWhy) {
  const fs::path dir = freshDir("bad");
  writeFile(dir / "notes.txt", "hello\nworld\n");
  std::string error;
  EXPECT_FALSE(VideoInput::open((dir / "missing.mp4").string(), 0, &error));
  EXPECT_NE(error.find("no such file"), std::string::npos) << error;
  EXPECT_FALSE(VideoInput::open((dir / "notes.txt").string(), 0, &error));  // FFmpeg would "decode" it
  EXPECT_NE(error.find("neither an image nor a video"), std::string::npos) << error;
  EXPECT_FALSE(VideoInput::open(dir.string(), 0, &error));
  EXPECT_NE(error.find("no image file in the folder"), std::string::npos) << error;
  EXPECT_FALSE(VideoInput::open((dir / "*.png").string(), 0, &error));
  EXPECT_NE(error.find("no image file matches"), std::string::npos) << error;
  writeFile(dir / "broken.mp4", "not really a video");
  EXPECT_FALSE(VideoInput::open((dir / "broken.mp4").string(), 0, &error));
  EXPECT_NE(error.find("cannot decode"), std::string::npos) << error;
}

TEST(CameraInfoFileTest, ReadsTheCameraCalibrationFormat) {
  const fs::path dir = freshDir("calibration");
  writeFile(dir / "camera.yaml", kCalibration);
  CameraIntrinsics camera;
  std::string note, error;
  ASSERT_TRUE(cameraFromOptions((dir / "camera.yaml").string(), "", 0.0, {640, 480}, &camera, &note, &error)) << error;
  EXPECT_DOUBLE_EQ(camera.fx, 520.5);  // K, not P: the frames are the raw images
  EXPECT_DOUBLE_EQ(camera.fy, 519.0);
  EXPECT_DOUBLE_EQ(camera.cx, 321.25);
  EXPECT_DOUBLE_EQ(camera.cy, 241.5);
  EXPECT_EQ(camera.distortion, (std::vector<double>{-0.1, 0.02, 0.001, -0.002, 0}));
  EXPECT_NE(note.find("with distortion"), std::string::npos);
  // Frames of another size than the calibration.
  EXPECT_FALSE(cameraFromOptions((dir / "camera.yaml").string(), "", 0.0, {1280, 720}, &camera, &note, &error));
  EXPECT_NE(error.find("is for 640 x 480 images, the frames are 1280 x 720"), std::string::npos) << error;
}

TEST(CameraInfoFileTest, RejectsWhatTheCoreCannotProject) {
  const fs::path dir = freshDir("calibration_bad");
  std::string fisheye = kCalibration;
  fisheye.replace(fisheye.find("plumb_bob"), 9, "equidistant");
  writeFile(dir / "fisheye.yaml", fisheye);
  writeFile(dir / "no_matrix.yaml", "image_width: 640\nimage_height: 480\n");
  CameraIntrinsics camera;
  std::string error;
  EXPECT_FALSE(loadCameraInfoYaml((dir / "fisheye.yaml").string(), &camera, &error));
  EXPECT_NE(error.find("equidistant"), std::string::npos) << error;
  EXPECT_FALSE(loadCameraInfoYaml((dir / "no_matrix.yaml").string(), &camera, &error));
  EXPECT_NE(error.find("no_matrix.yaml"), std::string::npos) << error;
  EXPECT_FALSE(loadCameraInfoYaml((dir / "missing.yaml").string(), &camera, &error));
}

TEST(CameraInfoFileTest, ExplicitAndGuessedIntrinsics) {
  CameraIntrinsics camera;
  std::string note, error;
  ASSERT_TRUE(cameraFromOptions("", "500,501,320.5,240.5", 0.0, {640, 480}, &camera, &note, &error)) << error;
  EXPECT_DOUBLE_EQ(camera.fy, 501);
  EXPECT_DOUBLE_EQ(camera.cx, 320.5);
  ASSERT_TRUE(cameraFromOptions("", "", 90.0, {640, 480}, &camera, &note, &error)) << error;
  EXPECT_NEAR(camera.fx, 320.0, 1e-9);  // half the width over tan(45 deg)
  EXPECT_NEAR(camera.cx, 319.5, 1e-12);
  EXPECT_NE(note.find("GUESSED"), std::string::npos) << note;
  EXPECT_FALSE(cameraFromOptions("", "", 0.0, {640, 480}, &camera, &note, &error));
  EXPECT_NE(error.find("missing intrinsics"), std::string::npos);
  EXPECT_FALSE(cameraFromOptions("", "500,500,320", 0.0, {640, 480}, &camera, &note, &error));
  EXPECT_NE(error.find("four numbers"), std::string::npos);
  EXPECT_FALSE(cameraFromOptions("", "500,500,320,240", 60.0, {640, 480}, &camera, &note, &error));
  EXPECT_NE(error.find("only one"), std::string::npos);
}
