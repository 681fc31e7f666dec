// The synthetic sequence renderer (issue 3): the rasteriser's depth order and
// perspective-correct texturing, ground truth that matches the pixels, PnP on
// the ground-truth keypoints, visible fractions, and determinism per seed.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include <opencv2/imgproc.hpp>

#include "centerpose_track/core/cuboid_pnp.h"
#include "centerpose_track/render/camera_effects.h"
#include "centerpose_track/render/ground_truth.h"
#include "centerpose_track/render/rasterizer.h"
#include "centerpose_track/render/scene_renderer.h"
#include "render_testing.h"

using namespace centerpose_track;
using namespace centerpose_track::render;
namespace fs = std::filesystem;

namespace {

CameraIntrinsics smallCamera() { return CameraIntrinsics::pinhole(160, 120, 150, 79.5, 59.5); }

// A quad facing the camera (normal -z) at depth z, covering x, y in [-s, s].
TexturedQuad facingQuad(double z, double s, cv::Vec3b colour, uint16_t label) {
  TexturedQuad q;
  q.origin = Eigen::Vector3d(-s, -s, z);
  q.u_axis = Eigen::Vector3d(2 * s, 0, 0);
  q.v_axis = Eigen::Vector3d(0, 2 * s, 0);
  q.flat_bgr = colour;
  q.label = label;
  return q;
}

RenderOptions flatOptions(int objects) {
  RenderOptions o;
  o.width = 320;
  o.height = 240;
  o.num_objects = objects;
  o.num_frames = 30;
  o.debug_flat = true;
  return o;
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

// A close-up's centre near the camera plane once asked for a 10^5 px streak
// (52 GB of kernel); the streak is capped at a share of the frame instead.
TEST(CameraEffectsTest, MotionBlurStreakIsCappedAtAShareOfTheFrame) {
  auto dot = [] {
    cv::Mat image = cv::Mat::zeros(80, 200, CV_8UC3);
    image.at<cv::Vec3b>(40, 100) = cv::Vec3b(255, 255, 255);
    return image;
  };
  auto streak_px = [](const cv::Mat& image) {
    cv::Mat grey, lit;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    cv::findNonZero(grey, lit);
    return cv::boundingRect(lit);
  };
  const double cap_px = kMaxMotionBlurFraction * 200;  // 10 px
  cv::Mat huge = dot(), at_cap = dot(), short_one = dot();
  applyMotionBlur(huge, 1e6, 0.0);
  applyMotionBlur(at_cap, cap_px, 0.0);
  applyMotionBlur(short_one, 4.0, 0.0);
  EXPECT_EQ(cv::norm(huge, at_cap, cv::NORM_INF), 0.0);  // the same streak as one at the cap
  EXPECT_LE(streak_px(huge).width, int(cap_px) + 3);
  EXPECT_GE(streak_px(huge).width, int(cap_px) - 1);
  EXPECT_EQ(streak_px(huge).height, 1);
  EXPECT_LT(streak_px(short_one).width, streak_px(huge).width);  // below the cap, unchanged
}

TEST(RasterizerTest, NearerQuadWinsInAnyDrawOrder) {
  const CameraIntrinsics cam = smallCamera();
  const TexturedQuad near_quad = facingQuad(1.0, 0.1, cv::Vec3b(0, 0, 255), 1);
  const TexturedQuad far_quad = facingQuad(2.0, 0.5, cv::Vec3b(0, 255, 0), 2);
  for (int order = 0; order < 2; ++order) {
    Rasterizer r;
    r.begin(cam, cv::Scalar(0, 0, 0));
    if (order == 0) {
      r.drawQuad(near_quad, Eigen::Isometry3d::Identity());
      r.drawQuad(far_quad, Eigen::Isometry3d::Identity());
    } else {
      r.drawQuad(far_quad, Eigen::Isometry3d::Identity());
      r.drawQuad(near_quad, Eigen::Isometry3d::Identity());
    }
    EXPECT_EQ(r.image().at<cv::Vec3b>(60, 80), cv::Vec3b(0, 0, 255)) << "order " << order;
    EXPECT_EQ(r.labels().at<uint16_t>(60, 80), 1);
    EXPECT_NEAR(r.inverseDepth().at<float>(60, 80), 1.0f, 1e-5);
    // Outside the near quad (x = 0.3 m at 2 m depth -> 22 px right) the far one shows.
    EXPECT_EQ(r.image().at<cv::Vec3b>(60, 80 + 30), cv::Vec3b(0, 255, 0));
    EXPECT_EQ(r.image().at<cv::Vec3b>(2, 2), cv::Vec3b(0, 0, 0));  // nothing there
  }
}

TEST(RasterizerTest, BackFacesAreCulled) {
  Rasterizer r;
  r.begin(smallCamera(), cv::Scalar(0, 0, 0));
  TexturedQuad q = facingQuad(1.0, 0.2, cv::Vec3b(255, 255, 255), 7);
  std::swap(q.u_axis, q.v_axis);  // normal now points away from the camera
  r.drawQuad(q, Eigen::Isometry3d::Identity());
  EXPECT_EQ(cv::countNonZero(r.labels()), 0);
}

TEST(RasterizerTest, TextureMappingIsPerspectiveCorrect) {
  // Ten vertical stripes of distinct colours on a strongly slanted quad: the
  // pixel where a stripe's 3D centre projects must show that stripe.
  cv::Mat tex(20, 200, CV_8UC3);
  for (int k = 0; k < 10; ++k) tex(cv::Rect(20 * k, 0, 20, 20)).setTo(cv::Scalar(25 * k, 255 - 25 * k, 100));
  TexturedQuad q;
  q.origin = Eigen::Vector3d(-0.4, -0.1, 0.6);
  q.u_axis = Eigen::Vector3d(0.8, 0.0, 1.8);  // from 0.6 m to 2.4 m deep
  q.v_axis = Eigen::Vector3d(0.0, 0.2, 0.0);
  q.texture = std::make_shared<TexturePyramid>(tex, 1);
  q.texel_rect = cv::Rect2d(0, 0, 200, 20);
  const CameraIntrinsics cam = smallCamera();
  Rasterizer r;
  r.begin(cam, cv::Scalar(0, 0, 0));
  r.drawQuad(q, Eigen::Isometry3d::Identity());
  int checked = 0;
  for (int k = 0; k < 10; ++k) {
    const Eigen::Vector3d p = q.origin + (0.1 * k + 0.05) * q.u_axis + 0.5 * q.v_axis;
    Eigen::Vector2d px;
    ASSERT_TRUE(cam.project(p, &px));
    const cv::Vec3b got = r.image().at<cv::Vec3b>(int(std::lround(px.y())), int(std::lround(px.x())));
    EXPECT_NEAR(got[0], 25 * k, 26) << "stripe " << k;
    EXPECT_NEAR(got[1], 255 - 25 * k, 26) << "stripe " << k;
    ++checked;
  }
  EXPECT_EQ(checked, 10);
}

TEST(GroundTruthTest, CornerVisibilityFollowsFaceOrientation) {
  const Eigen::Vector3d dims(0.2, 0.3, 0.1);
  Eigen::Isometry3d T_camera_object = Eigen::Isometry3d::Identity();
  // Camera on the object's +z axis, looking at its front face only.
  T_camera_object.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T_camera_object.translation() = Eigen::Vector3d(0, 0, 1.0);
  for (int k = 1; k <= 8; ++k)
    EXPECT_EQ(cornerFacesCamera(k, T_camera_object, dims), kKeypointSigns[k][2] > 0) << "corner " << k;
  // A box between the camera and a point hides it; one beside the ray does not.
  Eigen::Isometry3d T_camera_blocker = Eigen::Isometry3d::Identity();
  T_camera_blocker.translation() = Eigen::Vector3d(0, 0, 0.5);
  EXPECT_TRUE(segmentHitsCuboid(Eigen::Vector3d(0, 0, 1.0), T_camera_blocker, dims));
  T_camera_blocker.translation() = Eigen::Vector3d(0.5, 0, 0.5);
  EXPECT_FALSE(segmentHitsCuboid(Eigen::Vector3d(0, 0, 1.0), T_camera_blocker, dims));
  // A box behind the point does not hide it.
  T_camera_blocker.translation() = Eigen::Vector3d(0, 0, 1.5);
  EXPECT_FALSE(segmentHitsCuboid(Eigen::Vector3d(0, 0, 1.0), T_camera_blocker, dims));
}

// (a) The annotation lands on the rendered object: in the debug render, every
// unoccluded front face shows its colour at its projected centre, and every
// visible corner keypoint touches a pixel of its object.
TEST(RendererTest, KeypointsAndFacesLandOnTheRenderedObject) {
  const SequenceRenderer renderer(flatOptions(3), 11);
  const Scene& scene = renderer.scene();
  const CameraIntrinsics& cam = renderer.header().camera;
  PixelAgreement agreement;
  for (int index = 0; index < 30; index += 2) {
    const RenderedFrame frame = renderer.render(index);
    const Eigen::Isometry3d T_camera_world = frame.annotation.T_world_camera.inverse();
    for (const FrameObject& fo : frame.annotation.objects) {
      const auto occluded = [&](const Eigen::Vector3d& centre) {
        for (size_t j = 0; j < scene.objects.size(); ++j)
          if (int(j) != fo.id &&
              segmentHitsCuboid(centre, T_camera_world * scene.objects[j].T_world_object, scene.objects[j].dimensions_m))
            return true;
        return false;
      };
      // A corner exactly on another object's silhouette may have no pixel of
      // its own next to it: a few such sub-pixel cases are allowed below.
      checkObjectAgainstPixels(frame, fo, scene.objects[fo.id], cam, occluded, "frame " + std::to_string(index),
                               &agreement);
    }
  }
  const int faces_checked = agreement.faces_checked, corners_checked = agreement.corners_checked,
            corners_missed = agreement.corners_missed;
  EXPECT_GT(faces_checked, 30);
  EXPECT_GT(corners_checked, 60);
  EXPECT_LE(corners_missed, corners_checked / 30) << corners_missed << " of " << corners_checked;
}

// (b) PnP on the ground-truth keypoints with the relative cuboid recovers the
// ground-truth pose (translation in units of the height).
TEST(RendererTest, PnPOnGroundTruthKeypointsRecoversThePose) {
  RenderOptions o = flatOptions(2);
  o.debug_flat = false;
  o.distortion = {0.05, -0.02, 0.0, 0.0, 0.0};
  const SequenceRenderer renderer(o, 5);
  const CuboidPnP pnp;
  int solved = 0;
  for (int index = 0; index < 30; index += 5) {
    const RenderedFrame frame = renderer.render(index);
    for (const FrameObject& fo : frame.annotation.objects) {
      const Eigen::Vector3d dims = renderer.header().object(fo.id)->dimensions_m;
      CornerArray corners, sigmas;
      CornerMask use;
      for (int k = 0; k < kNumCorners; ++k) {
        corners[k] = fo.keypoints_px[k + 1];
        sigmas[k] = Eigen::Vector2d(1, 1);
        use[k] = true;
      }
      const CuboidPose pose = pnp.solve(corners, sigmas, use, relativeDimensions(dims), renderer.header().camera);
      ASSERT_TRUE(pose.valid);
      const Eigen::Matrix3d dR = pose.T_camera_object.linear().transpose() * fo.T_camera_object.linear();
      EXPECT_LT(Eigen::AngleAxisd(dR).angle(), 1e-4);
      EXPECT_LT((pose.T_camera_object.translation() * dims.y() - fo.T_camera_object.translation()).norm(), 1e-4);
      EXPECT_LT(pose.reprojection_error_px, 1e-3);
      ++solved;
    }
  }
  EXPECT_GT(solved, 6);
}

TEST(RendererTest, LoneObjectInsideTheImageIsFullyVisible) {
  RenderOptions o = flatOptions(1);
  o.static_camera = true;
  int inside = 0;
  for (uint64_t seed = 0; seed < 16; ++seed) {
    const SequenceRenderer renderer(o, seed);
    const RenderedFrame frame = renderer.render(0);
    ASSERT_EQ(frame.annotation.objects.size(), 1u);
    const FrameObject& fo = frame.annotation.objects[0];
    bool all_in = true;
    for (int k = 1; k < kNumKeypoints; ++k)
      all_in &= fo.keypoints_px[k].x() > 0 && fo.keypoints_px[k].y() > 0 && fo.keypoints_px[k].x() < o.width - 1 &&
                fo.keypoints_px[k].y() < o.height - 1;
    if (!all_in) continue;
    ++inside;
    EXPECT_GT(fo.visible_fraction, 0.93) << "seed " << seed;
    EXPECT_TRUE(fo.keypoint_visible[0]);
    int visible_corners = 0;
    for (int k = 1; k < kNumKeypoints; ++k) visible_corners += fo.keypoint_visible[k];
    EXPECT_GE(visible_corners, 4);  // a box seen from outside shows 4 to 7 corners
    EXPECT_LE(visible_corners, 7);
  }
  EXPECT_GT(inside, 2);
}

TEST(RendererTest, CameraKeepsTheObjectsInView) {
  RenderOptions o = flatOptions(2);
  o.num_frames = 300;
  const SequenceRenderer renderer(o, 3);
  const CameraIntrinsics& cam = renderer.header().camera;
  for (int index = 0; index < 300; index += 10) {
    const Eigen::Isometry3d T = renderer.trajectory().T_world_camera(index / o.frame_rate);
    Eigen::Vector2d px;
    ASSERT_TRUE(cam.project(T.inverse() * renderer.scene().centre_world, &px));
    EXPECT_NEAR(px.x(), cam.cx, 0.3 * cam.width) << "frame " << index;
    EXPECT_NEAR(px.y(), cam.cy, 0.3 * cam.height) << "frame " << index;
    EXPECT_GT(T.translation().z(), 0.0);
    // Optical axis (camera z) points down towards the objects, image y points down.
    EXPECT_LT(T.linear().col(1).z(), 0.0);
  }
}

// (c) The same seed gives byte-identical images and JSON; another seed does not.
TEST(RendererTest, SameSeedGivesIdenticalOutputAndOtherSeedDoesNot) {
  RenderOptions o;
  o.width = 96;
  o.height = 72;
  o.num_frames = 3;
  o.num_objects = 2;
  o.motion_blur = true;
  o.sensor_noise = true;
  const fs::path root = fs::temp_directory_path() / ("cpt_render_det_" + std::to_string(::getpid()));
  fs::remove_all(root);
  std::string error;
  WriteOptions w;
  ASSERT_TRUE(renderSequenceToFolder(o, 21, (root / "a").string(), "a", w, nullptr, &error)) << error;
  ASSERT_TRUE(renderSequenceToFolder(o, 21, (root / "b").string(), "a", w, nullptr, &error)) << error;
  ASSERT_TRUE(renderSequenceToFolder(o, 22, (root / "c").string(), "a", w, nullptr, &error)) << error;
  EXPECT_EQ(readFile(root / "a/annotation.json"), readFile(root / "b/annotation.json"));
  EXPECT_NE(readFile(root / "a/annotation.json"), readFile(root / "c/annotation.json"));
  for (int i = 0; i < 3; ++i) {
    const std::string name = "images/00000" + std::to_string(i) + ".png";
    const std::string a = readFile(root / "a" / name);
    ASSERT_FALSE(a.empty());
    EXPECT_EQ(a, readFile(root / "b" / name)) << name;
    EXPECT_NE(a, readFile(root / "c" / name)) << name;
  }
  // A frame does not depend on which frames were rendered before it.
  const SequenceRenderer renderer(o, 21);
  const cv::Mat late = renderer.render(2).image_bgr;
  const cv::Mat again = SequenceRenderer(o, 21).render(2).image_bgr;
  renderer.render(0);
  EXPECT_EQ(cv::norm(late, again, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(late, renderer.render(2).image_bgr, cv::NORM_INF), 0.0);
  fs::remove_all(root);
}

// One seed is one scene at any size (issue 20's resolution tests compare the
// same scene at 320 x 240 and 1280 x 720): not only its geometry but its
// textures, light and camera. Texture sizes follow the rendered resolution, so
// each texture draws from its own sub-stream; when they drew from the scene's,
// every later draw (the second box's print, the floor, the exposure) differed
// with the size, and a 1280 x 960 frame halved twice was another picture than
// the 320 x 240 one (mean difference 26-91 grey levels; now at most 7).
TEST(RendererTest, OneSeedLooksTheSameAtAnySize) {
  for (const bool randomised : {false, true}) {
    RenderOptions small;
    small.width = 320;
    small.height = 240;
    small.num_frames = 4;
    small.num_objects = 2;
    small.domain.enabled = randomised;
    RenderOptions large = small;
    large.width = 1280;
    large.height = 960;
    for (const uint64_t seed : {11u, 12u, 13u}) {
      const SequenceRenderer a(small, seed), b(large, seed);
      for (const int index : {0, 3}) {
        const cv::Mat image_small = a.render(index).image_bgr;
        cv::Mat image_large = b.render(index).image_bgr;
        cv::pyrDown(image_large, image_large);
        cv::pyrDown(image_large, image_large);
        ASSERT_EQ(image_large.size(), image_small.size());
        cv::Mat difference;
        cv::absdiff(image_small, image_large, difference);
        const cv::Scalar mean_difference = cv::mean(difference);
        const cv::Scalar mean_small = cv::mean(image_small), mean_large = cv::mean(image_large);
        const std::string where = std::string(randomised ? "randomised" : "textured") + " seed " +
                                  std::to_string(seed) + " frame " + std::to_string(index);
        for (int c = 0; c < 3; ++c) {
          // Texel detail and aliasing differ; the picture does not.
          EXPECT_LT(mean_difference[c], 12.0) << where << " channel " << c;
          EXPECT_NEAR(mean_small[c], mean_large[c], 6.0) << where << " channel " << c;
        }
      }
    }
  }
}

TEST(RendererTest, RenderedSequenceReadsBackWithItsImages) {
  RenderOptions o;
  o.width = 64;
  o.height = 48;
  o.num_frames = 4;
  const fs::path dir = fs::temp_directory_path() / ("cpt_render_rb_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  std::string error;
  WriteOptions w;
  w.jpeg = true;
  ASSERT_TRUE(renderSequenceToFolder(o, 4, dir.string(), "rb", w, nullptr, &error)) << error;
  Sequence s;
  ASSERT_TRUE(loadSequence(dir.string(), &s, &error)) << error;
  EXPECT_EQ(s.name, "rb");
  EXPECT_EQ(s.seed, 4);
  ASSERT_EQ(s.frames.size(), 4u);
  ASSERT_EQ(s.objects.size(), 2u);
  for (const SequenceFrame& f : s.frames) {
    EXPECT_TRUE(fs::exists(dir / f.image)) << f.image;
    EXPECT_EQ(fs::path(f.image).extension(), ".jpg");
    EXPECT_DOUBLE_EQ(f.stamp, f.index / 30.0);
    for (const FrameObject& fo : f.objects) {
      // T_camera_object is consistent with the world poses.
      const Eigen::Isometry3d expected = f.T_world_camera.inverse() * s.object(fo.id)->T_world_object;
      EXPECT_TRUE(fo.T_camera_object.isApprox(expected, 1e-9));
      EXPECT_LE(fo.box_px[0], fo.box_px[2]);
      EXPECT_LE(fo.box_px[3], o.height - 1.0);
    }
  }
  fs::remove_all(dir);
}
