// Decoder: network heads -> detections in image pixels, SPEC section 2 steps 1-6
// (paper sec. III-D). Scans each heatmap once; only cells above the score
// threshold are NMS-tested, and top-K is a partial selection over the survivors.
#include "centerpose_track/core/decoder.h"

#include <algorithm>
#include <cmath>

#include "centerpose_track/core/fusion.h"

namespace centerpose_track {

namespace {

struct Peak {
  float score;
  int channel, x, y;
};

// Score order, ties broken by position so the result does not depend on the
// selection algorithm.
bool higher(const Peak& a, const Peak& b) {
  if (a.score != b.score) return a.score > b.score;
  if (a.channel != b.channel) return a.channel < b.channel;
  if (a.y != b.y) return a.y < b.y;
  return a.x < b.x;
}

// A heatmap-corner candidate: peak cell + hp_offset, in cells.
struct CornerPeak {
  double x, y, score;
  int cell_x, cell_y;
};

bool headOk(const Heads& heads, const char* name, int min_channels) {
  auto it = heads.tensors.find(name);
  if (it == heads.tensors.end()) return false;
  const HeadTensor& t = it->second;
  return t.channels >= min_channels && t.height == heads.height && t.width == heads.width &&
         t.data.size() == size_t(t.channels) * t.height * t.width;
}

// 3x3 max-pool NMS: a cell above `thresh` survives unless a neighbour is
// strictly larger (equal neighbours both survive, as with max-pool == value).
// Non-finite cells are never peaks and never suppress one.
void collectPeaks(const float* plane, int width, int height, float thresh, int channel,
                  std::vector<Peak>* out) {
  for (int y = 0; y < height; ++y) {
    const float* row = plane + size_t(y) * width;
    for (int x = 0; x < width; ++x) {
      const float v = row[x];
      if (!(v > thresh) || !std::isfinite(v)) continue;
      bool peak = true;
      for (int ny = std::max(y - 1, 0); peak && ny <= std::min(y + 1, height - 1); ++ny) {
        const float* nrow = plane + size_t(ny) * width;
        for (int nx = std::max(x - 1, 0); nx <= std::min(x + 1, width - 1); ++nx) {
          const float n = nrow[nx];
          if (n > v && std::isfinite(n)) { peak = false; break; }
        }
      }
      if (peak) out->push_back({v, channel, x, y});
    }
  }
}

void keepTopK(std::vector<Peak>* peaks, size_t k) {
  if (peaks->size() > k) {
    std::nth_element(peaks->begin(), peaks->begin() + long(k), peaks->end(), higher);
    peaks->resize(k);
  }
  std::sort(peaks->begin(), peaks->end(), higher);
}

// sigma (cells) from a log(lambda sigma^2) head value; `fallback` if unusable.
double sigmaFromLogVariance(float log_var, double fallback) {
  if (!std::isfinite(log_var)) return fallback;
  const double u = std::clamp(double(log_var), -Decoder::kMaxAbsLogVariance, Decoder::kMaxAbsLogVariance);
  return std::sqrt(std::exp(u) / kUncertaintyLambda);
}

// Step 4: centroid and spread of the hm_hp window around a peak. The window is
// clipped symmetrically at the borders so a border does not drag the centroid.
// sigma_x comes from the spread along x (columns), sigma_y along y (rows).
void windowMoments(const float* plane, int width, int height, int px, int py, int window,
                   Eigen::Vector2d* centroid, Eigen::Vector2d* sigma) {
  const int half = std::max(window / 2, 0);
  const int hx = std::min({half, px, width - 1 - px});
  const int hy = std::min({half, py, height - 1 - py});
  double mass = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0, syy = 0.0;
  for (int dy = -hy; dy <= hy; ++dy) {
    const float* row = plane + size_t(py + dy) * width;
    for (int dx = -hx; dx <= hx; ++dx) {
      const double w = row[px + dx];
      if (!(w > 0.0) || !std::isfinite(w)) continue;
      mass += w;
      sx += w * dx;
      sy += w * dy;
      sxx += w * dx * dx;
      syy += w * dy * dy;
    }
  }
  const double floor_sigma = Decoder::kMinHeatmapSigmaCells;
  if (!(mass > 0.0) || !std::isfinite(mass)) {
    *centroid = Eigen::Vector2d(px, py);
    *sigma = Eigen::Vector2d(floor_sigma, floor_sigma);
    return;
  }
  const double mx = sx / mass, my = sy / mass;  // relative to the peak cell
  const double var_x = std::max(sxx / mass - mx * mx, 0.0);
  const double var_y = std::max(syy / mass - my * my, 0.0);
  *centroid = Eigen::Vector2d(px + mx, py + my);
  *sigma = Eigen::Vector2d(std::max(std::sqrt(var_x), floor_sigma), std::max(std::sqrt(var_y), floor_sigma));
}

bool finiteDetection(const Detection& d) {
  if (!std::isfinite(d.score) || !d.center_px.allFinite() || !d.box_px.allFinite() ||
      !d.dimensions_rel.allFinite() || !d.dimensions_sigma.allFinite() || !d.tracking_px.allFinite())
    return false;
  for (int i = 0; i < kNumCorners; ++i) {
    if (!d.corner_disp_px[i].allFinite() || !d.corner_disp_sigma_px[i].allFinite() ||
        !d.corner_hm_px[i].allFinite() || !d.corner_hm_sigma_px[i].allFinite() ||
        !std::isfinite(d.corner_hm_score[i]) || !d.corner_px[i].allFinite() ||
        !d.corner_sigma_px[i].allFinite() || !d.tracking_hp_px[i].allFinite())
      return false;
  }
  return true;
}

}  // namespace

Decoder::Decoder(const CoreParams& params) : params_(params) {}

std::vector<Detection> Decoder::decode(const Heads& heads, const Letterbox& L) const {
  std::vector<Detection> detections;
  const int W = heads.width, H = heads.height;
  if (W <= 0 || H <= 0 || !headOk(heads, head::kHm, 1) || !headOk(heads, head::kWh, 2) ||
      !headOk(heads, head::kHps, 2 * kNumCorners) || !headOk(heads, head::kReg, 2) ||
      !headOk(heads, head::kScale, 3))
    return detections;
  const HeadTensor& hm = heads.get(head::kHm);
  const HeadTensor& wh = heads.get(head::kWh);
  const HeadTensor& hps = heads.get(head::kHps);
  const HeadTensor& reg = heads.get(head::kReg);
  const HeadTensor& scale = heads.get(head::kScale);
  const bool has_hm_hp = headOk(heads, head::kHmHp, kNumCorners) && headOk(heads, head::kHpOffset, 2);
  const bool has_hps_unc = headOk(heads, head::kHpsUncertainty, 2 * kNumCorners);
  const bool has_scale_unc = headOk(heads, head::kScaleUncertainty, 3);
  const bool has_tracking = headOk(heads, head::kTracking, 2) && headOk(heads, head::kTrackingHp, 2 * kNumCorners);
  const HeadTensor* hps_unc = has_hps_unc ? &heads.get(head::kHpsUncertainty) : nullptr;
  const HeadTensor* scale_unc = has_scale_unc ? &heads.get(head::kScaleUncertainty) : nullptr;
  const HeadTensor* hm_hp = has_hm_hp ? &heads.get(head::kHmHp) : nullptr;
  const size_t K = size_t(std::max(params_.max_detections, 0));

  // 1. Centre peaks: 3x3 NMS over every class plane, top K over all classes.
  // Peaks at or below vis_thresh could never be kept, so they are not collected.
  std::vector<Peak> centres;
  centres.reserve(std::min<size_t>(4 * K + 16, size_t(W) * H));
  for (int c = 0; c < hm.channels; ++c)
    collectPeaks(hm.channel(c), W, H, float(params_.vis_thresh), c, &centres);
  keepTopK(&centres, K);
  if (centres.empty()) return detections;

  // 3. Heatmap-corner candidates per channel: NMS, above hm_hp_thresh, top K,
  // plus hp_offset. Below-threshold peaks are excluded before the nearest-peak
  // choice, as in the reference.
  std::vector<CornerPeak> corner_peaks;
  std::array<size_t, kNumCorners + 1> corner_begin{};
  if (has_hm_hp) {
    const HeadTensor& off = heads.get(head::kHpOffset);
    std::vector<Peak> peaks;
    peaks.reserve(4 * K + 16);
    for (int j = 0; j < kNumCorners; ++j) {
      corner_begin[j] = corner_peaks.size();
      peaks.clear();
      collectPeaks(hm_hp->channel(j), W, H, float(params_.hm_hp_thresh), j, &peaks);
      keepTopK(&peaks, K);
      for (const Peak& p : peaks) {
        const float ox = off.at(0, p.y, p.x), oy = off.at(1, p.y, p.x);
        if (!std::isfinite(ox) || !std::isfinite(oy)) continue;
        corner_peaks.push_back({p.x + double(ox), p.y + double(oy), double(p.score), p.x, p.y});
      }
    }
    corner_begin[kNumCorners] = corner_peaks.size();
  }

  detections.reserve(centres.size());
  for (const Peak& p : centres) {
    const int x = p.x, y = p.y;
    Detection d;
    d.class_id = p.channel;
    d.score = p.score;
    const double reg_x = reg.at(0, y, x), reg_y = reg.at(1, y, x);
    double w = wh.at(0, y, x), h = wh.at(1, y, x);
    if (!std::isfinite(reg_x) || !std::isfinite(reg_y) || !std::isfinite(w) || !std::isfinite(h)) continue;
    w = std::max(w, 0.0);
    h = std::max(h, 0.0);
    // 1. Centre = cell + reg; box = centre -/+ wh / 2 (cells).
    const Eigen::Vector2d centre_cells(x + reg_x, y + reg_y);
    const Eigen::Vector2d box_min = centre_cells - 0.5 * Eigen::Vector2d(w, h);
    const Eigen::Vector2d box_max = centre_cells + 0.5 * Eigen::Vector2d(w, h);
    d.center_px = L.outputToImage(centre_cells);
    const Eigen::Vector2d bmin_px = L.outputToImage(box_min), bmax_px = L.outputToImage(box_max);
    d.box_px = Eigen::Vector4d(bmin_px.x(), bmin_px.y(), bmax_px.x(), bmax_px.y());
    const double box_side = std::max(w, h);
    const double margin = kHeatmapCornerBoxMargin * box_side;
    const double max_dist2 = std::pow(params_.hm_corner_max_dist * box_side, 2);

    bool ok = true;
    d.has_uncertainty = has_hps_unc;
    for (int i = 0; i < kNumCorners && ok; ++i) {
      // 2. Displacement corner = integer cell + hps; sigma_d from the uncertainty head.
      const double hx = hps.at(2 * i, y, x), hy = hps.at(2 * i + 1, y, x);
      if (!std::isfinite(hx) || !std::isfinite(hy)) { ok = false; break; }
      const Eigen::Vector2d disp_cells(x + hx, y + hy);
      Eigen::Vector2d disp_sigma_cells(params_.default_disp_sigma_cells, params_.default_disp_sigma_cells);
      if (hps_unc) {
        disp_sigma_cells = Eigen::Vector2d(sigmaFromLogVariance(hps_unc->at(2 * i, y, x), params_.default_disp_sigma_cells),
                                           sigmaFromLogVariance(hps_unc->at(2 * i + 1, y, x), params_.default_disp_sigma_cells));
      }

      // 3. Heatmap corner: the candidate nearest the displacement corner.
      d.corner_hm_valid[i] = false;
      d.corner_hm_score[i] = 0.0;
      Eigen::Vector2d hm_cells = disp_cells, hm_sigma_cells = disp_sigma_cells;
      const CornerPeak* best = nullptr;
      double best_d2 = 0.0;
      for (size_t k = corner_begin[i]; has_hm_hp && k < corner_begin[i + 1]; ++k) {
        const CornerPeak& c = corner_peaks[k];
        const double d2 = (c.x - disp_cells.x()) * (c.x - disp_cells.x()) + (c.y - disp_cells.y()) * (c.y - disp_cells.y());
        if (!best || d2 < best_d2) { best = &c; best_d2 = d2; }
      }
      if (best && best_d2 <= max_dist2 && best->x >= box_min.x() - margin && best->x <= box_max.x() + margin &&
          best->y >= box_min.y() - margin && best->y <= box_max.y() + margin) {
        // 4. Heatmap std from the window moments; the centroid refines the peak
        // cell, hp_offset adds the sub-cell position.
        Eigen::Vector2d centroid, sigma;
        windowMoments(hm_hp->channel(i), W, H, best->cell_x, best->cell_y, params_.hm_hp_window, &centroid, &sigma);
        hm_cells = centroid + Eigen::Vector2d(best->x - best->cell_x, best->y - best->cell_y);
        hm_sigma_cells = sigma;
        d.corner_hm_valid[i] = hm_cells.allFinite() && hm_sigma_cells.allFinite();
        d.corner_hm_score[i] = best->score;
        // Without an uncertainty head the heatmap std stands in for the
        // displacement std ("CenterPose w/ filtering").
        if (!has_hps_unc && d.corner_hm_valid[i]) disp_sigma_cells = hm_sigma_cells;
      }
      if (!d.corner_hm_valid[i]) { hm_cells = disp_cells; hm_sigma_cells = disp_sigma_cells; }

      d.corner_disp_px[i] = L.outputToImage(disp_cells);
      d.corner_disp_sigma_px[i] = Eigen::Vector2d(L.sigmaOutputToImage(disp_sigma_cells.x()), L.sigmaOutputToImage(disp_sigma_cells.y()));
      d.corner_hm_px[i] = L.outputToImage(hm_cells);
      d.corner_hm_sigma_px[i] = Eigen::Vector2d(L.sigmaOutputToImage(hm_sigma_cells.x()), L.sigmaOutputToImage(hm_sigma_cells.y()));
    }
    if (!ok) continue;
    // 5. Bayesian fusion of the two corner estimates.
    fuseCorners(&d);

    // Relative dimensions (h = 1) and their std; no letterbox scaling.
    d.dimensions_rel = Eigen::Vector3d(scale.at(0, y, x), scale.at(1, y, x), scale.at(2, y, x));
    if (!d.dimensions_rel.allFinite()) continue;
    d.dimensions_sigma.setConstant(params_.default_scale_sigma);
    if (scale_unc) {
      for (int k = 0; k < 3; ++k) d.dimensions_sigma[k] = sigmaFromLogVariance(scale_unc->at(k, y, x), params_.default_scale_sigma);
    }

    // Tracking offsets (previous minus current) are displacements: scale only.
    // `tracking` is relative to the integer cell (previous centre = cell +
    // tracking), tracking_px to the detection's centre, hence the - reg.
    if (has_tracking) {
      const HeadTensor& t = heads.get(head::kTracking);
      const HeadTensor& thp = heads.get(head::kTrackingHp);
      d.has_tracking = true;
      d.tracking_px = Eigen::Vector2d(L.sigmaOutputToImage(t.at(0, y, x) - reg_x),
                                      L.sigmaOutputToImage(t.at(1, y, x) - reg_y));
      for (int i = 0; i < kNumCorners; ++i)
        d.tracking_hp_px[i] = Eigen::Vector2d(L.sigmaOutputToImage(thp.at(2 * i, y, x)), L.sigmaOutputToImage(thp.at(2 * i + 1, y, x)));
      bool finite = d.tracking_px.allFinite();
      for (int i = 0; i < kNumCorners; ++i) finite = finite && d.tracking_hp_px[i].allFinite();
      if (!finite) {
        d.has_tracking = false;
        d.tracking_px.setZero();
        for (auto& v : d.tracking_hp_px) v.setZero();
      }
    } else {
      for (auto& v : d.tracking_hp_px) v.setZero();
    }
    if (!finiteDetection(d)) continue;
    detections.push_back(d);
  }

  // 6. Score threshold and Gaussian soft-NMS on the 2D boxes.
  softNms(&detections, params_.box_nms_iou, params_.soft_nms_sigma, params_.vis_thresh);
  return detections;
}

double boxIou(const Eigen::Vector4d& a, const Eigen::Vector4d& b) {
  const double iw = std::min(a[2], b[2]) - std::max(a[0], b[0]);
  const double ih = std::min(a[3], b[3]) - std::max(a[1], b[1]);
  if (!(iw > 0.0) || !(ih > 0.0)) return 0.0;
  const double inter = iw * ih;
  const double uni = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter;
  return uni > 0.0 ? inter / uni : 0.0;
}

void softNms(std::vector<Detection>* dets, double iou_threshold, double sigma, double min_score) {
  std::vector<Detection>& v = *dets;
  const double s = sigma > 0.0 ? sigma : 1e-9;
  // Selection-sort style: the best remaining box is kept and decays the rest.
  for (size_t i = 0; i < v.size(); ++i) {
    size_t best = i;
    for (size_t j = i + 1; j < v.size(); ++j)
      if (v[j].score > v[best].score) best = j;
    if (best != i) std::swap(v[i], v[best]);
    for (size_t j = i + 1; j < v.size(); ++j) {
      const double iou = boxIou(v[i].box_px, v[j].box_px);
      if (iou > iou_threshold) v[j].score *= std::exp(-iou * iou / s);
    }
  }
  v.erase(std::remove_if(v.begin(), v.end(), [&](const Detection& d) { return !(d.score > min_score); }), v.end());
}

}  // namespace centerpose_track
