// annotate_with_visp: turns real footage of a box with a ViSP model (.cao), a
// ViSP tracker/camera configuration (.xml) and the box's pose in the first frame
// (.pos: translation in metres and theta-u, camera <- model) into an annotated
// sequence (docs/sequence_format.md). ViSP's model-based tracker (edges + KLT)
// follows the box from frame to frame; each pose is converted to the package's
// object frame (centre origin, y up, z front) and annotated like a render.
//
// It also writes what a person needs to check the poses: source/ (the three
// input files), visp_poses.txt (ViSP's
// own pose vectors, for an independent conversion test) and check.csv (per
// frame: ViSP's projection error in degrees, the KLT points, and the mean
// distance in image px from the projected visible edges to the nearest image
// edge, an independent residual).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <boost/program_options.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpImageConvert.h>
#include <visp3/core/vpPoseVector.h>
#include <visp3/mbt/vpMbGenericTracker.h>

#include "centerpose_track/core/cuboid.h"
#include "centerpose_track/io/sequence.h"
#include "centerpose_track/render/known_pose_annotation.h"

namespace po = boost::program_options;
namespace fs = std::filesystem;
using namespace centerpose_track;

namespace {

// The 3D points of a .cao model (the "V1" format: a point count, then x y z per
// point; '#' starts a comment). Only the points are needed: their bounding box.
std::vector<Eigen::Vector3d> readCaoPoints(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read the model " + path);
  std::vector<std::string> tokens;
  std::string line;
  while (std::getline(in, line)) {
    line = line.substr(0, line.find('#'));
    std::istringstream ss(line);
    std::string t;
    while (ss >> t) tokens.push_back(t);
    if (tokens.size() > 1 && tokens.size() >= 2 + 3 * std::stoul(tokens[1])) break;
  }
  if (tokens.size() < 2 || tokens[0] != "V1") throw std::runtime_error(path + " is not a V1 .cao model");
  const size_t n = std::stoul(tokens[1]);
  if (tokens.size() < 2 + 3 * n) throw std::runtime_error(path + ": fewer points than announced");
  std::vector<Eigen::Vector3d> points;
  for (size_t i = 0; i < n; ++i)
    points.emplace_back(std::stod(tokens[2 + 3 * i]), std::stod(tokens[3 + 3 * i]), std::stod(tokens[4 + 3 * i]));
  return points;
}

// "+x", "-z", ... as a unit vector of the model frame.
Eigen::Vector3d axisFromName(const std::string& name) {
  if (name.size() != 2 || (name[0] != '+' && name[0] != '-') || name[1] < 'x' || name[1] > 'z')
    throw std::runtime_error("an axis is one of +x -x +y -y +z -z, not '" + name + "'");
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  a[name[1] - 'x'] = name[0] == '+' ? 1.0 : -1.0;
  return a;
}

Eigen::Isometry3d toEigen(const vpHomogeneousMatrix& M) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = M[r][c];
    T.translation()[r] = M[r][3];
  }
  return T;
}

// Mean distance (px) from points sampled on the projected visible edges to the
// nearest Canny edge of the image; NaN when no edge is visible. Both corners of
// a visible edge are visible (a convex box), so the corners' flags decide.
double edgeResidualPx(const cv::Mat& grey, const FrameObject& object) {
  cv::Mat edges, distance;
  cv::Canny(grey, edges, 40, 120);
  cv::distanceTransform(255 - edges, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  std::vector<float> samples;
  for (const auto& [a, b] : kCuboidEdges) {
    if (!object.keypoint_visible[a] || !object.keypoint_visible[b]) continue;
    const Eigen::Vector2d pa = object.keypoints_px[a], pb = object.keypoints_px[b];
    for (double t = 0.15; t <= 0.851; t += 0.05) {  // away from the corners
      const Eigen::Vector2d p = pa + t * (pb - pa);
      const int u = int(std::lround(p.x())), v = int(std::lround(p.y()));
      // Capped: an edge hidden by the hand or out of focus counts 10 px, not more.
      if (u >= 0 && v >= 0 && u < grey.cols && v < grey.rows) samples.push_back(std::min(distance.at<float>(v, u), 10.f));
    }
  }
  if (samples.empty()) return std::nan("");
  double sum = 0.0;
  for (float d : samples) sum += d;
  return sum / samples.size();
}

}  // namespace

