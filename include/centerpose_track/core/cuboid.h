// The cuboid and the Objectron keypoint order, defined once for the whole package
// (SPEC section 3). Object frame: x right, y up, +z the front face; the origin is
// the cuboid's centre. Keypoint 0 is the centre, keypoints 1..8 are the corners
// over (x, y, z) in {-, +}^3 in lexicographic order.
#pragma once

#include <array>
#include <utility>

#include <Eigen/Core>

namespace centerpose_track {

constexpr int kNumCorners = 8;    // cuboid corners, keypoints 1..8
constexpr int kNumKeypoints = 9;  // centre + 8 corners

// Sign of each axis for corner keypoint i (1..8); index 0 (the centre) is all zero.
// Lexicographic over (x, y, z): 1(---) 2(--+) 3(-+-) 4(-++) 5(+--) 6(+-+) 7(++-) 8(+++).
constexpr std::array<std::array<int, 3>, kNumKeypoints> kKeypointSigns = {{
    {{0, 0, 0}},
    {{-1, -1, -1}}, {{-1, -1, +1}}, {{-1, +1, -1}}, {{-1, +1, +1}},
    {{+1, -1, -1}}, {{+1, -1, +1}}, {{+1, +1, -1}}, {{+1, +1, +1}},
}};

// Corner index (0-based, corner keypoint i + 1) that takes corner i's place
// when the cuboid turns half a turn about its up axis (y): x and z change sign,
// i.e. the x and z bits of i flip. The box in space is the same; only the
// labels (front <-> back) differ.
constexpr int halfTurnAboutUpCorner(int i) { return i ^ 0b101; }

// Corner index (0-based) that takes corner i's place when the labels turn a
// quarter about up: the new corner (sx, sy, sz) is the old (sz, sy, -sx), and the
// new x and z dimensions are the old z and x. A network trained on canonical
// labels (front towards the camera) changes its labels so as the view passes
// 45 degrees from a face. Two quarter turns are a half turn.
constexpr int quarterTurnAboutUpCorner(int i) { return ((i & 1) << 2) | (i & 0b010) | (((i >> 2) & 1) ^ 1); }
constexpr int turnAboutUpCorner(int i, int quarter_turns) {
  return quarter_turns % 4 == 0 ? i : turnAboutUpCorner(quarterTurnAboutUpCorner(i), quarter_turns - 1);
}
static_assert(turnAboutUpCorner(3, 2) == halfTurnAboutUpCorner(3), "two quarter turns are a half turn");
static_assert(turnAboutUpCorner(6, 4) == 6, "four quarter turns are none");

// Corner index (0-based) that takes corner i's place in the mirror image
// (x -> -x): the x bit of i flips. The training's flip augmentation and the
// flip test (flip_test.h) relabel the corners with it.
constexpr int mirrorXCorner(int i) { return i ^ 0b100; }

// The 12 edges as keypoint index pairs: 4 along x, 4 along y, 4 along z.
constexpr std::array<std::pair<int, int>, 12> kCuboidEdges = {{
    {1, 5}, {2, 6}, {3, 7}, {4, 8},  // x
    {1, 3}, {5, 7}, {2, 4}, {6, 8},  // y
    {1, 2}, {3, 4}, {5, 6}, {7, 8},  // z
}};

// The 6 faces as keypoint indices, each listed counter-clockwise when seen from
// outside the cuboid (so its outward normal follows the right-hand rule).
constexpr std::array<std::array<int, 4>, 6> kCuboidFaces = {{
    {{2, 6, 8, 4}},  // +z front
    {{5, 1, 3, 7}},  // -z back
    {{5, 7, 8, 6}},  // +x right
    {{1, 2, 4, 3}},  // -x left
    {{3, 4, 8, 7}},  // +y top
    {{1, 5, 6, 2}},  // -y bottom
}};

// Outward unit normal (object frame) of each face in kCuboidFaces.
constexpr std::array<std::array<int, 3>, 6> kCuboidFaceNormals = {{
    {{0, 0, 1}}, {{0, 0, -1}}, {{1, 0, 0}}, {{-1, 0, 0}}, {{0, 1, 0}}, {{0, -1, 0}},
}};

using Keypoints3d = std::array<Eigen::Vector3d, kNumKeypoints>;
using Keypoints2d = std::array<Eigen::Vector2d, kNumKeypoints>;

// The 9 keypoints in the object frame for dimensions (width x, height y, depth z),
// in whatever unit the dimensions are (metres, or relative with height = 1).
Keypoints3d cuboidKeypoints(const Eigen::Vector3d& dimensions);

// Keypoint k (1..8) of the labelling R_new = R_old R_old_new (R_old_new a
// signed permutation of determinant 1): the old keypoint at the signs
// R_old_new * sign_k; k itself for 0 or a matrix that is no such permutation.
int relabelledKeypoint(const Eigen::Matrix3d& R_old_new, int k);

// Relative dimensions (height = 1) from any dimensions: (w / h, 1, d / h).
Eigen::Vector3d relativeDimensions(const Eigen::Vector3d& dimensions);

// Volume of a cuboid with the given dimensions.
inline double cuboidVolume(const Eigen::Vector3d& dimensions) {
  return dimensions.x() * dimensions.y() * dimensions.z();
}

}  // namespace centerpose_track
