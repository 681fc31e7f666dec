// Decoder (SPEC section 2): decode(encode(gt)) round trips, heatmap-corner std
// orientation, plain CenterPose heads, non-finite heads, top-K and soft-NMS.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "centerpose_track/core/camera.h"
#include "centerpose_track/core/decoder.h"
#include "centerpose_track/core/head_encoder.h"

using namespace centerpose_track;

namespace {

CameraIntrinsics makeCamera(int w, int h) {
  CameraIntrinsics cam;
  cam.width = w;
  cam.height = h;
  cam.fx = cam.fy = 0.9 * w;
  cam.cx = 0.5 * w;
  cam.cy = 0.5 * h;
  return cam;
}

// A cuboid at (x, y, z) metres in the camera frame, rotated about the camera
// axes, projected into the image.
EncoderObject cuboidObject(const CameraIntrinsics& cam, int id, const Eigen::Vector3d& t,
                           const Eigen::Vector3d& rpy, const Eigen::Vector3d& dims_m) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX())).toRotationMatrix();
  T.translation() = t;
  EncoderObject o;
  o.id = id;
  o.dimensions_m = dims_m;
  EXPECT_TRUE(projectCuboid(cam, T, dims_m, &o.keypoints_px));
  return o;
}

// Three well-separated cuboids, one partly outside the image.
std::vector<EncoderObject> scene(const CameraIntrinsics& cam, double shift_m) {
  return {cuboidObject(cam, 1, {-0.45 + shift_m, -0.1, 2.5}, {0.3, 0.5, 0.1}, {0.3, 0.4, 0.25}),
          cuboidObject(cam, 2, {0.5, 0.25 + shift_m, 3.0}, {-0.2, 1.1, 0.0}, {0.5, 0.3, 0.4}),
          cuboidObject(cam, 3, {-1.3 - shift_m, 0.5, 2.2}, {0.1, -0.6, 0.2}, {0.3, 0.3, 0.5})};
}

const Detection* nearest(const std::vector<Detection>& dets, const EncoderObject& o) {
  Eigen::Vector2d lo = o.keypoints_px[1], hi = o.keypoints_px[1];
  for (int i = 2; i <= 8; ++i) { lo = lo.cwiseMin(o.keypoints_px[i]); hi = hi.cwiseMax(o.keypoints_px[i]); }
  const Detection* best = nullptr;
  for (const Detection& d : dets)
    if (!best || (d.corner_disp_px[0] - o.keypoints_px[1]).norm() < (best->corner_disp_px[0] - o.keypoints_px[1]).norm())
      best = &d;
  return best;
}

bool allFinite(const Detection& d) {
  bool ok = std::isfinite(d.score) && d.center_px.allFinite() && d.box_px.allFinite() &&
            d.dimensions_rel.allFinite() && d.dimensions_sigma.allFinite() && d.tracking_px.allFinite();
  for (int i = 0; i < kNumCorners; ++i)
    ok = ok && d.corner_px[i].allFinite() && d.corner_sigma_px[i].allFinite() && d.corner_disp_px[i].allFinite() &&
         d.corner_disp_sigma_px[i].allFinite() && d.corner_hm_px[i].allFinite() &&
         d.corner_hm_sigma_px[i].allFinite() && std::isfinite(d.corner_hm_score[i]) && d.tracking_hp_px[i].allFinite();
  return ok;
}

Eigen::Vector2d boxCentreCells(const EncoderObject& o, const Letterbox& L) {
  Eigen::Vector2d lo(1e9, 1e9), hi(-1e9, -1e9);
  for (int i = 1; i <= 8; ++i) {
    const Eigen::Vector2d q = L.imageToOutput(o.keypoints_px[i]);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const Eigen::Vector2d limit(L.outputWidth() - 1, L.outputHeight() - 1);
  return 0.5 * (lo.cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(limit) + hi.cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(limit));
}

struct ImageSetup {
  int width, height, input;
};

}  // namespace

