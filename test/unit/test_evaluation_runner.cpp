// The Table I / Table II evaluation (paper sec. IV-C, IV-D; SPEC 7) on small
// hand-made sequences in memory (a camera orbiting two static boxes) with the
// simulated network, plus the ONNX path on the tiny test fixture.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "centerpose_track/eval/evaluation_runner.h"

using namespace centerpose_track;

namespace {

// World z up; the object's y (up) along world z, its front (+z) along world -y.
Eigen::Isometry3d standingObject(const Eigen::Vector3d& base_world, double height_m, double yaw_rad) {
  Eigen::Matrix3d upright;
  upright << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix() * upright;
  T.translation() = base_world + Eigen::Vector3d(0, 0, height_m / 2);
  return T;
}

// REP-103 optical frame at `eye` looking at `target` (x right, y down, z forward).
Eigen::Isometry3d lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

// Two static boxes seen from a camera on a slow arc.
Sequence orbitSequence(const std::string& name, int num_frames, double arc_rad, int width = 640,
                       int height = 480) {
  Sequence s;
  s.name = name;
  s.category = "box";
  s.camera.width = width;
  s.camera.height = height;
  s.camera.fx = s.camera.fy = 500.0 * width / 640.0;
  s.camera.cx = width / 2.0;
  s.camera.cy = height / 2.0;
  SequenceObject a, b;
  a.id = 1;
  a.dimensions_m = Eigen::Vector3d(0.20, 0.30, 0.15);
  a.T_world_object = standingObject(Eigen::Vector3d(-0.16, 0.0, 0.0), 0.30, 0.3);
  b.id = 2;
  b.dimensions_m = Eigen::Vector3d(0.16, 0.22, 0.12);
  b.T_world_object = standingObject(Eigen::Vector3d(0.17, 0.05, 0.0), 0.22, -0.4);
  s.objects = {a, b};
  for (int k = 0; k < num_frames; ++k) {
    const double azimuth = -M_PI / 2 + arc_rad * (k / double(std::max(1, num_frames - 1)) - 0.5);
    const Eigen::Vector3d eye(1.3 * std::cos(azimuth), 1.3 * std::sin(azimuth), 0.7);
    SequenceFrame f;
    f.index = k;
    f.image = "images/" + std::to_string(k) + ".png";
    f.stamp = k / 30.0;
    f.T_world_camera = lookAt(eye, Eigen::Vector3d(0, 0, 0.12));
    for (const SequenceObject& o : s.objects) {
      FrameObject fo;
      fo.id = o.id;
      fo.T_camera_object = f.T_world_camera.inverse() * o.T_world_object;
      EXPECT_TRUE(projectCuboid(s.camera, fo.T_camera_object, o.dimensions_m, &fo.keypoints_px));
      Eigen::Vector2d lo = fo.keypoints_px[1], hi = fo.keypoints_px[1];
      for (int i = 1; i < kNumKeypoints; ++i) {
        lo = lo.cwiseMin(fo.keypoints_px[i]);
        hi = hi.cwiseMax(fo.keypoints_px[i]);
      }
      EXPECT_GT(lo.minCoeff(), 0.0);  // fully in view
      EXPECT_LT(hi.x(), width);
      EXPECT_LT(hi.y(), height);
      fo.box_px << lo.x(), lo.y(), hi.x(), hi.y();
      fo.keypoint_visible.fill(true);
      fo.visible_fraction = 1.0;
      f.objects.push_back(fo);
    }
    s.frames.push_back(f);
  }
  return s;
}

EvaluationOptions noiselessOptions() {
  EvaluationOptions o;
  o.network = "simulated";
  o.sim_input_size = 512;
  o.sim.displacement_sigma_px = 0.0;
  o.sim.heatmap_sigma_px = 0.0;
  o.sim.dimension_sigma = 0.0;
  o.sim.tracking_sigma_px = 0.0;
  return o;
}

EvaluationOptions noisyOptions() {
  EvaluationOptions o = noiselessOptions();
  o.sim.displacement_sigma_px = 4.0;
  o.sim.heatmap_sigma_px = 4.0;
  o.sim.dimension_sigma = 0.05;
  o.sim.tracking_sigma_px = 1.0;
  return o;
}

const RunResult& row(const std::vector<RunResult>& rows, const std::string& key) {
  for (const RunResult& r : rows)
    if (r.run.key == key) return r;
  throw std::runtime_error("no row " + key);
}

// The records of one frame.
std::vector<FrameRecord> recordsAt(const RunResult& r, int frame) {
  std::vector<FrameRecord> out;
  for (const FrameRecord& rec : r.records)
    if (rec.frame == frame && rec.sequence == 0) out.push_back(rec);
  return out;
}

std::vector<std::string> readLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

}  // namespace

