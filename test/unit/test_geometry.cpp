// Cuboid keypoint order, camera projection and the letterbox transform.
#include <gtest/gtest.h>

#include "centerpose_track/core/camera.h"
#include "centerpose_track/core/cuboid.h"
#include "centerpose_track/core/letterbox.h"

#include <opencv2/imgproc.hpp>

using namespace centerpose_track;

TEST(CuboidTest, KeypointOrderIsObjectronLexicographic) {
  const Keypoints3d kp = cuboidKeypoints(Eigen::Vector3d(2.0, 4.0, 6.0));
  EXPECT_TRUE(kp[0].isZero());
  EXPECT_TRUE(kp[1].isApprox(Eigen::Vector3d(-1, -2, -3)));
  EXPECT_TRUE(kp[2].isApprox(Eigen::Vector3d(-1, -2, 3)));
  EXPECT_TRUE(kp[3].isApprox(Eigen::Vector3d(-1, 2, -3)));
  EXPECT_TRUE(kp[4].isApprox(Eigen::Vector3d(-1, 2, 3)));
  EXPECT_TRUE(kp[5].isApprox(Eigen::Vector3d(1, -2, -3)));
  EXPECT_TRUE(kp[8].isApprox(Eigen::Vector3d(1, 2, 3)));
}

TEST(CuboidTest, EdgesRunAlongOneAxisEach) {
  const Keypoints3d kp = cuboidKeypoints(Eigen::Vector3d(1.0, 2.0, 3.0));
  const double lengths[3] = {1.0, 2.0, 3.0};
  for (size_t e = 0; e < kCuboidEdges.size(); ++e) {
    const Eigen::Vector3d d = kp[kCuboidEdges[e].second] - kp[kCuboidEdges[e].first];
    const int axis = int(e / 4);
    EXPECT_NEAR(d[axis], lengths[axis], 1e-12) << "edge " << e;
    EXPECT_NEAR(d.norm(), lengths[axis], 1e-12) << "edge " << e;
  }
}

TEST(CuboidTest, FacesAreCounterClockwiseFromOutside) {
  const Keypoints3d kp = cuboidKeypoints(Eigen::Vector3d(1.0, 1.0, 1.0));
  for (size_t f = 0; f < kCuboidFaces.size(); ++f) {
    const auto& face = kCuboidFaces[f];
    const Eigen::Vector3d n = (kp[face[1]] - kp[face[0]]).cross(kp[face[2]] - kp[face[1]]).normalized();
    const Eigen::Vector3d expected(kCuboidFaceNormals[f][0], kCuboidFaceNormals[f][1], kCuboidFaceNormals[f][2]);
    EXPECT_TRUE(n.isApprox(expected)) << "face " << f;
    // All four corners lie on the face's plane.
    for (int v : face) EXPECT_NEAR(kp[v].dot(expected), 0.5, 1e-12);
  }
}

TEST(CuboidTest, RelativeDimensionsHaveUnitHeight) {
  EXPECT_TRUE(relativeDimensions(Eigen::Vector3d(0.2, 0.4, 0.1)).isApprox(Eigen::Vector3d(0.5, 1.0, 0.25)));
}

TEST(CameraTest, ProjectsOpticalFramePoints) {
  CameraIntrinsics cam;
  cam.width = 640; cam.height = 480; cam.fx = 500; cam.fy = 400; cam.cx = 320; cam.cy = 240;
  Eigen::Vector2d px;
  ASSERT_TRUE(cam.project(Eigen::Vector3d(0.1, -0.2, 2.0), &px));
  EXPECT_NEAR(px.x(), 320 + 500 * 0.05, 1e-12);
  EXPECT_NEAR(px.y(), 240 - 400 * 0.1, 1e-12);
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0, 0, -1), &px));
  EXPECT_TRUE(cam.isValid());
  cam.fx = 0;
  EXPECT_FALSE(cam.isValid());
}