TEST(DecoderTest, RecoversCornersFromEncodedHeads) {
  for (const ImageSetup s : {ImageSetup{640, 480, 512}, ImageSetup{1280, 720, 256}}) {
    SCOPED_TRACE(std::to_string(s.width) + "x" + std::to_string(s.height) + " -> " + std::to_string(s.input));
    const CameraIntrinsics cam = makeCamera(s.width, s.height);
    const Letterbox L(s.width, s.height, s.input);
    const std::vector<EncoderObject> now = scene(cam, 0.0), before = scene(cam, 0.03);
    const Heads heads = HeadEncoder().encode(now, L, &before);
    const std::vector<Detection> dets = Decoder(CoreParams()).decode(heads, L);
    ASSERT_EQ(dets.size(), now.size());
    int hm_valid = 0, outside = 0;
    for (size_t k = 0; k < now.size(); ++k) {
      const EncoderObject& o = now[k];
      const Detection* d = nearest(dets, o);
      ASSERT_NE(d, nullptr);
      EXPECT_NEAR(d->score, 1.0, 1e-6);
      EXPECT_TRUE(d->has_uncertainty);
      ASSERT_TRUE(d->has_tracking);
      for (int i = 0; i < kNumCorners; ++i) {
        const Eigen::Vector2d& gt = o.keypoints_px[i + 1];
        EXPECT_LT((d->corner_px[i] - gt).norm(), 0.05) << "object " << o.id << " corner " << i + 1;
        EXPECT_LT((d->corner_disp_px[i] - gt).norm(), 0.05);
        const Eigen::Vector2d q = L.imageToOutput(gt);
        const bool inside = q.x() >= 0 && q.y() >= 0 && q.x() < L.outputWidth() && q.y() < L.outputHeight();
        if (inside) {
          EXPECT_TRUE(d->corner_hm_valid[i]) << "object " << o.id << " corner " << i + 1;
          if (d->corner_hm_valid[i]) {
            EXPECT_LT((d->corner_hm_px[i] - gt).norm(), 0.05);
          }
          ++hm_valid;
        } else {
          ++outside;
        }
        // Encoded sigma 0.1 cells, as image px.
        EXPECT_NEAR(d->corner_disp_sigma_px[i].x(), L.sigmaOutputToImage(0.1), 1e-4);
        EXPECT_LE(d->corner_sigma_px[i].x(), d->corner_disp_sigma_px[i].x() + 1e-12);
        // Previous corner = corner + tracking_hp.
        EXPECT_LT((d->corner_px[i] + d->tracking_hp_px[i] - before[k].keypoints_px[i + 1]).norm(), 0.05);
      }
      EXPECT_LT((d->dimensions_rel - o.dimensions_m / o.dimensions_m.y()).cwiseAbs().maxCoeff(), 1e-4);
      EXPECT_NEAR(d->dimensions_sigma.x(), 0.01, 1e-6);
      // Previous centre = centre + tracking.
      const Eigen::Vector2d prev_centre_px = L.outputToImage(boxCentreCells(before[k], L));
      EXPECT_LT((d->center_px + d->tracking_px - prev_centre_px).norm(), 0.05);
      EXPECT_LT((d->center_px - L.outputToImage(boxCentreCells(o, L))).norm(), 0.05);
    }
    EXPECT_GT(hm_valid, 12);  // the test exercises the heatmap path ...
    EXPECT_GT(outside, 0);    // ... and corners outside the head map
  }
}

TEST(DecoderTest, HeatmapStdFollowsTheAxes) {
  // One centre at cell (40, 40); corner 1's heatmap blob at (52, 40) is wider in
  // x (columns) than in y (rows).
  const Letterbox L(512, 512, 512);  // 4 image px per cell
  HeadEncoderOptions opt;
  opt.uncertainty_heads = false;
  opt.tracking_heads = false;
  Heads heads;
  HeadEncoder(opt).allocate(L, &heads);
  heads.get(head::kHm).at(0, 40, 40) = 0.9f;
  heads.get(head::kWh).at(0, 40, 40) = 30.0f;
  heads.get(head::kWh).at(1, 40, 40) = 30.0f;
  heads.get(head::kScale).at(1, 40, 40) = 1.0f;
  for (int i = 0; i < kNumCorners; ++i) {
    heads.get(head::kHps).at(2 * i, 40, 40) = (i & 4) ? 12.0f : -12.0f;
    heads.get(head::kHps).at(2 * i + 1, 40, 40) = (i & 2) ? 12.0f : -12.0f;
  }
  heads.get(head::kHps).at(0, 40, 40) = 12.0f;  // corner 1 displacement at (52, 40)
  heads.get(head::kHps).at(1, 40, 40) = 0.0f;
  const double sx = 2.0, sy = 0.8;
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 128; ++x)
      heads.get(head::kHmHp).at(0, y, x) =
          float(std::exp(-0.5 * ((x - 52) * (x - 52) / (sx * sx) + (y - 40) * (y - 40) / (sy * sy))));
  const auto dets = Decoder(CoreParams()).decode(heads, L);
  ASSERT_EQ(dets.size(), 1u);
  const Detection& d = dets[0];
  ASSERT_TRUE(d.corner_hm_valid[0]);
  const Eigen::Vector2d sigma_cells = d.corner_hm_sigma_px[0] / 4.0;
  EXPECT_GT(sigma_cells.x(), sigma_cells.y());
  EXPECT_NEAR(sigma_cells.x(), sx, 0.15);  // the 11x11 window truncates the tails a little
  EXPECT_NEAR(sigma_cells.y(), sy, 0.05);
  // No uncertainty head: the heatmap std stands in for the displacement std.
  EXPECT_FALSE(d.has_uncertainty);
  EXPECT_DOUBLE_EQ(d.corner_disp_sigma_px[0].x(), d.corner_hm_sigma_px[0].x());
  EXPECT_DOUBLE_EQ(d.corner_disp_sigma_px[0].y(), d.corner_hm_sigma_px[0].y());
  // The other corners have no heatmap peak: default std.
  EXPECT_FALSE(d.corner_hm_valid[3]);
  EXPECT_DOUBLE_EQ(d.corner_disp_sigma_px[3].x(), L.sigmaOutputToImage(CoreParams().default_disp_sigma_cells));
  EXPECT_EQ(d.corner_px[3], d.corner_disp_px[3]);
}

