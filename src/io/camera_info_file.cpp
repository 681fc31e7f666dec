// Camera intrinsics from a calibration YAML, explicit numbers or a field of
// view (camera_info_file.h), checked the way the nodelet checks CameraInfo.
#include "centerpose_track/io/camera_info_file.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace centerpose_track {

bool loadCameraInfoYaml(const std::string& path, CameraIntrinsics* camera, std::string* error) {
  try {
    const YAML::Node root = YAML::LoadFile(path);
    CameraIntrinsics c;
    c.width = root["image_width"].as<int>();
    c.height = root["image_height"].as<int>();
    const std::vector<double> K = root["camera_matrix"]["data"].as<std::vector<double>>();
    if (K.size() != 9) throw std::runtime_error("camera_matrix needs 9 numbers");
    c.fx = K[0], c.cx = K[2], c.fy = K[4], c.cy = K[5];
    std::vector<double> D;
    if (root["distortion_coefficients"]) D = root["distortion_coefficients"]["data"].as<std::vector<double>>();
    const std::string model = root["distortion_model"] ? root["distortion_model"].as<std::string>() : "";
    const std::string problem = distortionProblem(model, D, "undistort the frames first and give K without D");
    if (!problem.empty()) throw std::runtime_error(problem);
    bool all_zero = true;
    for (double d : D) all_zero = all_zero && d == 0.0;
    if (!all_zero) c.distortion = D;
    if (!c.isValid()) throw std::runtime_error("the image size or the focal lengths are not positive and finite");
    *camera = c;
    return true;
  } catch (const std::exception& e) {
    *error = "camera calibration " + path + ": " + e.what();
    return false;
  }
}

bool cameraFromOptions(const std::string& camera_info_path, const std::string& intrinsics, double hfov_deg,
                       cv::Size image_size, CameraIntrinsics* camera, std::string* note, std::string* error) {
  const int given = int(!camera_info_path.empty()) + int(!intrinsics.empty()) + int(hfov_deg > 0);
  if (given == 0) {
    *error = "missing intrinsics: give --camera-info FILE.yaml, --intrinsics fx,fy,cx,cy or --hfov-deg D";
    return false;
  }
  if (given > 1) {
    *error = "give only one of --camera-info, --intrinsics and --hfov-deg";
    return false;
  }
  char text[200];
  if (!camera_info_path.empty()) {
    if (!loadCameraInfoYaml(camera_info_path, camera, error)) return false;
    if (camera->width != image_size.width || camera->height != image_size.height) {
      *error = "the calibration " + camera_info_path + " is for " + std::to_string(camera->width) + " x " +
               std::to_string(camera->height) + " images, the frames are " + std::to_string(image_size.width) +
               " x " + std::to_string(image_size.height);
      return false;
    }
    std::snprintf(text, sizeof text, "intrinsics from %s (fx %.1f fy %.1f cx %.1f cy %.1f px, %s)",
                  camera_info_path.c_str(), camera->fx, camera->fy, camera->cx, camera->cy,
                  camera->hasDistortion() ? "with distortion" : "no distortion");
  } else if (!intrinsics.empty()) {
    std::vector<double> v;
    std::stringstream ss(intrinsics);
    for (std::string item; std::getline(ss, item, ',');) {
      try {
        v.push_back(std::stod(item));
      } catch (const std::exception&) {
        v.clear();
        break;
      }
    }
    if (v.size() != 4) {
      *error = "--intrinsics needs four numbers fx,fy,cx,cy (image px), got '" + intrinsics + "'";
      return false;
    }
    *camera = CameraIntrinsics::pinhole(image_size.width, image_size.height, v[0], v[2], v[3]);
    camera->fy = v[1];
    std::snprintf(text, sizeof text, "intrinsics given (fx %.1f fy %.1f cx %.1f cy %.1f px, no distortion)", v[0],
                  v[1], v[2], v[3]);
  } else {
    if (!(hfov_deg < 179.0)) {
      *error = "--hfov-deg must be between 0 and 179";
      return false;
    }
    const double focal_px = 0.5 * image_size.width / std::tan(0.5 * hfov_deg * M_PI / 180.0);
    *camera = CameraIntrinsics::pinhole(image_size.width, image_size.height, focal_px, 0.5 * (image_size.width - 1),
                                        0.5 * (image_size.height - 1));
    std::snprintf(text, sizeof text,
                  "intrinsics GUESSED from --hfov-deg %.1f (fx = fy = %.1f px, centred, no distortion): poses and "
                  "angles are only as good as this guess",
                  hfov_deg, focal_px);
  }
  if (!camera->isValid()) {
    *error = "the intrinsics are not valid (focal lengths must be positive and finite)";
    return false;
  }
  *note = text;
  return true;
}

}  // namespace centerpose_track
