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

Eigen::Vector3d relativeDimensions(const Eigen::Vector3d& dimensions) {
  return dimensions / dimensions.y();
}

}  // namespace centerpose_track