TEST(DecoderTest, DecodesPlainCenterPoseHeads) {
  const CameraIntrinsics cam = makeCamera(640, 480);
  const Letterbox L(640, 480, 512);
  HeadEncoderOptions opt;
  opt.uncertainty_heads = false;
  opt.tracking_heads = false;
  const std::vector<EncoderObject> objects = scene(cam, 0.0);
  const Heads heads = HeadEncoder(opt).encode(objects, L);
  ASSERT_FALSE(heads.hasTracking());
  ASSERT_FALSE(heads.has(head::kHpsUncertainty));
  const auto dets = Decoder(CoreParams()).decode(heads, L);
  ASSERT_EQ(dets.size(), objects.size());
  for (const EncoderObject& o : objects) {
    const Detection* d = nearest(dets, o);
    EXPECT_FALSE(d->has_tracking);
    EXPECT_FALSE(d->has_uncertainty);
    EXPECT_DOUBLE_EQ(d->dimensions_sigma.y(), CoreParams().default_scale_sigma);
    for (int i = 0; i < kNumCorners; ++i) {
      EXPECT_LT((d->corner_px[i] - o.keypoints_px[i + 1]).norm(), 0.05);
      EXPECT_TRUE(d->tracking_hp_px[i].isZero());
    }
  }
}

TEST(DecoderTest, NonFiniteValuesInAnyHeadNeverCrashOrLeak) {
  const CameraIntrinsics cam = makeCamera(640, 480);
  const Letterbox L(640, 480, 512);
  const std::vector<EncoderObject> now = scene(cam, 0.0), before = scene(cam, 0.02);
  HeadEncoderOptions opt;
  opt.write_masks = false;
  const Heads clean = HeadEncoder(opt).encode(now, L, &before);
  const Decoder decoder{CoreParams()};
  const float bad[3] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                        -std::numeric_limits<float>::infinity()};
  size_t decoded = 0;
  for (const auto& kv : clean.tensors) {
    for (float v : bad) {
      // (a) the whole head, (b) every 7th value, (c) only the cells that matter.
      for (int pattern = 0; pattern < 3; ++pattern) {
        Heads h = clean;
        std::vector<float>& data = h.get(kv.first).data;
        for (size_t k = 0; k < data.size(); ++k) {
          const bool hit = pattern == 0 || (pattern == 1 && k % 7 == 0) || (pattern == 2 && clean.get(kv.first).data[k] != 0.0f);
          if (hit) data[k] = v;
        }
        std::vector<Detection> dets;
        ASSERT_NO_THROW(dets = decoder.decode(h, L)) << kv.first;
        for (const Detection& d : dets) EXPECT_TRUE(allFinite(d)) << kv.first << " pattern " << pattern;
        decoded += dets.size();
        // Optional heads must not cost detections when they go bad.
        const std::string& n = kv.first;
        if (n == head::kHpsUncertainty || n == head::kScaleUncertainty || n == head::kTracking ||
            n == head::kTrackingHp || n == head::kHmHp || n == head::kHpOffset) {
          EXPECT_EQ(dets.size(), now.size()) << n << " pattern " << pattern;
        }
        if (n == head::kTracking && pattern == 0) {
          for (const Detection& d : dets) EXPECT_FALSE(d.has_tracking);
        }
      }
    }
  }
  EXPECT_GT(decoded, 0u);
}