// Every box right in every row, from each track's first frame.
TEST(EvaluationRunnerTest, NoiselessSimulatedNetworkGivesApOneInEveryRow) {
  const std::vector<Sequence> sequences = {orbitSequence("a", 20, 0.4), orbitSequence("b", 15, -0.3)};
  EvaluationResult result;
  std::string error;
  ASSERT_TRUE(runEvaluation(sequences, {}, noiselessOptions(), tableOneRuns(), tableTwoRuns(), &result, &error))
      << error;
  ASSERT_EQ(result.table1.size(), 4u);
  ASSERT_EQ(result.table2.size(), 4u);
  EXPECT_EQ(result.num_frames, 35);
  EXPECT_FALSE(result.prior_used);
  for (const auto* table : {&result.table1, &result.table2}) {
    for (const RunResult& r : *table) {
      SCOPED_TRACE(r.run.key);
      EXPECT_EQ(r.report.num_ground_truths, 70);
      EXPECT_EQ(r.report.num_matched, 70);
      EXPECT_NEAR(r.report.ap_iou, 1.0, 1e-9);
      EXPECT_NEAR(r.report.ap_azimuth, 1.0, 1e-9);
      EXPECT_NEAR(r.report.ap_elevation, 1.0, 1e-9);
      EXPECT_GT(r.report.mean_iou, 0.9);
      EXPECT_LT(r.report.mean_corner_error_norm, 0.005);
      EXPECT_GT(r.report.consistency, 0.9);
    }
  }
}

// Asked for, every row gets its AP's scene interval and the note each tracker
// row's paired difference from frame by frame; the CSV carries the interval.
TEST(EvaluationRunnerTest, SceneIntervalsWhenAsked) {
  const std::vector<Sequence> sequences = {orbitSequence("a", 12, 0.3), orbitSequence("b", 12, -0.2),
                                           orbitSequence("c", 12, 0.5)};
  EvaluationOptions options = noisyOptions();
  options.bootstrap.resamples = 200;
  EvaluationResult result;
  std::string error;
  ASSERT_TRUE(runEvaluation(sequences, {}, options, tableOneRuns(), {}, &result, &error)) << error;
  for (const RunResult& r : result.table1) {
    SCOPED_TRACE(r.run.key);
    ASSERT_TRUE(r.report.ap_iou_interval.valid());
    EXPECT_LE(r.report.ap_iou_interval.low, r.report.ap_iou + 1e-12);
    EXPECT_GE(r.report.ap_iou_interval.high, r.report.ap_iou - 1e-12);
    EXPECT_EQ(r.report.ground_truths_per_sequence.size(), 3u);
  }
  const std::string& note = result.notes.back();
  EXPECT_NE(note.find("over 200 resamples"), std::string::npos) << note;
  EXPECT_NE(note.find("minus frame by frame"), std::string::npos) << note;
  EXPECT_NE(formatCsvTable(result.table1).find("ap_iou_low,ap_iou_high"), std::string::npos);
  EXPECT_NE(formatMarkdownTable("t", result.table1, options.eval, {}).find("AP 95 % (scenes)"), std::string::npos);
  // Off (the library's default): no interval, no column.
  ASSERT_TRUE(runEvaluation(sequences, {}, noisyOptions(), tableOneRuns(), {}, &result, &error)) << error;
  EXPECT_FALSE(result.table1[0].report.ap_iou_interval.valid());
  EXPECT_EQ(formatMarkdownTable("t", result.table1, options.eval, {}).find("AP 95 %"), std::string::npos);
}

