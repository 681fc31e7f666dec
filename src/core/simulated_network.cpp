// SimulatedNetwork: HeadEncoder targets plus seeded noise, with the predicted
// uncertainty heads set to the noise actually applied (a calibrated network).
#include "centerpose_track/core/simulated_network.h"

#include <algorithm>
#include <cmath>

#include "centerpose_track/core/heatmap_drawing.h"

namespace centerpose_track {

namespace {

// Smallest std written into an uncertainty head (cells or relative units):
// keeps log(lambda sigma^2) finite when a noise sigma is zero.
constexpr double kMinWrittenSigma = 1e-3;

float logVariance(double sigma) {
  const double s = std::max(sigma, kMinWrittenSigma);
  return float(std::log(kUncertaintyLambda * s * s));
}

}  // namespace

SimulatedNetwork::SimulatedNetwork(const SimulatedNetworkOptions& options)
    : options_(options), encoder_([&] {
        HeadEncoderOptions e = options.encoder;
        e.write_masks = false;  // a network emits no masks
        return e;
      }()),
      rng_(options.seed) {}

double SimulatedNetwork::gaussian(double sigma) {
  if (!(sigma > 0.0)) return 0.0;
  return std::normal_distribution<double>(0.0, sigma)(rng_);
}

double SimulatedNetwork::displacementNoise(double sigma) {
  if (!(sigma > 0.0)) return 0.0;
  if (options_.distribution == NoiseDistribution::kGaussian) return gaussian(sigma);
  // Laplace with std sigma: b = sigma / sqrt(2), by inverse CDF of U(-1/2, 1/2).
  const double b = sigma / std::sqrt(2.0);
  const double u = std::uniform_real_distribution<double>(-0.5, 0.5)(rng_);
  return -b * (u < 0 ? -1.0 : 1.0) * std::log(std::max(1.0 - 2.0 * std::abs(u), 1e-300));
}

Heads SimulatedNetwork::infer(const std::vector<EncoderObject>& objects, const Letterbox& L,
                              const std::vector<EncoderObject>* previous) {
  Heads heads;
  infer(objects, L, previous, &heads);
  return heads;
}

void SimulatedNetwork::infer(const std::vector<EncoderObject>& objects, const Letterbox& L,
                             const std::vector<EncoderObject>* previous, Heads* heads) {
  encoder_.allocate(L, heads);
  const HeadEncoderOptions& eo = encoder_.options();
  const int W = heads->width, H = heads->height;
  auto toCells = [&](double sigma) { return options_.sigma_in_cells ? sigma : L.sigmaImageToOutput(sigma); };
  const double disp_sigma = toCells(options_.displacement_sigma_px);
  const double hm_sigma = toCells(options_.heatmap_sigma_px);
  const double track_sigma = toCells(options_.tracking_sigma_px);
  std::uniform_real_distribution<double> unit(0.0, 1.0);

  for (const EncoderObject& o : objects) {
    if (unit(rng_) < options_.miss_probability) continue;
    const EncoderObject* prev = nullptr;
    if (previous)
      for (const EncoderObject& p : *previous)
        if (p.id == o.id) { prev = &p; break; }

    // Heatmap corners: independent noise (image px), or left out.
    Keypoints2d hm_kp = o.keypoints_px;
    for (int i = 1; i < kNumKeypoints; ++i) {
      if (unit(rng_) < options_.heatmap_corner_miss_probability) {
        hm_kp[i].setConstant(NAN);  // the encoder draws no blob for it
        continue;
      }
      hm_kp[i] += Eigen::Vector2d(L.sigmaOutputToImage(gaussian(hm_sigma)), L.sigmaOutputToImage(gaussian(hm_sigma)));
    }
    const EncodedObject e = encoder_.encodeObject(o, L, prev, heads, &hm_kp);
    if (!e.encoded) continue;
    const int cx = e.center_cell.x(), cy = e.center_cell.y();

    // Displacement corners and their (calibrated) predicted uncertainty.
    HeadTensor& hps = heads->get(head::kHps);
    for (int k = 0; k < 2 * kNumCorners; ++k) hps.at(k, cy, cx) += float(displacementNoise(disp_sigma));
    // Relative dimensions.
    HeadTensor& scale = heads->get(head::kScale);
    for (int k = 0; k < 3; ++k) scale.at(k, cy, cx) += float(gaussian(options_.dimension_sigma));
    if (eo.uncertainty_heads) {
      HeadTensor& hu = heads->get(head::kHpsUncertainty);
      for (int k = 0; k < 2 * kNumCorners; ++k) hu.at(k, cy, cx) = logVariance(disp_sigma);
      HeadTensor& su = heads->get(head::kScaleUncertainty);
      for (int k = 0; k < 3; ++k) su.at(k, cy, cx) = logVariance(options_.dimension_sigma);
    }
    // Tracking offsets from the previous ground truth plus noise.
    if (eo.tracking_heads && e.has_previous) {
      HeadTensor& t = heads->get(head::kTracking);
      for (int k = 0; k < 2; ++k) t.at(k, cy, cx) += float(gaussian(track_sigma));
      HeadTensor& thp = heads->get(head::kTrackingHp);
      for (int k = 0; k < 2 * kNumCorners; ++k) thp.at(k, cy, cx) += float(gaussian(track_sigma));
    }
  }

  // One false centre peak with a random box, corners inside it and random dims.
  if (W > 0 && H > 0 && unit(rng_) < options_.false_peak_probability) {
    const int cx = std::uniform_int_distribution<int>(0, W - 1)(rng_);
    const int cy = std::uniform_int_distribution<int>(0, H - 1)(rng_);
    const double score = options_.false_peak_min_score +
                         (options_.false_peak_max_score - options_.false_peak_min_score) * unit(rng_);
    const double bw = W * (0.05 + 0.25 * unit(rng_)), bh = H * (0.05 + 0.25 * unit(rng_));
    HeadTensor& hm = heads->get(head::kHm);
    const int cls = std::uniform_int_distribution<int>(0, std::max(hm.channels - 1, 0))(rng_);
    drawGaussian(hm.channel(cls), W, H, cx, cy, heatmapRadius(bh, bw, eo.min_overlap), float(score));
    heads->get(head::kReg).at(0, cy, cx) = float(unit(rng_));
    heads->get(head::kReg).at(1, cy, cx) = float(unit(rng_));
    heads->get(head::kWh).at(0, cy, cx) = float(bw);
    heads->get(head::kWh).at(1, cy, cx) = float(bh);
    HeadTensor& hps = heads->get(head::kHps);
    for (int i = 0; i < kNumCorners; ++i) {
      hps.at(2 * i, cy, cx) = float((unit(rng_) - 0.5) * bw);
      hps.at(2 * i + 1, cy, cx) = float((unit(rng_) - 0.5) * bh);
    }
    HeadTensor& scale = heads->get(head::kScale);
    scale.at(0, cy, cx) = float(0.5 + 1.5 * unit(rng_));
    scale.at(1, cy, cx) = 1.0f;
    scale.at(2, cy, cx) = float(0.5 + 1.5 * unit(rng_));
    if (eo.uncertainty_heads) {
      // A confused network: large predicted uncertainty.
      HeadTensor& hu = heads->get(head::kHpsUncertainty);
      for (int k = 0; k < 2 * kNumCorners; ++k) hu.at(k, cy, cx) = logVariance(0.25 * std::max(bw, bh));
      HeadTensor& su = heads->get(head::kScaleUncertainty);
      for (int k = 0; k < 3; ++k) su.at(k, cy, cx) = logVariance(0.5);
    }
  }
}

}  // namespace centerpose_track
