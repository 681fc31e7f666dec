// Real footage (docs/real_footage.md): the annotated ViSP cube sequence that
// scripts/real_sequences.sh writes (scripts/test.sh runs it first), and
// track_video end to end on its first frames.
//  - The conversion is exact: ViSP's own poses (visp_poses.txt) and model
//    (source/cube.cao), projected here independently, give the annotation's
//    keypoints to 1e-6 px in every frame, in the documented labelling.
//  - The poses are right: corners marked by hand on three frames lie within
//    5 px of the annotation (test/data/real_cube_hand_marked.json).
//  - track_video writes overlay.avi, tracks.csv and summary.txt, and fails
//    with one message on bad input.
//  - The shipped model clears the real-footage bar on the whole sequence, and
//    the first, renders-only model (models/box_synthetic.onnx) does not.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/videoio.hpp>

#include "centerpose_track/io/sequence.h"

namespace fs = std::filesystem;
using namespace centerpose_track;

namespace {

const std::string kSequence = std::string(CPT_SOURCE_DIR) + "/data/real/visp_mbt_cube";

// The real-footage bar (#22 targets; full tracker on the whole sequence).
constexpr double kMinFoundFraction = 0.9;
constexpr double kMinOneIdFraction = 0.9;
constexpr double kMaxCornerError = 0.05;  // normalised (over the image size)
constexpr double kMaxFalseBoxesPerFrame = 0.1;
constexpr double kMinApIou = 0.5;

// Runs a command, returns its exit status and its output (stdout + stderr).
int run(const std::string& command, std::string* output) {
  std::string out;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return -1;
  char buffer[4096];
  while (size_t n = fread(buffer, 1, sizeof buffer, pipe)) out.append(buffer, n);
  const int status = pclose(pipe);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

class RealCube : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    ASSERT_TRUE(loadSequence(kSequence, &sequence_, &error))
        << error << "\n(the real sequences are written by scripts/real_sequences.sh, which scripts/test.sh runs)";
    ASSERT_EQ(sequence_.frames.size(), 218u);
  }
  Sequence sequence_;
};