int main(int argc, char** argv) {
  po::options_description opts(
      "annotate_with_visp: an annotated sequence from real footage, ViSP's model-based tracker and a first pose");
  std::string images, config, model, init_pose, output, name, category, up, front, symmetry;
  double frame_rate = 30.0;
  int max_frames = 0;
  opts.add_options()("help,h", "this help")(
      "images", po::value(&images)->required(), "the frames: a glob, e.g. 'DIR/image*.pgm' (sorted by name)")(
      "config", po::value(&config)->required(), "ViSP tracker + camera configuration (.xml)")(
      "model", po::value(&model)->required(), "ViSP model of the box (.cao; its points' bounding box is the cuboid)")(
      "init-pose", po::value(&init_pose)->required(), "pose of the model in the first frame (.pos: tx ty tz tux tuy tuz)")(
      "output", po::value(&output)->required(), "sequence folder to write")(
      "name", po::value(&name)->default_value(""), "sequence name (default: the output folder's name)")(
      "category", po::value(&category)->default_value("box"), "object category")(
      "up", po::value(&up)->default_value("+z"), "model axis pointing up, away from the support")(
      "front", po::value(&front)->default_value("-y"), "model axis of the box's front (the object's +z)")(
      "symmetry", po::value(&symmetry)->default_value("none"), "none or cube (24 equivalent labellings)")(
      "frame-rate", po::value(&frame_rate)->default_value(30.0), "frames per second (stamps = index / rate)")(
      "max-frames", po::value(&max_frames)->default_value(0), "at most this many frames (0: all)");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, opts), vm);
    if (vm.count("help")) {
      std::cout << opts << "\n";
      return 0;
    }
    po::notify(vm);
  } catch (const std::exception& e) {
    std::cerr << "annotate_with_visp: " << e.what() << "\n" << opts << "\n";
    return 2;
  }

  try {
    std::vector<cv::String> files;
    cv::glob(images, files, false);
    std::sort(files.begin(), files.end());
    if (files.empty()) throw std::runtime_error("no image matches " + images);
    if (max_frames > 0 && int(files.size()) > max_frames) files.resize(max_frames);
    if (symmetry != "none" && symmetry != "cube") throw std::runtime_error("--symmetry is none or cube");

    // 1. The cuboid: the model points' bounding box, its axes from --up/--front.
    const std::vector<Eigen::Vector3d> points = readCaoPoints(model);
    Eigen::Vector3d lo = points.front(), hi = points.front();
    for (const auto& p : points) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    const Eigen::Vector3d y_axis = axisFromName(up), z_axis = axisFromName(front);
    if (std::abs(y_axis.dot(z_axis)) > 0.5) throw std::runtime_error("--up and --front must be different axes");
    Eigen::Isometry3d T_model_object = Eigen::Isometry3d::Identity();  // object frame in the model frame
    T_model_object.linear().col(0) = y_axis.cross(z_axis);
    T_model_object.linear().col(1) = y_axis;
    T_model_object.linear().col(2) = z_axis;
    T_model_object.translation() = 0.5 * (lo + hi);
    const Eigen::Vector3d size_model = hi - lo;
    const Eigen::Vector3d dimensions_m = (T_model_object.linear().transpose() * size_model).cwiseAbs();

    // 2. ViSP's tracker, started from the first pose.
    vpMbGenericTracker tracker(1, vpMbGenericTracker::EDGE_TRACKER | vpMbGenericTracker::KLT_TRACKER);  // one camera
    tracker.loadConfigFile(config, false);
    tracker.loadModel(model);
    tracker.setProjectionErrorComputation(true);
    vpCameraParameters cam;
    tracker.getCameraParameters(cam);
    std::ifstream pose_in(init_pose);
    std::vector<double> pv;
    for (double x; pose_in >> x;) pv.push_back(x);
    if (pv.size() != 6) throw std::runtime_error(init_pose + " must hold 6 numbers (tx ty tz tux tuy tuz)");
    vpHomogeneousMatrix cMo(vpPoseVector(pv[0], pv[1], pv[2], pv[3], pv[4], pv[5]));

    fs::create_directories(fs::path(output) / "images");
    // Provenance: the inputs beside the result, so a check needs nothing else.
    fs::create_directories(fs::path(output) / "source");
    for (const std::string& f : {config, model, init_pose})
      fs::copy_file(f, fs::path(output) / "source" / fs::path(f).filename(), fs::copy_options::overwrite_existing);
    Sequence seq;
    seq.name = name.empty() ? fs::path(output).filename().string() : name;
    seq.category = category;
    seq.frame_rate = frame_rate;
    std::ofstream poses_out(fs::path(output) / "visp_poses.txt");
    std::ofstream check_out(fs::path(output) / "check.csv");
    poses_out << "# frame tx ty tz tux tuy tuz: ViSP's cMo (camera <- model) per frame\n";
    check_out << "frame,projection_error_deg,klt_points,edge_residual_px\n";

    SequenceObject object;
    object.id = 0;
    object.category = category;
    object.dimensions_m = dimensions_m;
    object.symmetry = symmetry == "cube" ? ObjectSymmetry::kCube : ObjectSymmetry::kNone;
    std::vector<double> residuals, proj_errors;
    vpImage<unsigned char> I;  // outlives the loop: the tracker keeps a pointer to its last image
    for (size_t i = 0; i < files.size(); ++i) {
      const cv::Mat grey = cv::imread(files[i], cv::IMREAD_GRAYSCALE);
      if (grey.empty()) throw std::runtime_error("cannot read " + files[i]);
      vpImageConvert::convert(grey, I);
      if (i == 0) {
        seq.camera = CameraIntrinsics::pinhole(grey.cols, grey.rows, cam.get_px(), cam.get_u0(), cam.get_v0());
        seq.camera.fy = cam.get_py();
        tracker.initFromPose(I, cMo);
        // The given first pose is a starting point (clicked or saved): fit it
        // to the first frame's edges like every later frame.
        for (int k = 0; k < 3; ++k) tracker.track(I);
      } else {
        tracker.track(I);
      }
      tracker.getPose(cMo);
      const vpPoseVector p(cMo);
      poses_out << i;
      for (int k = 0; k < 6; ++k) poses_out << ' ' << std::setprecision(12) << p[k];
      poses_out << '\n';

      const Eigen::Isometry3d T_camera_object = toEigen(cMo) * T_model_object;
      // 3. World: z up, the support plane z = 0 under the box (its bottom face),
      //    fixed to the box, which stands still; x along the object's x.
      if (i == 0) {
        object.T_world_object = Eigen::Isometry3d::Identity();
        object.T_world_object.linear() << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // object y -> world z
        object.T_world_object.translation() = Eigen::Vector3d(0, 0, 0.5 * dimensions_m.y());
      }
      SequenceFrame frame;
      frame.index = int(i);
      char image_name[32];
      std::snprintf(image_name, sizeof image_name, "images/%06zu.png", i);
      frame.image = image_name;
      frame.stamp = i / frame_rate;
      frame.T_world_camera = object.T_world_object * T_camera_object.inverse();
      const auto annotated = render::annotateKnownPose(object.id, seq.camera, T_camera_object, dimensions_m);
      double residual = std::nan("");
      if (annotated) {
        frame.objects.push_back(*annotated);
        residual = edgeResidualPx(grey, *annotated);
      }
      if (!cv::imwrite((fs::path(output) / frame.image).string(), grey))
        throw std::runtime_error("cannot write into " + output);
      seq.frames.push_back(frame);
      const double projection_error = tracker.getProjectionError();
      check_out << i << ',' << projection_error << ',' << tracker.getKltNbPoints() << ',' << residual << '\n';
      if (std::isfinite(residual)) residuals.push_back(residual);
      if (std::isfinite(projection_error)) proj_errors.push_back(projection_error);
    }
    seq.objects.push_back(object);
    std::string error;
    if (!saveSequence(output, seq, &error)) throw std::runtime_error(error);
    const auto median = [](std::vector<double> v) {
      if (v.empty()) return std::nan("");
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    const auto worst = [](const std::vector<double>& v) {
      return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end());
    };
    std::printf(
        "annotate_with_visp: %zu frames -> %s (box %.3f x %.3f x %.3f m)\n"
        "  edge residual: median %.2f px, worst frame %.2f px; ViSP projection error: median %.1f deg, worst %.1f "
        "deg\n",
        files.size(), output.c_str(), dimensions_m.x(), dimensions_m.y(), dimensions_m.z(), median(residuals),
        worst(residuals), median(proj_errors), worst(proj_errors));
    return 0;
  } catch (const vpException& e) {
    std::cerr << "annotate_with_visp: ViSP: " << e.getStringMessage() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "annotate_with_visp: " << e.what() << "\n";
  }
  return 1;
}