TEST(DecoderTest, KeepsOnlyTheTopKCentres) {
  const CameraIntrinsics cam = makeCamera(640, 480);
  const Letterbox L(640, 480, 512);
  const std::vector<EncoderObject> objects = scene(cam, 0.0);
  Heads heads = HeadEncoder().encode(objects, L);
  // Object 1's centre blob scaled down (peak `peak`) so the two others rank first.
  const Heads only_first = HeadEncoder().encode({objects[0]}, L);
  const Heads others = HeadEncoder().encode({objects[1], objects[2]}, L);
  auto setFirstPeak = [&](float peak) {
    std::vector<float>& hm = heads.get(head::kHm).data;
    for (size_t k = 0; k < hm.size(); ++k)
      hm[k] = std::max(others.get(head::kHm).data[k], peak * only_first.get(head::kHm).data[k]);
  };
  setFirstPeak(0.6f);
  CoreParams p;
  p.max_detections = 2;
  const auto dets = Decoder(p).decode(heads, L);
  ASSERT_EQ(dets.size(), 2u);
  for (const Detection& d : dets) EXPECT_GT(d.score, 0.99);
  EXPECT_EQ(Decoder(CoreParams()).decode(heads, L).size(), 3u);
  // Below vis_thresh a centre is gone.
  setFirstPeak(0.25f);
  EXPECT_EQ(Decoder(CoreParams()).decode(heads, L).size(), 2u);
}

TEST(DecoderTest, SoftNmsSuppressesADuplicate) {
  const CameraIntrinsics cam = makeCamera(640, 480);
  const Letterbox L(640, 480, 512);
  const std::vector<EncoderObject> objects = scene(cam, 0.0);
  Heads heads = HeadEncoder().encode(objects, L);
  // A second peak (0.8) three cells right of object 1's centre, same box.
  const Eigen::Vector2d c = boxCentreCells(objects[0], L);
  const int cx = int(c.x()), cy = int(c.y()), dx = 3;
  for (auto& kv : heads.tensors) {
    HeadTensor& t = kv.second;
    for (int ch = 0; ch < t.channels; ++ch) t.at(ch, cy, cx + dx) = t.at(ch, cy, cx);
  }
  heads.get(head::kHm).at(0, cy, cx + dx) = 0.8f;
  heads.get(head::kHm).at(0, cy, cx + dx - 1) = 0.0f;  // keep both 3x3 maxima
  heads.get(head::kHm).at(0, cy, cx + 1) = 0.0f;
  heads.get(head::kReg).at(0, cy, cx + dx) -= float(dx);
  CoreParams no_nms;
  no_nms.box_nms_iou = 1.0;  // no IoU exceeds it: soft-NMS off
  EXPECT_EQ(Decoder(no_nms).decode(heads, L).size(), objects.size() + 1);
  const auto dets = Decoder(CoreParams()).decode(heads, L);
  EXPECT_EQ(dets.size(), objects.size());  // the duplicate is gone, the others stay
  for (const Detection& d : dets) EXPECT_GT(d.score, 0.99);
}

TEST(DecoderTest, SoftNmsDecaysByTheGaussianOfTheIou) {
  std::vector<Detection> dets(3);
  dets[0].score = 0.9;
  dets[0].box_px = Eigen::Vector4d(0, 0, 10, 10);
  dets[1].score = 0.8;
  dets[1].box_px = Eigen::Vector4d(0, 0, 10, 8);  // IoU 0.8
  dets[2].score = 0.7;
  dets[2].box_px = Eigen::Vector4d(20, 20, 30, 30);  // no overlap
  EXPECT_NEAR(boxIou(dets[0].box_px, dets[1].box_px), 0.8, 1e-12);
  softNms(&dets, 0.5, 0.5, 0.05);
  ASSERT_EQ(dets.size(), 3u);
  EXPECT_DOUBLE_EQ(dets[0].score, 0.9);
  EXPECT_DOUBLE_EQ(dets[1].score, 0.7);  // untouched
  EXPECT_NEAR(dets[2].score, 0.8 * std::exp(-0.64 / 0.5), 1e-12);
  softNms(&dets, 0.5, 0.5, 0.3);  // 0.222 -> decayed again, below 0.3: removed
  EXPECT_EQ(dets.size(), 2u);
}

TEST(DecoderTest, MissingRequiredHeadsGiveNoDetections) {
  const CameraIntrinsics cam = makeCamera(640, 480);
  const Letterbox L(640, 480, 512);
  Heads heads = HeadEncoder().encode(scene(cam, 0.0), L);
  heads.tensors.erase(head::kScale);
  EXPECT_TRUE(Decoder(CoreParams()).decode(heads, L).empty());
  EXPECT_TRUE(Decoder(CoreParams()).decode(Heads(), L).empty());
}