TEST_F(RealCube, ConversionOfViSPPosesIsExact) {
  // ViSP's model: the cube's 8 points, read here from the copied .cao.
  std::ifstream cao(kSequence + "/source/cube.cao");
  ASSERT_TRUE(cao.good());
  std::vector<double> numbers;
  for (std::string line; std::getline(cao, line);) {
    std::istringstream ss(line.substr(0, line.find('#')));
    for (std::string t; ss >> t;)
      if (t != "V1") numbers.push_back(std::stod(t));
    if (numbers.size() >= 1 + 3 * 8) break;
  }
  ASSERT_EQ(numbers[0], 8);
  cv::Point3d lo(1e9, 1e9, 1e9), hi(-1e9, -1e9, -1e9);
  for (int i = 0; i < 8; ++i) {
    const cv::Point3d p(numbers[1 + 3 * i], numbers[2 + 3 * i], numbers[3 + 3 * i]);
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  // The documented labelling (--up +z --front -y): object x = model +x,
  // object y = model +z, object z = model -y; corner signs over (x, y, z).
  std::vector<cv::Point3d> model_points;
  const cv::Point3d centre = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  model_points.push_back(centre);
  for (int k = 1; k < kNumKeypoints; ++k) {
    const auto& s = kKeypointSigns[k];
    model_points.push_back(centre + cv::Point3d(s[0] * half.x, -s[2] * half.y, s[1] * half.z));
  }
  const cv::Matx33d K(sequence_.camera.fx, 0, sequence_.camera.cx, 0, sequence_.camera.fy, sequence_.camera.cy, 0, 0,
                      1);
  std::ifstream poses(kSequence + "/visp_poses.txt");
  std::string line;
  std::getline(poses, line);  // comment
  int frames = 0;
  double worst_px = 0.0;
  for (int f; poses >> f;) {
    cv::Vec3d t, theta_u;
    poses >> t[0] >> t[1] >> t[2] >> theta_u[0] >> theta_u[1] >> theta_u[2];
    std::vector<cv::Point2d> projected;
    cv::projectPoints(model_points, theta_u, t, K, cv::noArray(), projected);
    ASSERT_LT(f, int(sequence_.frames.size()));
    ASSERT_EQ(sequence_.frames[f].objects.size(), 1u) << "frame " << f;
    const FrameObject& o = sequence_.frames[f].objects[0];
    for (int k = 0; k < kNumKeypoints; ++k)
      worst_px = std::max(worst_px, std::hypot(o.keypoints_px[k].x() - projected[k].x,
                                               o.keypoints_px[k].y() - projected[k].y));
    // The world's z = 0 is the desk: the cube's bottom corners lie on it.
    const Eigen::Isometry3d T_world_object = sequence_.frames[f].T_world_camera * o.T_camera_object;
    for (int k : {1, 2, 5, 6}) {  // y = -1: the bottom face
      const Eigen::Vector3d p = T_world_object * (0.5 * Eigen::Vector3d(kKeypointSigns[k][0], -1,
                                                                          kKeypointSigns[k][2]) * 0.084);
      EXPECT_NEAR(p.z(), 0.0, 1e-6) << "frame " << f << " corner " << k;
    }
    ++frames;
  }
  EXPECT_EQ(frames, 218);
  EXPECT_LT(worst_px, 1e-6);
  EXPECT_EQ(sequence_.objects.at(0).symmetry, ObjectSymmetry::kCube);
  EXPECT_NEAR(sequence_.objects.at(0).dimensions_m.x(), 0.084, 1e-9);
}

TEST_F(RealCube, CornersMarkedByHandAgree) {
  std::ifstream in(std::string(CPT_SOURCE_DIR) + "/test/data/real_cube_hand_marked.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json marks = nlohmann::json::parse(in);
  double sum = 0.0;
  int n = 0;
  for (const auto& m : marks.at("marks")) {
    const int frame = m.at("frame"), k = m.at("keypoint");
    const Eigen::Vector2d hand(m.at("x_px").get<double>(), m.at("y_px").get<double>());
    const double d = (sequence_.frames.at(frame).objects.at(0).keypoints_px[k] - hand).norm();
    EXPECT_LT(d, marks.at("tolerance_px").get<double>()) << "frame " << frame << " keypoint " << k;
    sum += d;
    ++n;
  }
  ASSERT_GE(n, 6);
  std::printf("hand-marked corners: %d, mean distance to the annotation %.2f px\n", n, sum / n);
}

TEST_F(RealCube, TrackVideoRunsEndToEnd) {
  const fs::path out = fs::temp_directory_path() / ("cpt_track_video_" + std::to_string(getpid()));
  fs::remove_all(out);
  char intrinsics[128];
  std::snprintf(intrinsics, sizeof intrinsics, "%.6f,%.6f,%.6f,%.6f", sequence_.camera.fx, sequence_.camera.fy,
                sequence_.camera.cx, sequence_.camera.cy);
  const std::string tool = CPT_TRACK_VIDEO;
  std::string log;
  ASSERT_EQ(run(tool + " --input " + kSequence + "/images --intrinsics " + intrinsics + " --max-frames 30 --output " +
                    out.string(),
                &log),
            0)
      << log;
  std::printf("%s", log.c_str());
  // overlay.avi: 30 decodable frames of the input's size.
  cv::VideoCapture overlay((out / "overlay.avi").string());
  ASSERT_TRUE(overlay.isOpened());
  int overlay_frames = 0;
  for (cv::Mat f; overlay.read(f); ++overlay_frames) ASSERT_EQ(f.size(), cv::Size(640, 480));
  EXPECT_EQ(overlay_frames, 30);
  // tracks.csv: the header's 20 + 18 keypoint columns on every row, frames 0..29.
  std::ifstream csv(out / "tracks.csv");
  std::string header, row;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("frame,stamp_s,track_id,state,score,confidence,", 0), 0u);
  const auto columns = [](const std::string& s) { return std::count(s.begin(), s.end(), ',') + 1; };
  EXPECT_EQ(columns(header), 20 + 18);
  int rows = 0;
  while (std::getline(csv, row)) {
    EXPECT_EQ(columns(row), columns(header));
    const int frame = std::stoi(row.substr(0, row.find(',')));
    EXPECT_GE(frame, 0);
    EXPECT_LT(frame, 30);
    ++rows;
  }
  std::printf("tracks.csv: %d rows over 30 frames\n", rows);
  std::ifstream summary_file(out / "summary.txt");
  const std::string summary((std::istreambuf_iterator<char>(summary_file)), std::istreambuf_iterator<char>());
  EXPECT_NE(summary.find("frames_processed: 30"), std::string::npos) << summary;
  EXPECT_NE(summary.find("id_switches:"), std::string::npos);
  EXPECT_NE(summary.find("ms_per_frame_median:"), std::string::npos);

  // Bad input: exit non-zero with one clear message.
  EXPECT_EQ(run(tool + " --input " + kSequence + "/images --output " + out.string(), &log), 1);
  EXPECT_NE(log.find("missing intrinsics"), std::string::npos) << log;
  EXPECT_EQ(run(tool + " --input " + kSequence + "/annotation.json --hfov-deg 60 --output " + out.string(), &log), 1);
  EXPECT_NE(log.find("neither an image nor a video"), std::string::npos) << log;
  EXPECT_EQ(run(tool + " --input " + kSequence + "/no_such.mp4 --hfov-deg 60 --output " + out.string(), &log), 1);
  EXPECT_NE(log.find("no such file"), std::string::npos) << log;
  EXPECT_EQ(run(tool + " --input " + kSequence + "/images --hfov-deg 60 --model " + kSequence +
                    "/check.csv --output " + out.string(),
                &log),
            1);
  EXPECT_NE(log.find("description"), std::string::npos) << log;

  // The tracker's options reach the tracker: no score is above 1, so no track
  // is born (the default 0.3 tracks the cube in these frames, above).
  ASSERT_EQ(run(tool + " --input " + kSequence + "/images --intrinsics " + intrinsics +
                    " --max-frames 10 --overlay none --new-thresh 1 --output " + out.string(),
                &log),
            0)
      << log;
  std::ifstream unborn(out / "tracks.csv");
  int unborn_rows = -1;  // the header
  for (std::string line; std::getline(unborn, line);) ++unborn_rows;
  EXPECT_EQ(unborn_rows, 0);
  EXPECT_EQ(run(tool + " --input " + kSequence + "/images --hfov-deg 60 --new-thresh 1.5 --output " + out.string(),
                &log),
            2);
  EXPECT_NE(log.find("--new-thresh"), std::string::npos) << log;
  fs::remove_all(out);
}

// One model's numbers on the whole sequence, per row (frame_by_frame, full),
// counted as scripts/real_footage_table.py counts them.
struct RealScore {
  int frames = 0;       // frames of the sequence
  int found = 0;        // frames with a box matched to the cube
  int false_boxes = 0;  // boxes matched to nothing
  int one_id = 0;       // found frames held by the most frequent track id
  double corner_error_median = NAN;
  double ap_iou = NAN;
};

std::map<std::string, RealScore> scoreModel(const std::string& model, std::string* log) {
  const fs::path out = fs::temp_directory_path() / ("cpt_real_score_" + std::to_string(getpid()));
  fs::remove_all(out);
  std::map<std::string, RealScore> scores;
  if (run(std::string(CPT_EVALUATE) + " --sequences " + kSequence + " --model " + model +
              " --rows frame_by_frame,full --tables 1 --metric-scale plane --flip-test alternate --out-dir " +
              out.string(),
          log) != 0)
    return scores;
  std::ifstream csv(out / "per_frame.csv");
  std::string line;
  std::getline(csv, line);
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string cell; std::getline(hs, cell, ',');) header.push_back(cell);
  const auto column = [&](const std::string& name) {
    return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  std::map<std::string, std::set<int>> found_frames;
  std::map<std::string, std::map<std::string, int>> id_frames;
  std::map<std::string, std::vector<double>> corner_errors;
  while (std::getline(csv, line)) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) cells.push_back(cell);
    const std::string& method = cells.at(column("method"));
    RealScore& s = scores[method];
    if (cells.at(column("gt_id")) == "-1") {
      ++s.false_boxes;
      continue;
    }
    found_frames[method].insert(std::stoi(cells.at(column("frame"))));
    if (cells.at(column("track_id")) != "-1") ++id_frames[method][cells.at(column("track_id"))];
    corner_errors[method].push_back(std::stod(cells.at(column("corner_error_norm"))));
  }
  std::ifstream summary_file(out / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(summary_file);
  for (const char* method : {"frame_by_frame", "full"}) {
    RealScore& s = scores[method];
    s.frames = summary.at("num_frames").get<int>();
    s.found = static_cast<int>(found_frames[method].size());
    for (const auto& [id, n] : id_frames[method]) s.one_id = std::max(s.one_id, n);
    auto& e = corner_errors[method];
    if (!e.empty()) {
      std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
      s.corner_error_median = e[e.size() / 2];
    }
    s.ap_iou = summary.at("table1").at(method).at("ap_iou").get<double>();
    std::printf("%s %s: found %d of %d frames, %d false boxes, one id %d, corner error median %.4f, AP@0.5 %.3f\n",
                fs::path(model).filename().c_str(), method, s.found, s.frames, s.false_boxes, s.one_id,
                s.corner_error_median, s.ap_iou);
  }
  fs::remove_all(out);
  return scores;
}

