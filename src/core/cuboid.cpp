// Cuboid keypoints in the Objectron order (SPEC section 3).
#include "centerpose_track/core/cuboid.h"

namespace centerpose_track {

Keypoints3d cuboidKeypoints(const Eigen::Vector3d& dimensions) {
  Keypoints3d keypoints;
  const Eigen::Vector3d half = 0.5 * dimensions;
  for (int i = 0; i < kNumKeypoints; ++i) {
    const auto& s = kKeypointSigns[i];
    keypoints[i] = Eigen::Vector3d(s[0] * half.x(), s[1] * half.y(), s[2] * half.z());
  }
  return keypoints;
}

int relabelledKeypoint(const Eigen::Matrix3d& R_old_new, int k) {
  if (k <= 0 || k >= kNumKeypoints) return k;
  const auto& s = kKeypointSigns[k];
  const Eigen::Vector3d old_signs = R_old_new * Eigen::Vector3d(s[0], s[1], s[2]);
  for (int j = 1; j < kNumKeypoints; ++j) {
    const auto& t = kKeypointSigns[j];
    if (old_signs.isApprox(Eigen::Vector3d(t[0], t[1], t[2]))) return j;
  }
  return k;
}

Eigen::Vector3d relativeDimensions(const Eigen::Vector3d& dimensions) {
  return dimensions / dimensions.y();
}

}  // namespace centerpose_track
