// Box faces that look like packaging (domain randomisation): one design drawn on
// the box's unfolded net, so bands, photos and text run over an edge onto the
// next face, with photos, object pictures, text in real fonts, logos, colour
// bands, barcodes and tables.
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "centerpose_track/render/photo_library.h"
#include "centerpose_track/render/rng.h"

namespace centerpose_track {
namespace render {

// The six unshaded face textures in the order of kCuboidFaces (front, back,
// right, left, top, bottom), each oriented like the face quads of scene.cpp
// (column along u, row along v). photos may be null.
std::vector<cv::Mat> makePackagingTextures(const Eigen::Vector3d& dimensions_m, double texels_per_m,
                                           const PhotoLibrary* photos, Rng& rng);

// Text of height_px with its baseline-left at origin, in a random listed font
// (Hershey if there is none); returns its width in pixels.
int drawPrintedText(cv::Mat& image, const std::string& text, cv::Point origin, int height_px,
                    const cv::Scalar& colour, const PhotoLibrary* photos, size_t font_pick);

}  // namespace render
}  // namespace centerpose_track
