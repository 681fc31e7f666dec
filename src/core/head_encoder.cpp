// HeadEncoder: docs/head_targets.md steps 1-10, one object at a time, heatmaps
// by per-pixel max, regression targets (and masks) at the centre cell.
#include "centerpose_track/core/head_encoder.h"

#include <algorithm>
#include <cmath>

#include "centerpose_track/core/heatmap_drawing.h"

namespace centerpose_track {

namespace {

// Steps 1-2 for one annotation: corners in cells and the clipped 2D box.
// Returns false for an object that gets no targets.
bool boxInCells(const EncoderObject& o, const Letterbox& L, int W, int H, double min_visible,
                std::array<Eigen::Vector2d, kNumCorners>* q, Eigen::Vector2d* box_min, Eigen::Vector2d* box_max) {
  if (!(o.visible_fraction >= min_visible)) return false;
  Eigen::Vector2d lo(INFINITY, INFINITY), hi(-INFINITY, -INFINITY);
  for (int i = 0; i < kNumCorners; ++i) {
    (*q)[i] = L.imageToOutput(o.keypoints_px[i + 1]);
    if (!(*q)[i].allFinite()) return false;
    lo = lo.cwiseMin((*q)[i]);
    hi = hi.cwiseMax((*q)[i]);
  }
  const Eigen::Vector2d limit(W - 1, H - 1);
  *box_min = lo.cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(limit);
  *box_max = hi.cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(limit);
  const Eigen::Vector2d size = *box_max - *box_min;
  return size.x() > 0.0 && size.y() > 0.0;
}

void setMask(Heads* heads, const char* head_name, int x, int y) {
  auto it = heads->tensors.find(maskName(head_name));
  if (it != heads->tensors.end()) it->second.at(0, y, x) = 1.0f;
}

void ensure(Heads* heads, const std::string& name, int channels) {
  auto it = heads->tensors.find(name);
  if (it != heads->tensors.end() && it->second.channels == channels && it->second.height == heads->height &&
      it->second.width == heads->width) {
    std::fill(it->second.data.begin(), it->second.data.end(), 0.0f);
  } else {
    heads->add(name, channels);
  }
}

}  // namespace

std::string maskName(const std::string& head_name) { return head_name + "_mask"; }

HeadEncoder::HeadEncoder(const HeadEncoderOptions& options) : options_(options) {}

void HeadEncoder::allocate(const Letterbox& L, Heads* heads) const {
  const int W = L.outputWidth(), H = L.outputHeight();
  if (heads->height != H || heads->width != W) {
    heads->tensors.clear();
    heads->height = H;
    heads->width = W;
  }
  ensure(heads, head::kHm, std::max(options_.num_classes, 1));
  ensure(heads, head::kWh, 2);
  ensure(heads, head::kHps, 2 * kNumCorners);
  ensure(heads, head::kReg, 2);
  ensure(heads, head::kHmHp, kNumCorners);
  ensure(heads, head::kHpOffset, 2);
  ensure(heads, head::kScale, 3);
  if (options_.tracking_heads) {
    ensure(heads, head::kTracking, 2);
    ensure(heads, head::kTrackingHp, 2 * kNumCorners);
  }
  if (options_.uncertainty_heads) {
    ensure(heads, head::kHpsUncertainty, 2 * kNumCorners);
    ensure(heads, head::kScaleUncertainty, 3);
  }
  if (options_.write_masks) {
    for (const char* name : {head::kWh, head::kReg, head::kHps, head::kScale, head::kHpOffset})
      ensure(heads, maskName(name), 1);
    if (options_.tracking_heads) ensure(heads, maskName(head::kTracking), 1);
  }
}

Heads HeadEncoder::encode(const std::vector<EncoderObject>& objects, const Letterbox& L,
                          const std::vector<EncoderObject>* previous) const {
  Heads heads;
  allocate(L, &heads);
  for (const EncoderObject& o : objects) {
    const EncoderObject* prev = nullptr;
    if (previous) {
      for (const EncoderObject& p : *previous)
        if (p.id == o.id) { prev = &p; break; }
    }
    encodeObject(o, L, prev, &heads);
  }
  return heads;
}

EncodedObject HeadEncoder::encodeObject(const EncoderObject& o, const Letterbox& L, const EncoderObject* prev,
                                        Heads* heads, const Keypoints2d* heatmap_keypoints_px) const {
  EncodedObject out;
  const int W = heads->width, H = heads->height;
  // 1-2. Corners in cells, clipped box; skipped objects get no targets at all.
  std::array<Eigen::Vector2d, kNumCorners> q;
  Eigen::Vector2d box_min, box_max;
  if (!boxInCells(o, L, W, H, options_.min_visible_fraction, &q, &box_min, &box_max)) return out;
  const int cls = o.class_id;
  HeadTensor& hm = heads->get(head::kHm);
  if (cls < 0 || cls >= hm.channels) return out;
  const double bw = box_max.x() - box_min.x(), bh = box_max.y() - box_min.y();

  // 3. Centre, integer cell, sub-cell offset, size.
  const Eigen::Vector2d c = 0.5 * (box_min + box_max);
  const int cx = int(std::floor(c.x())), cy = int(std::floor(c.y()));
  // 4. CornerNet radius of the box (height, width order as in the reference).
  const int r = heatmapRadius(bh, bw, options_.min_overlap);
  out.encoded = true;
  out.radius = r;
  out.center_cell = Eigen::Vector2i(cx, cy);
  out.center_cells = c;
  out.corner_cells = q;

  // 5. Centre heatmap.
  drawGaussian(hm.channel(cls), W, H, cx, cy, r, 1.0f);
  HeadTensor& reg = heads->get(head::kReg);
  reg.at(0, cy, cx) = float(c.x() - cx);
  reg.at(1, cy, cx) = float(c.y() - cy);
  HeadTensor& wh = heads->get(head::kWh);
  wh.at(0, cy, cx) = float(bw);
  wh.at(1, cy, cx) = float(bh);
  setMask(heads, head::kReg, cx, cy);
  setMask(heads, head::kWh, cx, cy);

  // 6. Displacements of all 8 corners from the centre cell, inside the image or not.
  HeadTensor& hps = heads->get(head::kHps);
  for (int i = 0; i < kNumCorners; ++i) {
    hps.at(2 * i, cy, cx) = float(q[i].x() - cx);
    hps.at(2 * i + 1, cy, cx) = float(q[i].y() - cy);
  }
  setMask(heads, head::kHps, cx, cy);
  if (options_.uncertainty_heads) {
    HeadTensor& u = heads->get(head::kHpsUncertainty);
    const float log_var = float(std::log(kUncertaintyLambda * options_.hps_sigma_cells * options_.hps_sigma_cells));
    for (int k = 0; k < 2 * kNumCorners; ++k) u.at(k, cy, cx) = log_var;
  }

  // 7. Corner heatmaps and sub-cell offsets, for corners inside the head map.
  HeadTensor& hm_hp = heads->get(head::kHmHp);
  HeadTensor& off = heads->get(head::kHpOffset);
  for (int i = 0; i < kNumCorners; ++i) {
    const Eigen::Vector2d qh = heatmap_keypoints_px ? L.imageToOutput((*heatmap_keypoints_px)[i + 1]) : q[i];
    out.corner_drawn[i] = false;
    if (!qh.allFinite() || qh.x() < 0.0 || qh.x() >= W || qh.y() < 0.0 || qh.y() >= H) continue;
    const int kx = int(std::floor(qh.x())), ky = int(std::floor(qh.y()));
    drawGaussian(hm_hp.channel(i), W, H, kx, ky, r, 1.0f);
    off.at(0, ky, kx) = float(qh.x() - kx);
    off.at(1, ky, kx) = float(qh.y() - ky);
    setMask(heads, head::kHpOffset, kx, ky);
    out.corner_drawn[i] = true;
  }

  // 8. Relative dimensions (w/h, 1, d/h).
  HeadTensor& scale = heads->get(head::kScale);
  const Eigen::Vector3d rel = o.dimensions_m / o.dimensions_m.y();
  for (int k = 0; k < 3; ++k) scale.at(k, cy, cx) = float(rel[k]);
  setMask(heads, head::kScale, cx, cy);
  if (options_.uncertainty_heads) {
    HeadTensor& u = heads->get(head::kScaleUncertainty);
    const float log_var = float(std::log(kUncertaintyLambda * options_.scale_sigma * options_.scale_sigma));
    for (int k = 0; k < 3; ++k) u.at(k, cy, cx) = log_var;
  }

  // 9. Tracking: previous minus current, for objects in the previous frame's
  // annotation whatever their visible fraction there (as the training targets).
  if (options_.tracking_heads && prev) {
    std::array<Eigen::Vector2d, kNumCorners> q_prev;
    Eigen::Vector2d pmin, pmax;
    if (boxInCells(*prev, L, W, H, /*min_visible_fraction=*/0.0, &q_prev, &pmin, &pmax)) {
      const Eigen::Vector2d c_prev = 0.5 * (pmin + pmax);
      HeadTensor& t = heads->get(head::kTracking);
      t.at(0, cy, cx) = float(c_prev.x() - cx);
      t.at(1, cy, cx) = float(c_prev.y() - cy);
      HeadTensor& thp = heads->get(head::kTrackingHp);
      for (int i = 0; i < kNumCorners; ++i) {
        thp.at(2 * i, cy, cx) = float(q_prev[i].x() - q[i].x());
        thp.at(2 * i + 1, cy, cx) = float(q_prev[i].y() - q[i].y());
      }
      setMask(heads, head::kTracking, cx, cy);
      out.has_previous = true;
    }
  }
  return out;
}

}  // namespace centerpose_track
