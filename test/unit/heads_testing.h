// Test helper shared by the network tests: how far apart two sets of heads are.
#pragma once

#include <algorithm>
#include <cmath>

#include "centerpose_track/core/heads.h"

namespace centerpose_track {

// Largest |a - b| over every tensor of a; infinity when b lacks one or its size differs.
inline double maxDifference(const Heads& a, const Heads& b) {
  double worst = 0.0;
  for (const auto& [name, t] : a.tensors) {
    if (!b.has(name)) return INFINITY;
    const HeadTensor& u = b.get(name);
    if (u.data.size() != t.data.size()) return INFINITY;
    for (size_t i = 0; i < t.data.size(); ++i) worst = std::max(worst, double(std::abs(t.data[i] - u.data[i])));
  }
  return worst;
}

}  // namespace centerpose_track
