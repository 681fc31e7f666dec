// A deterministic stand-in for a trained CenterPoseTrack network: the
// HeadEncoder's targets with controlled, seeded noise (and the matching
// predicted uncertainty). Used by tests, the evaluation tool and benchmarks.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "centerpose_track/core/head_encoder.h"

namespace centerpose_track {

enum class NoiseDistribution { kGaussian = 0, kLaplace = 1 };

struct SimulatedNetworkOptions {
  uint32_t seed = 1;
  HeadEncoderOptions encoder;  // num_classes, which heads; its sigmas are overridden
  NoiseDistribution distribution = NoiseDistribution::kGaussian;  // displacement noise
  bool sigma_in_cells = false;  // the sigmas below are head cells instead of image px
  // Std of the displacement corners (hps); written into hps_uncertainty, so the
  // decoder's sigma_d equals it. Laplace noise uses scale b = sigma / sqrt(2)
  // (same std).
  double displacement_sigma_px = 2.0;
  // Std of the heatmap corners (independent of the displacement noise): the
  // hm_hp blobs and hp_offset are drawn at the noisy positions.
  double heatmap_sigma_px = 2.0;
  double heatmap_corner_miss_probability = 0.0;  // a corner blob left out
  double dimension_sigma = 0.02;  // relative dimensions; written into scale_uncertainty
  double tracking_sigma_px = 1.0; // tracking and tracking_hp
  double miss_probability = 0.0;  // per object: no targets at all
  // Per frame: with this probability one false centre peak at a random cell
  // with score U(false_peak_min_score, false_peak_max_score) and a random box.
  double false_peak_probability = 0.0;
  double false_peak_min_score = 0.3;
  double false_peak_max_score = 0.6;
};

// Frame-independent noise model: every frame is the encoding of its ground
// truth plus fresh noise. It does not read the prior heatmaps or the tracks, so
// it does not imitate how a trained CenterPoseTrack uses them; the tracking heads
// come from the previous frame's ground truth plus noise.
class SimulatedNetwork {
 public:
  explicit SimulatedNetwork(const SimulatedNetworkOptions& options = SimulatedNetworkOptions());

  // Heads for one frame; `previous` (matched by id) feeds the tracking heads.
  Heads infer(const std::vector<EncoderObject>& objects, const Letterbox& letterbox,
              const std::vector<EncoderObject>* previous = nullptr);
  // The same into existing heads (buffers reused when the size matches).
  void infer(const std::vector<EncoderObject>& objects, const Letterbox& letterbox,
             const std::vector<EncoderObject>* previous, Heads* heads);

  void reseed(uint32_t seed) { rng_.seed(seed); }
  const SimulatedNetworkOptions& options() const { return options_; }

 private:
  double displacementNoise(double sigma);
  double gaussian(double sigma);

  SimulatedNetworkOptions options_;
  HeadEncoder encoder_;
  std::mt19937 rng_;
};

}  // namespace centerpose_track