TEST(EvaluationRunnerTest, FullTrackerIsMoreConsistentThanFrameByFrameUnderNoise) {
  const std::vector<Sequence> sequences = {orbitSequence("a", 40, 0.3)};
  EvaluationResult result;
  std::string error;
  ASSERT_TRUE(runEvaluation(sequences, {}, noisyOptions(), tableOneRuns(), {}, &result, &error)) << error;
  const Report& fbf = row(result.table1, "frame_by_frame").report;
  const Report& full = row(result.table1, "full").report;
  EXPECT_GT(full.consistency, fbf.consistency + 0.01);
  EXPECT_LT(full.mean_translation_jitter_m, fbf.mean_translation_jitter_m);
  EXPECT_LT(full.mean_rotation_jitter_deg, fbf.mean_rotation_jitter_deg);
  // Without the prior's influence, "w/ filtering" is the full tracker.
  EXPECT_DOUBLE_EQ(row(result.table1, "filtering").report.consistency, full.consistency);
  // The filters are what smooths: turning both off loses consistency.
  EXPECT_GT(full.consistency, row(result.table1, "prior_no_filter").report.consistency);
}

TEST(EvaluationRunnerTest, GroundTruthInitTracksFromFrameZeroWithoutDetections) {
  const std::vector<Sequence> sequences = {orbitSequence("a", 10, 0.2)};
  EvaluationOptions options = noiselessOptions();
  options.sim.miss_probability = 1.0;  // the network never sees the objects
  options.noisy_init.corner_sigma_px = 1.0;  // trusted as much as the exact init
  EvaluationResult result;
  std::string error;
  ASSERT_TRUE(runEvaluation(sequences, {}, options, {}, tableTwoRuns(), &result, &error)) << error;
  const std::vector<FrameRecord> gt0 = recordsAt(row(result.table2, "init_gt"), 0);
  ASSERT_EQ(gt0.size(), 2u);
  std::set<int> matched;
  for (const FrameRecord& r : gt0) {
    EXPECT_GE(r.track_id, 0);
    EXPECT_GT(r.iou, 0.9);
    matched.insert(r.gt_id);
  }
  EXPECT_EQ(matched, (std::set<int>{1, 2}));
  // Noise in the init shows in the frame-0 overlap.
  const std::vector<FrameRecord> noisy0 = recordsAt(row(result.table2, "init_noisy_gt"), 0);
  ASSERT_FALSE(noisy0.empty());
  double mean_noisy = 0.0;
  for (const FrameRecord& r : noisy0) mean_noisy += r.iou / noisy0.size();
  EXPECT_LT(mean_noisy, 0.85);
  // No init, no detection: nothing at all; the detector init sees nothing either.
  EXPECT_TRUE(row(result.table2, "init_none").records.empty());
  EXPECT_TRUE(row(result.table2, "init_detection").records.empty());
}

TEST(EvaluationRunnerTest, InitialisedTracksKeepTheirIdsThroughTheSequence) {
  const std::vector<Sequence> sequences = {orbitSequence("a", 25, 0.4)};
  EvaluationResult result;
  std::string error;
  ASSERT_TRUE(runEvaluation(sequences, {}, noisyOptions(), {}, tableTwoRuns(), &result, &error)) << error;
  for (const std::string key : {"init_gt", "init_detection"}) {
    SCOPED_TRACE(key);
    const RunResult& r = row(result.table2, key);
    std::map<int, std::set<int>> ids_of_object;
    for (const FrameRecord& rec : r.records)
      if (rec.gt_id >= 0) ids_of_object[rec.gt_id].insert(rec.track_id);
    ASSERT_EQ(ids_of_object.size(), 2u);
    for (const auto& [gt, ids] : ids_of_object) EXPECT_EQ(ids.size(), 1u) << "object " << gt;
    EXPECT_EQ(recordsAt(r, 0).size(), 2u);
  }
}

