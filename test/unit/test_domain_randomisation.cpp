// Domain-randomised renders: determinism per seed, ground truth that matches the
// pixels with boxes lying on any face and distractors in the way, distractors
// hiding keypoints, grey frames, the box shapes, the photo library, and the
// renders of before when the option is off. Photos are small fixtures drawn
// here, so the test needs no photo packages.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "centerpose_track/render/distractors.h"
#include "centerpose_track/render/domain_randomisation.h"
#include "centerpose_track/render/ground_truth.h"
#include "centerpose_track/render/packaging.h"
#include "centerpose_track/render/photo_library.h"
#include "centerpose_track/render/rasterizer.h"
#include "centerpose_track/render/scene_renderer.h"
#include "render_testing.h"

using namespace centerpose_track;
using namespace centerpose_track::render;
namespace fs = std::filesystem;

namespace {

// FNV-1a of bytes: a compact fingerprint for the renders-of-before check.
uint64_t fingerprint(const void* data, size_t n, uint64_t h = 1469598103934665603ULL) {
  const unsigned char* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

// Photo fixtures: textured noise (surfaces), gradients with shapes (scenes) and
// discs with alpha (object cut-outs).
std::shared_ptr<PhotoLibrary> fixturePhotos() {
  auto lib = std::make_shared<PhotoLibrary>();
  cv::RNG rng(7);
  for (int i = 0; i < 3; ++i) {
    cv::Mat surface(96, 128, CV_8UC3);
    rng.fill(surface, cv::RNG::UNIFORM, 40 + 30 * i, 160 + 30 * i);
    cv::GaussianBlur(surface, surface, cv::Size(0, 0), 2.0);
    lib->add(PhotoKind::kSurface, surface);
    cv::Mat scene(120, 160, CV_8UC3, cv::Scalar(30 * i, 200 - 40 * i, 90));
    cv::circle(scene, cv::Point(50 + 20 * i, 60), 30, cv::Scalar(250, 40, 40 * i), -1);
    cv::rectangle(scene, cv::Rect(90, 20, 50, 70), cv::Scalar(20, 20, 220), -1);
    lib->add(PhotoKind::kScene, scene);
    cv::Mat object(64, 64, CV_8UC4, cv::Scalar(0, 0, 0, 0));
    cv::circle(object, cv::Point(32, 32), 24, cv::Scalar(40 * i, 180, 255, 255), -1);
    lib->add(PhotoKind::kObject, object);
  }
  return lib;
}

RenderOptions randomisedOptions(int objects) {
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  o.num_objects = objects;
  o.num_frames = 12;
  o.domain.enabled = true;
  o.domain.photos = fixturePhotos();
  return o;
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

TEST(DomainRandomisationTest, OptionsOffGiveTheRendersOfBefore) {
  // Fingerprints of the renderer before domain randomisation existed (same
  // options, seeds 3 and 8, as render_sequences wrote them): the pixels of the
  // flat debug images and the annotation of a textured sequence. The annotation
  // covers every draw up to the camera and the label buffer, the flat images the
  // rasteriser.
  RenderOptions flat;
  flat.width = 96;
  flat.height = 72;
  flat.num_frames = 3;
  flat.num_objects = 3;
  flat.debug_flat = true;
  uint64_t h_flat = 1469598103934665603ULL;
  const SequenceRenderer flat_renderer(flat, 3);
  for (int i = 0; i < 3; ++i) {
    const RenderedFrame f = flat_renderer.render(i);
    h_flat = fingerprint(f.image_bgr.data, f.image_bgr.total() * 3, h_flat);
  }
  RenderOptions textured;
  textured.width = 96;
  textured.height = 72;
  textured.num_frames = 3;
  const fs::path dir = fs::temp_directory_path() / ("cpt_dr_off_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  std::string error;
  ASSERT_TRUE(renderSequenceToFolder(textured, 8, dir.string(), "seq_0000", WriteOptions(), nullptr, &error)) << error;
  const std::string json = readFile(dir / "annotation.json");
  const uint64_t h_json = fingerprint(json.data(), json.size());
  EXPECT_EQ(h_flat, 0x48861e98995d1a40ULL) << std::hex << h_flat;
  EXPECT_EQ(h_json, 0x23ec5a741991af17ULL) << std::hex << h_json;

  // Domain options other than the switch change nothing while it is off.
  RenderOptions off = textured;
  off.domain = randomisedOptions(2).domain;
  off.domain.enabled = false;
  off.domain.grey_probability = 1.0;
  const SequenceRenderer a(textured, 8), b(off, 8);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(cv::norm(a.render(i).image_bgr, b.render(i).image_bgr, cv::NORM_INF), 0.0);
  fs::remove_all(dir);
}

TEST(DomainRandomisationTest, SameSeedGivesIdenticalBytes) {
  RenderOptions o = randomisedOptions(2);
  o.num_frames = 3;
  o.sensor_noise = true;
  o.motion_blur = true;
  const fs::path root = fs::temp_directory_path() / ("cpt_dr_det_" + std::to_string(::getpid()));
  fs::remove_all(root);
  std::string error;
  ASSERT_TRUE(renderSequenceToFolder(o, 31, (root / "a").string(), "a", WriteOptions(), nullptr, &error)) << error;
  o.domain.photos = fixturePhotos();  // a fresh library with the same photos
  ASSERT_TRUE(renderSequenceToFolder(o, 31, (root / "b").string(), "a", WriteOptions(), nullptr, &error)) << error;
  ASSERT_TRUE(renderSequenceToFolder(o, 32, (root / "c").string(), "a", WriteOptions(), nullptr, &error)) << error;
  EXPECT_EQ(readFile(root / "a/annotation.json"), readFile(root / "b/annotation.json"));
  EXPECT_NE(readFile(root / "a/annotation.json"), readFile(root / "c/annotation.json"));
  for (int i = 0; i < 3; ++i) {
    const std::string name = "images/00000" + std::to_string(i) + ".png";
    EXPECT_EQ(readFile(root / "a" / name), readFile(root / "b" / name)) << name;
    EXPECT_NE(readFile(root / "a" / name), readFile(root / "c" / name)) << name;
  }
  // A frame does not depend on the frames rendered before it.
  const SequenceRenderer renderer(o, 31);
  const cv::Mat late = renderer.render(2).image_bgr;
  renderer.render(0);
  EXPECT_EQ(cv::norm(late, renderer.render(2).image_bgr, cv::NORM_INF), 0.0);
  fs::remove_all(root);
}

// Flat debug colours with the randomised shapes, lying poses, framing and
// distractors: every unoccluded face centre shows its face's colour, every
// visible corner touches its object's pixels.
TEST(DomainRandomisationTest, GroundTruthMatchesThePixelsOfLyingBoxes) {
  PixelAgreement agreement;
  int lying = 0;
  for (uint64_t seed = 40; seed < 46; ++seed) {
    RenderOptions o = randomisedOptions(3);
    o.width = 320;
    o.height = 240;
    o.debug_flat = true;
    o.domain.lying_probability = 1.0;
    const SequenceRenderer renderer(o, seed);
    const Scene& scene = renderer.scene();
    const CameraIntrinsics& cam = renderer.header().camera;
    for (const SceneObject& obj : scene.objects)
      lying += std::abs(obj.T_world_object.linear().col(1).z()) < 0.5;  // object y not vertical
    for (int index = 0; index < 12; index += 4) {
      const RenderedFrame frame = renderer.render(index);
      const Eigen::Isometry3d T_camera_world = frame.annotation.T_world_camera.inverse();
      for (const FrameObject& fo : frame.annotation.objects) {
        const int i = fo.id;
        const SceneObject& obj = scene.objects[i];
        // The box rests on the plane z = 0.
        double min_z = 1e9;
        for (const Eigen::Vector3d& k : cuboidKeypoints(obj.dimensions_m)) min_z = std::min(min_z, (obj.T_world_object * k).z());
        EXPECT_NEAR(min_z, 0.0, 1e-9);
        const auto occluded = [&](const Eigen::Vector3d& centre) {
          for (size_t j = 0; j < scene.objects.size(); ++j)
            if (int(j) != i && segmentHitsCuboid(centre, T_camera_world * scene.objects[j].T_world_object,
                                                 scene.objects[j].dimensions_m))
              return true;
          for (const Distractor& d : scene.distractors)
            for (const TexturedQuad& df : d.faces)
              if (segmentHitsFace(centre, df, T_camera_world)) return true;
          return false;
        };
        checkObjectAgainstPixels(frame, fo, obj, cam, occluded,
                                 "seed " + std::to_string(seed) + " frame " + std::to_string(index), &agreement);
      }
    }
  }
  const int faces_checked = agreement.faces_checked, corners_checked = agreement.corners_checked,
            corners_missed = agreement.corners_missed;
  EXPECT_GT(lying, 8);
  EXPECT_GT(faces_checked, 20);
  EXPECT_GT(corners_checked, 40);
  EXPECT_LE(corners_missed, corners_checked / 30 + 1) << corners_missed << " of " << corners_checked;
}

TEST(DomainRandomisationTest, RestingRotationPutsTheChosenAxisUp) {
  const Eigen::Vector3d axes[6] = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                   -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
  for (int up = 0; up < 6; ++up) {
    const Eigen::Matrix3d R = restingRotation(up, 0.7);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_LT((R * axes[up] - Eigen::Vector3d::UnitZ()).norm(), 1e-12) << "up " << up;
  }
  // Upright (+y up) is the pose of the renders of before.
  const Eigen::Matrix3d R = restingRotation(2, 0.7);
  EXPECT_LT((R.col(0) - Eigen::Vector3d(std::cos(0.7), std::sin(0.7), 0)).norm(), 1e-12);
}

// A distractor between the camera and a box hides its keypoints (ground truth)
// and its pixels (visible fraction), and carries no object label.
TEST(DomainRandomisationTest, DistractorsOcclude) {
  Scene scene;
  SceneObject box;
  box.dimensions_m = Eigen::Vector3d(0.2, 0.2, 0.2);
  box.T_world_object.translation() = Eigen::Vector3d(0, 0, 1.0);  // camera frame = world frame
  box.faces = boxFaceGeometry(box.dimensions_m);
  for (int f = 0; f < 6; ++f) box.faces[f].label = uint16_t(1 + f);
  scene.objects.push_back(box);
  // A sheet (two triangles) at 0.6 m covering the left half of the box.
  Distractor sheet;
  sheet.kind = "slab";
  TexturedQuad t;
  t.triangle = true;
  t.label = kDistractorLabel;
  t.origin = Eigen::Vector3d(-0.5, -0.5, 0.6);
  t.u_axis = Eigen::Vector3d(0.5, 0, 0);  // normal v x u = -z: towards the camera
  t.v_axis = Eigen::Vector3d(0, 1.0, 0);
  sheet.faces.push_back(t);
  TexturedQuad t2 = t;
  t2.origin = Eigen::Vector3d(0.0, 0.5, 0.6);
  t2.u_axis = Eigen::Vector3d(-0.5, 0, 0);
  t2.v_axis = Eigen::Vector3d(0, -1.0, 0);
  sheet.faces.push_back(t2);
  const CameraIntrinsics cam = CameraIntrinsics::pinhole(160, 120, 150, 79.5, 59.5);
  const Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  auto annotate = [&](bool with_sheet) {
    if (with_sheet) scene.distractors = {sheet};
    else scene.distractors.clear();
    Rasterizer r;
    r.begin(cam, cv::Scalar(0, 0, 0));
    for (const TexturedQuad& q : scene.objects[0].faces) r.drawQuad(q, box.T_world_object, true);
    for (const Distractor& d : scene.distractors)
      for (const TexturedQuad& q : d.faces) r.drawQuad(q, Eigen::Isometry3d::Identity(), true);
    EXPECT_EQ(r.labels().at<uint16_t>(60, 60) == kDistractorLabel, with_sheet);  // left of the centre
    EXPECT_EQ(labelObjectIndex(kDistractorLabel), -1);
    return annotateFrame(scene, cam, T_world_camera, r.labels(), 1);
  };
  const std::vector<FrameObject> clear = annotate(false), hidden = annotate(true);
  ASSERT_EQ(clear.size(), 1u);
  ASSERT_EQ(hidden.size(), 1u);
  EXPECT_GT(clear[0].visible_fraction, 0.99);
  EXPECT_NEAR(hidden[0].visible_fraction, 0.5, 0.05);
  // The camera sees the box's -z face: its left corners (x < 0) are behind the
  // sheet, its right ones are not.
  for (int k = 1; k < kNumKeypoints; ++k) {
    if (!clear[0].keypoint_visible[k]) continue;
    const bool left = kKeypointSigns[k][0] < 0;
    EXPECT_EQ(hidden[0].keypoint_visible[k], !left) << "keypoint " << k;
  }
  EXPECT_TRUE(segmentHitsFace(Eigen::Vector3d(-0.1, 0, 2.0), t, Eigen::Isometry3d::Identity()) ||
              segmentHitsFace(Eigen::Vector3d(-0.1, 0, 2.0), t2, Eigen::Isometry3d::Identity()));
  EXPECT_FALSE(segmentHitsFace(Eigen::Vector3d(0.1, 0, 2.0), t, Eigen::Isometry3d::Identity()));
  EXPECT_FALSE(segmentHitsFace(Eigen::Vector3d(-0.2, 0.4, 1.0), t, Eigen::Isometry3d::Identity()));  // the other half
  EXPECT_FALSE(segmentHitsFace(Eigen::Vector3d(-0.1, 0, 0.5), t, Eigen::Isometry3d::Identity()));  // ends before it
}

TEST(DomainRandomisationTest, RandomisedScenesHaveDistractorsThatHideKeypoints) {
  int hidden_by_distractors = 0, distractors = 0;
  for (uint64_t seed = 0; seed < 8; ++seed) {
    RenderOptions o = randomisedOptions(2);
    o.debug_flat = true;
    o.domain.min_distractors = 4;
    const SequenceRenderer renderer(o, seed);
    distractors += int(renderer.scene().distractors.size());
    Scene bare = renderer.scene();
    bare.distractors.clear();
    for (int index = 0; index < 12; index += 3) {
      const RenderedFrame frame = renderer.render(index);
      const auto without = annotateFrame(bare, renderer.header().camera, frame.annotation.T_world_camera, frame.labels, 1);
      ASSERT_EQ(without.size(), frame.annotation.objects.size());
      for (size_t i = 0; i < without.size(); ++i)
        for (int k = 0; k < kNumKeypoints; ++k) {
          EXPECT_FALSE(frame.annotation.objects[i].keypoint_visible[k] && !without[i].keypoint_visible[k]);
          hidden_by_distractors += without[i].keypoint_visible[k] && !frame.annotation.objects[i].keypoint_visible[k];
        }
    }
  }
  EXPECT_GE(distractors, 8 * 3);
  EXPECT_GT(hidden_by_distractors, 0);
}

TEST(DomainRandomisationTest, GreyFramesAreGrey) {
  RenderOptions o = randomisedOptions(2);
  o.num_frames = 2;
  o.sensor_noise = true;
  o.domain.grey_probability = 1.0;
  const cv::Mat grey = SequenceRenderer(o, 5).render(1).image_bgr;
  std::vector<cv::Mat> ch;
  cv::split(grey, ch);
  EXPECT_EQ(cv::norm(ch[0], ch[1], cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(ch[0], ch[2], cv::NORM_INF), 0.0);
  o.domain.grey_probability = 0.0;
  const cv::Mat colour = SequenceRenderer(o, 5).render(1).image_bgr;
  cv::split(colour, ch);
  EXPECT_GT(cv::norm(ch[0], ch[2], cv::NORM_L1), 0.0);
}

TEST(DomainRandomisationTest, BoxShapesRangeFromCubesToTraysAndLongBoxes) {
  Rng rng(3);
  int cubes = 0, trays = 0, long_boxes = 0;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector3d d = sampleRandomisedDimensions(rng);
    EXPECT_GE(d.minCoeff(), 0.03 - 1e-12);
    EXPECT_LE(d.maxCoeff(), 0.6 + 1e-12);
    EXPECT_LE(d.maxCoeff() / d.minCoeff(), 6.0 + 1e-9);
    std::sort(d.data(), d.data() + 3);
    cubes += d[2] / d[0] < 1.3;
    trays += d[0] / d[1] < 0.3 && d[2] / d[1] < 1.5;   // one short side
    long_boxes += d[2] / d[1] > 3.0 && d[1] / d[0] < 1.5;  // one long side
  }
  EXPECT_GT(cubes, 20);
  EXPECT_GT(trays, 20);
  EXPECT_GT(long_boxes, 20);
}

TEST(DomainRandomisationTest, PhotoLibraryReadsItsListAndSamples) {
  const fs::path dir = fs::temp_directory_path() / ("cpt_dr_photos_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "surface");
  fs::create_directories(dir / "object");
  cv::Mat s(50, 80, CV_8UC3, cv::Scalar(10, 200, 30));
  cv::Mat obj(40, 20, CV_8UC4, cv::Scalar(0, 0, 255, 255));
  ASSERT_TRUE(cv::imwrite((dir / "surface/a.png").string(), s));
  ASSERT_TRUE(cv::imwrite((dir / "object/b.png").string(), obj));
  std::ofstream(dir / "photos.txt") << "# kind path\nobject object/b.png\nsurface surface/a.png\n";
  std::string error;
  const auto lib = PhotoLibrary::load(dir.string(), &error);
  ASSERT_TRUE(lib) << error;
  EXPECT_EQ(lib->count(PhotoKind::kSurface), 1u);
  EXPECT_EQ(lib->count(PhotoKind::kObject), 1u);
  EXPECT_EQ(lib->count(PhotoKind::kScene), 0u);
  Rng rng(1);
  const cv::Mat crop = lib->sample(PhotoKind::kSurface, cv::Size(33, 17), rng);
  ASSERT_EQ(crop.size(), cv::Size(33, 17));
  EXPECT_EQ(crop.at<cv::Vec3b>(8, 16), cv::Vec3b(10, 200, 30));
  const cv::Mat cut = lib->sample(PhotoKind::kObject, cv::Size(30, 30), rng);
  ASSERT_EQ(cut.type(), CV_8UC4);
  EXPECT_EQ(cut.at<cv::Vec4b>(15, 15)[3], 255);  // the cut-out, centred
  EXPECT_EQ(cut.at<cv::Vec4b>(15, 1)[3], 0);     // transparent beside it (aspect kept)
  EXPECT_TRUE(lib->sample(PhotoKind::kScene, cv::Size(10, 10), rng).empty());
  std::ofstream(dir / "photos.txt") << "surface surface/missing.png\n";
  EXPECT_FALSE(PhotoLibrary::load(dir.string(), &error));
  EXPECT_NE(error.find("missing"), std::string::npos);
  fs::remove_all(dir);
}

// The packaging design is drawn on the unfolded box: across a fold (front to
// right side, top to front) the print continues, between faces that do not
// meet it does not.
TEST(DomainRandomisationTest, PackagingPrintRunsOverTheFolds) {
  const auto photos = fixturePhotos();
  double across_fold = 0, apart = 0;
  for (uint64_t seed = 0; seed < 30; ++seed) {
    Rng rng(seed);
    const std::vector<cv::Mat> f = makePackagingTextures(Eigen::Vector3d(0.2, 0.3, 0.1), 600, photos.get(), rng);
    ASSERT_EQ(f.size(), 6u);
    const cv::Mat &front = f[0], &right = f[2], &left = f[3], &top = f[4];
    EXPECT_EQ(front.rows, right.rows);
    EXPECT_EQ(front.cols, top.cols);
    // One column / row in from the 1-texel fold line on each side.
    auto diff = [](const cv::Mat& a, const cv::Mat& b) {
      cv::Mat d;
      cv::absdiff(a, b, d);
      return cv::mean(d)[0] + cv::mean(d)[1] + cv::mean(d)[2];
    };
    across_fold += diff(front.col(front.cols - 2), right.col(1)) + diff(top.row(top.rows - 2), front.row(1));
    apart += diff(front.col(front.cols - 2), left.col(1)) + diff(top.row(1), front.row(1));
  }
  EXPECT_LT(across_fold, 0.5 * apart) << across_fold << " vs " << apart;
}
