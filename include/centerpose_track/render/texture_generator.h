// Procedural textures for the synthetic scenes (issue 3): print-like box faces
// (gradients, stripes, logos, text, barcodes), floors and walls. Each call draws
// a new design from the Rng, so no two objects look alike.
#pragma once

#include <opencv2/core.hpp>

#include "centerpose_track/render/rng.h"

namespace centerpose_track {
namespace render {

// The colours of one product's packaging, shared by all its faces.
struct PackageDesign {
  cv::Scalar base, accent, accent2, text, background2;
  int font = 0;            // cv::HersheyFonts
  int style = 0;           // layout family of the front face
  uint64_t noise_seed = 0;
};

enum class BoxFaceRole { kFront, kBack, kSide, kTopBottom };

PackageDesign samplePackageDesign(Rng& rng);

// One face of a printed cardboard box, size in texels (x = face's right,
// y = face's down as seen from outside).
cv::Mat makeBoxFaceTexture(cv::Size size_px, BoxFaceRole role, const PackageDesign& design,
                           Rng& rng);

// Floor: wood planks, tiles, carpet or concrete, with rugs and papers on it.
// px_per_m sets the scale of planks and tiles.
cv::Mat makeFloorTexture(cv::Size size_px, double px_per_m, Rng& rng);

// Wall: paint or wallpaper with a skirting board at the bottom and framed
// posters, windows or doors. Row 0 is the top of the wall.
cv::Mat makeWallTexture(cv::Size size_px, double px_per_m, Rng& rng);

// Ceiling: bright, nearly uniform.
cv::Mat makeCeilingTexture(cv::Size size_px, Rng& rng);

// Smooth random field in [0, 1]: uniform noise on a cells_x x cells_y grid,
// upsampled bicubically.
cv::Mat smoothNoise(cv::Size size_px, int cells_x, int cells_y, uint64_t seed);

// Adds zero-mean Gaussian noise of sigma (grey levels) to an 8-bit image.
void addPixelNoise(cv::Mat& image_bgr, double sigma, uint64_t seed);

// A random upper-case word of the given length.
std::string randomWord(Rng& rng, int length);

}  // namespace render
}  // namespace centerpose_track