// A network wrapper that records which prior each frame got.
class RecordingNetwork : public EvalNetwork {
 public:
  explicit RecordingNetwork(std::unique_ptr<EvalNetwork> inner) : inner_(std::move(inner)) {}
  bool beginSequence(const Sequence& s, const std::string& f, uint32_t seed, std::string* e) override {
    prior_max.clear();
    return inner_->beginSequence(s, f, seed, e);
  }
  Letterbox letterbox() const override { return inner_->letterbox(); }
  bool infer(int k, const PriorHeatmaps* prior, Heads* heads, std::string* e) override {
    double max_value = -1.0;  // -1: no prior given
    if (prior)
      for (float v : prior->pre_hm.data) max_value = std::max(max_value, double(v));
    prior_max.push_back(max_value);
    return inner_->infer(k, prior, heads, e);
  }
  bool inferDetector(int k, Heads* heads, std::string* e) override { return inner_->inferDetector(k, heads, e); }
  bool usesPrior() const override { return true; }
  std::string describe() const override { return "recording"; }
  std::vector<double> prior_max;

 private:
  std::unique_ptr<EvalNetwork> inner_;
};

TEST(EvaluationRunnerTest, PriorHeatmapsGoOnlyToCenterPoseTrackRows) {
  const Sequence sequence = orbitSequence("a", 6, 0.2);
  const EvaluationOptions options = noiselessOptions();
  std::string error;
  RecordingNetwork network(makeEvalNetwork(options, &error));
  for (const RunSpec& run : {tableOneRuns()[0], tableOneRuns()[1], tableOneRuns()[2], tableOneRuns()[3],
                             tableTwoRuns()[0]}) {
    SCOPED_TRACE(run.key);
    ObjectronEvaluator evaluator;
    ASSERT_TRUE(runSequence(run, sequence, "", 1, options, &network, &evaluator, &error)) << error;
    ASSERT_EQ(network.prior_max.size(), 6u);
    const bool with_prior = run.mode == TrackingMode::kPriorNoFilter || run.mode == TrackingMode::kFull;
    for (size_t k = 0; k < network.prior_max.size(); ++k) {
      const bool expect_prior = with_prior && (k > 0 || run.init != InitMode::kNone);
      if (expect_prior)
        EXPECT_GT(network.prior_max[k], 0.5) << "frame " << k;  // the tracks' centre blobs
      else
        EXPECT_EQ(network.prior_max[k], -1.0) << "frame " << k;
    }
  }
}

TEST(EvaluationRunnerTest, ApRanksByTheConfidenceInEveryRow) {
  const std::vector<Sequence> sequences = {orbitSequence("a", 8, 0.2)};
  for (const ConfidenceWeights& weights : {ConfidenceWeights{1, 0, 0, 0, 0}, ConfidenceWeights{},
                                           ConfidenceWeights{0.3, -1.0, -2.0, 0.5, 1.0}}) {
    EvaluationOptions options = noisyOptions();
    options.core.confidence = weights;
    EvaluationResult result;
    std::string error;
    ASSERT_TRUE(runEvaluation(sequences, {}, options, tableOneRuns(), {}, &result, &error)) << error;
    for (const RunResult& r : result.table1) {
      SCOPED_TRACE(r.run.key + " bias " + std::to_string(weights.bias));
      ASSERT_FALSE(r.records.empty());
      for (const FrameRecord& record : r.records) {
        // The CSV's columns are the model's inputs: the record's score follows from them.
        const SelfAssessment& q = record.quality;
        ASSERT_TRUE(std::isfinite(q.detection_score));
        ASSERT_GT(q.dimension_sigma_rel, 0.0);
        ASSERT_GE(q.reprojection_error_rel, 0.0);
        EXPECT_EQ(q.hits < 0, r.run.mode == TrackingMode::kFrameByFrame);
        ConfidenceInputs in;
        in.score = q.detection_score;
        in.shape_sigma_rel = q.dimension_sigma_rel;
        in.fit_error_rel = q.reprojection_error_rel;
        in.hits = std::max(q.hits, 1);
        EXPECT_NEAR(record.score, boxConfidence(in, weights), 1e-9);
      }
    }
  }
}