// The bar the shipped model must clear on the real cube (full tracker, the
// node's default flip mode), set below its measured numbers with margin
// (models/README.md) and above the first, renders-only model's.
bool clearsTheBar(const RealScore& s, std::string* why) {
  std::ostringstream w;
  if (s.found < kMinFoundFraction * s.frames) w << "found in " << s.found << " of " << s.frames << " frames; ";
  if (s.one_id < kMinOneIdFraction * s.found) w << "one id holds " << s.one_id << " of " << s.found << "; ";
  if (!(s.corner_error_median <= kMaxCornerError)) w << "corner error median " << s.corner_error_median << "; ";
  if (s.false_boxes > kMaxFalseBoxesPerFrame * s.frames) w << s.false_boxes << " false boxes; ";
  if (!(s.ap_iou >= kMinApIou)) w << "AP@0.5 " << s.ap_iou << "; ";
  *why = w.str();
  return why->empty();
}

TEST_F(RealCube, ShippedModelFindsTheRealCube) {
  std::string log;
  const auto scores = scoreModel(std::string(CPT_SOURCE_DIR) + "/models/box.onnx", &log);
  ASSERT_TRUE(scores.count("full")) << log;
  std::string why;
  EXPECT_TRUE(clearsTheBar(scores.at("full"), &why)) << why;
  // The tracker ahead of frame by frame (AP, or found frames at equal AP).
  EXPECT_GE(scores.at("full").ap_iou, scores.at("frame_by_frame").ap_iou);
}

TEST_F(RealCube, RendersOnlyModelMissesTheBar) {
  // The bar means something: the first model, trained on renders only,
  // boxes the cube's shape wrong and the hand, and must not clear it.
  std::string log;
  const auto scores = scoreModel(std::string(CPT_SOURCE_DIR) + "/models/box_synthetic.onnx", &log);
  ASSERT_TRUE(scores.count("full")) << log;
  std::string why;
  EXPECT_FALSE(clearsTheBar(scores.at("full"), &why));
  std::printf("box_synthetic misses the bar: %s\n", why.c_str());
}

}  // namespace