TEST(LetterboxTest, HandComputedNonSquareInputs) {
  // 4:3 into 256 x 192: scale 0.4 fills it, no border.
  const Letterbox fill(640, 480, cv::Size(256, 192), 4);
  EXPECT_DOUBLE_EQ(fill.inputPerImagePx(), 0.4);
  EXPECT_EQ(fill.outputWidth(), 64);
  EXPECT_EQ(fill.outputHeight(), 48);
  EXPECT_TRUE(fill.imageToInput(Eigen::Vector2d(0, 0)).isApprox(Eigen::Vector2d(0, 0)));
  EXPECT_TRUE(fill.imageToInput(Eigen::Vector2d(640, 480)).isApprox(Eigen::Vector2d(256, 192)));
  // 16:9 into 256 x 192: the width limits, scale 0.2, 144 rows of image centred (24 above).
  const Letterbox wide(1280, 720, cv::Size(256, 192), 4);
  EXPECT_DOUBLE_EQ(wide.inputPerImagePx(), 0.2);
  EXPECT_TRUE(wide.imageToInput(Eigen::Vector2d(0, 0)).isApprox(Eigen::Vector2d(0, 24)));
  EXPECT_TRUE(wide.imageToInput(Eigen::Vector2d(1280, 720)).isApprox(Eigen::Vector2d(256, 168)));
  // Portrait 480 x 640 into 256 x 192: the height limits, scale 0.3, 56 columns each side.
  const Letterbox tall(480, 640, cv::Size(256, 192), 4);
  EXPECT_DOUBLE_EQ(tall.inputPerImagePx(), 0.3);
  EXPECT_TRUE(tall.imageToInput(Eigen::Vector2d(0, 0)).isApprox(Eigen::Vector2d(56, 0)));
  EXPECT_TRUE(tall.imageToInput(Eigen::Vector2d(240, 320)).isApprox(Eigen::Vector2d(128, 96)));
  const Eigen::Vector2d p(17.5, 401.25);
  EXPECT_TRUE(tall.outputToImage(tall.imageToOutput(p)).isApprox(p));
  const cv::Mat warped = tall.warpToInput(cv::Mat(640, 480, CV_8UC3, cv::Scalar::all(200)));
  EXPECT_EQ(warped.size(), cv::Size(256, 192));
  EXPECT_EQ(warped.at<cv::Vec3b>(96, 10)[0], 0);     // border column
  EXPECT_EQ(warped.at<cv::Vec3b>(96, 128)[0], 200);  // image
}

TEST(LetterboxTest, HandComputed640x480Into512) {
  // s = 640 -> scale 0.8; image centre (320, 240) -> (256, 256): shift = (0, 64).
  const Letterbox lb(640, 480, 512, 4);
  EXPECT_DOUBLE_EQ(lb.inputPerImagePx(), 0.8);
  EXPECT_EQ(lb.outputWidth(), 128);
  EXPECT_EQ(lb.outputHeight(), 128);
  EXPECT_TRUE(lb.imageToInput(Eigen::Vector2d(0, 0)).isApprox(Eigen::Vector2d(0, 64)));
  EXPECT_TRUE(lb.imageToInput(Eigen::Vector2d(640, 480)).isApprox(Eigen::Vector2d(512, 448)));
  EXPECT_TRUE(lb.imageToInput(Eigen::Vector2d(320, 240)).isApprox(Eigen::Vector2d(256, 256)));
  EXPECT_TRUE(lb.imageToOutput(Eigen::Vector2d(100, 50)).isApprox(Eigen::Vector2d(20, 26)));
  EXPECT_DOUBLE_EQ(lb.sigmaImageToOutput(10.0), 2.0);
  EXPECT_DOUBLE_EQ(lb.sigmaOutputToImage(2.0), 10.0);
}

TEST(LetterboxTest, PortraitImageIsPaddedLeftAndRight) {
  const Letterbox lb(240, 320, 256, 4);  // scale 0.8, shift (32, 0)
  EXPECT_TRUE(lb.imageToInput(Eigen::Vector2d(0, 0)).isApprox(Eigen::Vector2d(32, 0)));
  EXPECT_TRUE(lb.imageToInput(Eigen::Vector2d(240, 320)).isApprox(Eigen::Vector2d(224, 256)));
}

TEST(LetterboxTest, RoundTripsPointsAndSigmas) {
  const Letterbox lb(1920, 1080, 384, 4);
  for (double x : {-50.0, 0.0, 733.3, 1919.0})
    for (double y : {0.0, 540.0, 1200.5}) {
      const Eigen::Vector2d p(x, y);
      EXPECT_LT((lb.inputToImage(lb.imageToInput(p)) - p).norm(), 1e-9);
      EXPECT_LT((lb.outputToImage(lb.imageToOutput(p)) - p).norm(), 1e-9);
    }
  EXPECT_NEAR(lb.sigmaOutputToImage(lb.sigmaImageToOutput(3.7)), 3.7, 1e-12);
  EXPECT_NEAR(lb.sigmaInputToImage(lb.sigmaImageToInput(3.7)), 3.7, 1e-12);
}

TEST(LetterboxTest, WarpPutsImageCentreAtInputCentre) {
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::circle(image, cv::Point(320, 240), 20, cv::Scalar(255, 255, 255), -1);
  const Letterbox lb(640, 480, 512, 4);
  const cv::Mat input = lb.warpToInput(image);
  ASSERT_EQ(input.rows, 512);
  ASSERT_EQ(input.cols, 512);
  EXPECT_EQ(input.at<cv::Vec3b>(256, 256)[0], 255);
  EXPECT_EQ(input.at<cv::Vec3b>(10, 256)[0], 0);  // border above the image is black
}