TEST(EvaluationRunnerTest, WritesMarkdownCsvAndPerFrameFilesWithTheRows) {
  const std::vector<Sequence> sequences = {orbitSequence("seq_one", 8, 0.2), orbitSequence("seq_two", 6, 0.2)};
  EvaluationResult result;
  std::string error;
  const EvaluationOptions options = noisyOptions();
  ASSERT_TRUE(runEvaluation(sequences, {}, options, tableOneRuns(), tableTwoRuns(), &result, &error)) << error;
  const std::string dir = testing::TempDir() + "/cpt_evaluation_runner_out";
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(writeEvaluation(dir, result, options.eval, &error)) << error;

  for (const auto& [name, runs] : {std::make_pair(std::string("table1"), tableOneRuns()),
                                   std::make_pair(std::string("table2"), tableTwoRuns())}) {
    SCOPED_TRACE(name);
    const std::vector<std::string> csv = readLines(dir + "/" + name + ".csv");
    ASSERT_EQ(csv.size(), runs.size() + 1);
    EXPECT_EQ(csv[0].rfind("key,label,ap_iou,ap_azimuth,ap_elevation,corner_error_norm,consistency", 0), 0u);
    const std::vector<std::string> md = readLines(dir + "/" + name + ".md");
    size_t line = 0;
    for (size_t i = 0; i < runs.size(); ++i) {
      EXPECT_EQ(csv[i + 1].rfind(runs[i].key + ",\"" + runs[i].label + "\",", 0), 0u) << csv[i + 1];
      // Markdown rows in the same order.
      while (line < md.size() && md[line].rfind("| " + runs[i].label + " |", 0) != 0) ++line;
      EXPECT_LT(line, md.size()) << runs[i].label;
    }
  }
  const std::vector<std::string> per_frame = readLines(dir + "/per_frame.csv");
  ASSERT_FALSE(per_frame.empty());
  EXPECT_EQ(per_frame[0], ObjectronEvaluator::csvHeader());
  size_t expected_rows = 0;
  std::set<std::string> keys;
  for (const auto* table : {&result.table1, &result.table2})
    for (const RunResult& r : *table) expected_rows += r.records.size(), keys.insert(r.run.key);
  EXPECT_EQ(per_frame.size(), expected_rows + 1);
  std::set<std::string> methods, names;
  for (size_t i = 1; i < per_frame.size(); ++i) {
    std::stringstream ss(per_frame[i]);
    std::string sequence, method;
    std::getline(ss, sequence, ',');
    std::getline(ss, method, ',');
    names.insert(sequence);
    methods.insert(method);
  }
  EXPECT_EQ(methods, keys);
  EXPECT_EQ(names, (std::set<std::string>{"seq_one", "seq_two"}));
}

TEST(EvaluationRunnerTest, OnnxNetworkRunsOnSequenceImages) {
  const std::string data = std::string(CPT_SOURCE_DIR) + "/test/data/";
  const std::string dir = testing::TempDir() + "/cpt_evaluation_runner_onnx";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir + "/images");
  Sequence sequence = orbitSequence("onnx", 4, 0.2, 160, 120);
  cv::RNG rng(3);
  for (const SequenceFrame& f : sequence.frames) {
    cv::Mat image(120, 160, CV_8UC3);
    rng.fill(image, cv::RNG::UNIFORM, 0, 255);
    ASSERT_TRUE(cv::imwrite(dir + "/" + f.image, image));
  }
  EvaluationOptions options;
  options.network = "onnx";
  options.model_path = data + "tiny_cpt.onnx";
  options.description_path = data + "tiny_cpt.yaml";
  EvaluationResult result;
  std::string error;
  ASSERT_TRUE(runEvaluation({sequence}, {dir}, options, tableOneRuns(), tableTwoRuns(), &result, &error)) << error;
  EXPECT_TRUE(result.prior_used);
  EXPECT_EQ(result.num_frames, 4);
  for (const RunResult& r : result.table1) EXPECT_EQ(r.report.num_frames, 4) << r.run.key;
  // A missing image is an error that names the file.
  std::filesystem::remove(dir + "/" + sequence.frames[2].image);
  EXPECT_FALSE(runEvaluation({sequence}, {dir}, options, tableOneRuns(), {}, &result, &error));
  EXPECT_NE(error.find(sequence.frames[2].image), std::string::npos) << error;
}
