// The renderer's only source of randomness: std::mt19937 with distributions
// written out here, so a seed gives the same sequence with any standard library.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace centerpose_track {
namespace render {

class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(static_cast<std::mt19937::result_type>(seed ^ (seed >> 32))) {}

  uint32_t next() { return static_cast<uint32_t>(engine_()); }
  // [0, 1) with 32 random bits.
  double uniform() { return next() * (1.0 / 4294967296.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Integer in [lo, hi], both included.
  int uniformInt(int lo, int hi) {
    return lo + static_cast<int>(uniform() * (static_cast<double>(hi) - lo + 1.0));
  }
  bool chance(double p) { return uniform() < p; }
  // Box-Muller; one draw per call keeps the stream easy to reason about.
  double normal(double mean = 0.0, double stddev = 1.0) {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return mean + stddev * std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  // A seed for a child generator (a cv::RNG for bulk pixel noise, a sub-stream).
  uint64_t childSeed() { return (static_cast<uint64_t>(next()) << 32) | next(); }
  // A sub-stream: two draws from this one, however many the child makes. What
  // draws a count that follows the rendered size (texels of a texture) takes a
  // child, so that the scene's later draws, and with them the scene, are the
  // same at any resolution.
  Rng child() { return Rng(childSeed()); }

 private:
  std::mt19937 engine_;
};

}  // namespace render
}  // namespace centerpose_track
