// The annotated sequence format (docs/sequence_format.md): write -> read round
// trip, rejection of foreign files, listing of sequence folders.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "centerpose_track/io/sequence.h"

using namespace centerpose_track;
namespace fs = std::filesystem;

namespace {

fs::path freshDir(const std::string& tag) {
  const fs::path p = fs::temp_directory_path() / ("cpt_seqio_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

Eigen::Isometry3d somePose(double angle, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

Sequence exampleSequence() {
  Sequence s;
  s.name = "seq_0042";
  s.seed = 1234567890123LL;
  s.category = "box";
  s.frame_rate = 29.97;
  s.camera.width = 424;
  s.camera.height = 240;
  s.camera.fx = 301.25;
  s.camera.fy = 302.5;
  s.camera.cx = 211.5;
  s.camera.cy = 119.75;
  s.camera.distortion = {0.1, -0.05, 0.001, -0.002, 0.01};
  for (int i = 0; i < 2; ++i) {
    SequenceObject o;
    o.id = 3 + i;
    o.category = "box";
    o.dimensions_m = Eigen::Vector3d(0.2 + 0.01 * i, 0.3, 0.07);
    o.T_world_object = somePose(0.4 + i, Eigen::Vector3d(0.1 * i, -0.2, 0.15));
    o.symmetry = i == 1 ? ObjectSymmetry::kCube : ObjectSymmetry::kNone;
    s.objects.push_back(o);
  }
  for (int f = 0; f < 3; ++f) {
    SequenceFrame fr;
    fr.index = f;
    fr.image = "images/00000" + std::to_string(f) + ".png";
    fr.stamp = f / s.frame_rate;
    fr.T_world_camera = somePose(0.1 * f + 1.0, Eigen::Vector3d(1.0, 0.5 + f, 0.7));
    FrameObject fo;
    fo.id = 4;
    fo.T_camera_object = somePose(-0.3 * f, Eigen::Vector3d(0.05, 0.02, 0.9 + f));
    for (int k = 0; k < kNumKeypoints; ++k) {
      fo.keypoints_px[k] = Eigen::Vector2d(10.125 * k + f, 7.5 * k - 3.0);
      fo.keypoint_visible[k] = (k + f) % 3 != 0;
    }
    fo.box_px = Eigen::Vector4d(1.5, 2.25, 300.0, 200.125);
    fo.visible_fraction = 0.8125 - 0.1 * f;
    fr.objects.push_back(fo);
    s.frames.push_back(fr);
  }
  return s;
}

}  // namespace

TEST(SequenceIoTest, WriteReadRoundTripKeepsEveryField) {
  const fs::path dir = freshDir("roundtrip");
  const Sequence in = exampleSequence();
  std::string error;
  ASSERT_TRUE(saveSequence(dir.string(), in, &error)) << error;
  Sequence out;
  ASSERT_TRUE(loadSequence(dir.string(), &out, &error)) << error;

  EXPECT_EQ(out.name, in.name);
  EXPECT_EQ(out.seed, in.seed);
  EXPECT_EQ(out.category, in.category);
  EXPECT_DOUBLE_EQ(out.frame_rate, in.frame_rate);
  EXPECT_EQ(out.camera.width, in.camera.width);
  EXPECT_EQ(out.camera.height, in.camera.height);
  EXPECT_DOUBLE_EQ(out.camera.fx, in.camera.fx);
  EXPECT_DOUBLE_EQ(out.camera.fy, in.camera.fy);
  EXPECT_DOUBLE_EQ(out.camera.cx, in.camera.cx);
  EXPECT_DOUBLE_EQ(out.camera.cy, in.camera.cy);
  EXPECT_EQ(out.camera.distortion, in.camera.distortion);
  ASSERT_EQ(out.objects.size(), in.objects.size());
  for (size_t i = 0; i < in.objects.size(); ++i) {
    EXPECT_EQ(out.objects[i].id, in.objects[i].id);
    EXPECT_EQ(out.objects[i].category, in.objects[i].category);
    EXPECT_EQ(out.objects[i].dimensions_m, in.objects[i].dimensions_m);
    EXPECT_TRUE(out.objects[i].T_world_object.isApprox(in.objects[i].T_world_object, 1e-15));
    EXPECT_EQ(out.objects[i].symmetry, in.objects[i].symmetry);
  }
  ASSERT_EQ(out.frames.size(), in.frames.size());
  for (size_t f = 0; f < in.frames.size(); ++f) {
    const SequenceFrame &a = in.frames[f], &b = out.frames[f];
    EXPECT_EQ(b.index, a.index);
    EXPECT_EQ(b.image, a.image);
    EXPECT_DOUBLE_EQ(b.stamp, a.stamp);
    EXPECT_TRUE(b.T_world_camera.isApprox(a.T_world_camera, 1e-15));
    ASSERT_EQ(b.objects.size(), a.objects.size());
    const FrameObject &oa = a.objects[0], &ob = b.objects[0];
    EXPECT_EQ(ob.id, oa.id);
    EXPECT_TRUE(ob.T_camera_object.isApprox(oa.T_camera_object, 1e-15));
    for (int k = 0; k < kNumKeypoints; ++k) {
      EXPECT_EQ(ob.keypoints_px[k], oa.keypoints_px[k]);
      EXPECT_EQ(ob.keypoint_visible[k], oa.keypoint_visible[k]);
    }
    EXPECT_EQ(ob.box_px, oa.box_px);
    EXPECT_DOUBLE_EQ(ob.visible_fraction, oa.visible_fraction);
  }
  EXPECT_EQ(out.object(4), &out.objects[1]);
  EXPECT_EQ(out.object(99), nullptr);
  fs::remove_all(dir);
}

TEST(SequenceIoTest, ForeignDataWithoutSeedReadsBackAsMinusOne) {
  const fs::path dir = freshDir("noseed");
  Sequence in = exampleSequence();
  in.seed = -1;
  std::string error;
  ASSERT_TRUE(saveSequence(dir.string(), in, &error)) << error;
  std::ifstream file(dir / "annotation.json");
  const std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.find("\"seed\""), std::string::npos);
  Sequence out;
  ASSERT_TRUE(loadSequence(dir.string(), &out, &error)) << error;
  EXPECT_EQ(out.seed, -1);
  fs::remove_all(dir);
}

TEST(SequenceIoTest, RejectsMissingOrForeignFiles) {
  const fs::path dir = freshDir("reject");
  Sequence out;
  std::string error;
  EXPECT_FALSE(loadSequence(dir.string(), &out, &error));
  EXPECT_FALSE(error.empty());
  std::ofstream(dir / "annotation.json") << R"({"format": "something/else", "version": 1})";
  error.clear();
  EXPECT_FALSE(loadSequence(dir.string(), &out, &error));
  EXPECT_NE(error.find("not a centerpose_track/sequence"), std::string::npos) << error;
  std::ofstream(dir / "annotation.json") << "{ not json";
  error.clear();
  EXPECT_FALSE(loadSequence(dir.string(), &out, &error));
  EXPECT_FALSE(error.empty());
  fs::remove_all(dir);
}

TEST(SequenceIoTest, ListsSequenceFoldersSortedByName) {
  const fs::path root = freshDir("list");
  const Sequence s = exampleSequence();
  std::string error;
  ASSERT_TRUE(saveSequence((root / "seq_b").string(), s, &error));
  ASSERT_TRUE(saveSequence((root / "seq_a").string(), s, &error));
  fs::create_directories(root / "not_a_sequence");
  const std::vector<std::string> found = listSequences(root.string());
  ASSERT_EQ(found.size(), 2u);
  EXPECT_EQ(fs::path(found[0]).filename(), "seq_a");
  EXPECT_EQ(fs::path(found[1]).filename(), "seq_b");
  // A sequence folder itself lists as itself.
  const std::vector<std::string> self = listSequences((root / "seq_a").string());
  ASSERT_EQ(self.size(), 1u);
  EXPECT_EQ(fs::path(self[0]).filename(), "seq_a");
  EXPECT_TRUE(listSequences((root / "missing").string()).empty());
  fs::remove_all(root);
}
