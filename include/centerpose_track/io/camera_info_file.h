// Camera intrinsics for ROS-free tools: the calibration YAML that ROS's
// camera_calibration writes and camera_info_manager reads, explicit fx,fy,cx,cy,
// or a guess from the horizontal field of view.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "centerpose_track/core/camera.h"

namespace centerpose_track {

// Reads image_width, image_height, camera_matrix (3 x 3, data row-major),
// distortion_model and distortion_coefficients (K and D: the raw image's
// model). false and *error on a missing file or field, or a distortion the
// core cannot project (distortionProblem).
bool loadCameraInfoYaml(const std::string& path, CameraIntrinsics* camera, std::string* error);

// The camera of a tool's options, for frames of image_size: exactly one of a
// calibration file, "fx,fy,cx,cy" (image px) or hfov_deg > 0 (fx = fy from
// the field of view, principal point at the image centre). *note says which
// and, for a guess, that poses are only as good as it. A calibration of
// another size than the frames is an error.
bool cameraFromOptions(const std::string& camera_info_path, const std::string& intrinsics, double hfov_deg,
                       cv::Size image_size, CameraIntrinsics* camera, std::string* note, std::string* error);

}  // namespace centerpose_track
