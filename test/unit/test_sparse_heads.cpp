// Sparse heads (sparse_heads.h): the heads' formula at the marked cells only,
// the cell marks, the weight checks at load, and on the shipped model the same
// tracks with the front graph + sparse heads as with the whole graph, in every
// flip-test mode.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "centerpose_track/core/model_description.h"
#include "centerpose_track/core/onnx_network.h"
#include "centerpose_track/core/pipeline.h"
#include "centerpose_track/core/sparse_heads.h"
#include "centerpose_track/render/scene_renderer.h"

namespace centerpose_track {
namespace {

constexpr int kC = 5, kM = 4, kG = 16;  // feature channels, hidden width, group width

// A tracking-model description whose sparse heads are every head but the heatmaps.
ModelDescription sparseDescription() {
  ModelDescription d;
  d.name = "sparse_test";
  d.input_width = d.input_height = 28;
  d.inputs = {input::kImage, input::kPreImg, input::kPreHm, input::kPreHmHp};
  d.outputs = {{head::kHm, 1},       {head::kWh, 2},        {head::kHps, 16},
               {head::kReg, 2},      {head::kHmHp, 8},      {head::kHpOffset, 2},
               {head::kScale, 3},    {head::kTracking, 2},  {head::kTrackingHp, 16},
               {head::kHpsUncertainty, 16}, {head::kScaleUncertainty, 3}};
  d.front_model = "sparse_test_front.onnx";
  for (const auto& o : d.outputs)
    if (o.first != head::kHm && o.first != head::kHmHp) d.sparse_heads.push_back(o.first);
  return d;
}

OnnxTensor randomTensor(std::vector<int64_t> dims, std::mt19937* rng) {
  OnnxTensor t;
  t.dims = dims;
  size_t n = 1;
  for (int64_t v : dims) n *= size_t(v);
  std::normal_distribution<float> g(0.0f, 0.5f);
  for (size_t i = 0; i < n; ++i) t.values.push_back(g(*rng));
  return t;
}

OnnxGraphInfo randomWeights(const ModelDescription& d, std::mt19937* rng) {
  const int64_t K = int64_t(d.sparse_heads.size());
  OnnxGraphInfo g;
  g.tensors["sparse_heads.hidden.weight"] = randomTensor({K * kM, kC, 3, 3}, rng);
  g.tensors["sparse_heads.hidden.bias"] = randomTensor({K * kM}, rng);
  g.tensors["sparse_heads.out.weight"] = randomTensor({K * kG, kM}, rng);
  g.tensors["sparse_heads.out.bias"] = randomTensor({K * kG}, rng);
  return g;
}

// Head k, channel j at (y, x), written out as the conv computes it (zero padding).
double referenceValue(const OnnxGraphInfo& g, const cv::Mat& f, int k, int j, int y, int x) {
  const int H = f.size[2], W = f.size[3];
  const auto& hw = g.tensors.at("sparse_heads.hidden.weight").values;
  const auto& hb = g.tensors.at("sparse_heads.hidden.bias").values;
  const auto& ow = g.tensors.at("sparse_heads.out.weight").values;
  const auto& ob = g.tensors.at("sparse_heads.out.bias").values;
  double out = ob[k * kG + j];
  for (int m = 0; m < kM; ++m) {
    const int row = k * kM + m;
    double h = hb[row];
    for (int c = 0; c < kC; ++c)
      for (int dy = 0; dy < 3; ++dy)
        for (int dx = 0; dx < 3; ++dx) {
          const int yy = y + dy - 1, xx = x + dx - 1;
          if (yy < 0 || yy >= H || xx < 0 || xx >= W) continue;
          h += hw[((row * kC + c) * 3 + dy) * 3 + dx] * f.at<float>(std::vector<int>{0, c, yy, xx}.data());
        }
    out += ow[(k * kG + j) * kM + m] * std::max(h, 0.0);
  }
  return out;
}

cv::Mat randomFeatures(int H, int W, std::mt19937* rng) {
  const int sizes[4] = {1, kC, H, W};
  cv::Mat f(4, sizes, CV_32F);
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (size_t i = 0; i < f.total(); ++i) f.ptr<float>()[i] = g(*rng);
  return f;
}

TEST(SparseHeadsTest, TheHeadsAtTheMarkedCellsAndNaNElsewhere) {
  std::mt19937 rng(4);
  const ModelDescription d = sparseDescription();
  const OnnxGraphInfo g = randomWeights(d, &rng);
  SparseHeads sparse;
  ASSERT_EQ(sparse.load(g, d), "");
  EXPECT_EQ(sparse.featureChannels(), kC);
  const int H = 6, W = 7;
  const cv::Mat f = randomFeatures(H, W, &rng);
  for (bool mirrored : {false, true}) {
    SCOPED_TRACE(mirrored ? "mirrored" : "plain");
    // Centre cells at the corners and edges of the map (zero padding), corner-only inside.
    SparseCellMask mask(H * W, kCellNone);
    for (int i : {0, W - 1, (H - 1) * W, H * W - 1, 2 * W + 3}) mask[i] = kCellCentre;
    for (int i : {W + 1, 3 * W, 4 * W + 5}) mask[i] = kCellCorner;
    Heads heads;
    heads.height = H;
    heads.width = W;
    sparse.evaluate(f, mask, mirrored, &heads);
    for (size_t k = 0; k < d.sparse_heads.size(); ++k) {
      const std::string& name = d.sparse_heads[k];
      ASSERT_TRUE(heads.has(name)) << name;
      const HeadTensor& t = heads.get(name);
      ASSERT_EQ(t.channels, d.channels(name));
      for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
          // The pass's cell x is the mask's cell W - 1 - x when mirrored.
          const uint8_t cell = mask[y * W + (mirrored ? W - 1 - x : x)];
          const bool computed = cell == kCellCentre || (cell == kCellCorner && name == head::kHpOffset);
          for (int j = 0; j < t.channels; ++j) {
            if (!computed) {
              EXPECT_TRUE(std::isnan(t.at(j, y, x))) << name << " " << y << "," << x;
            } else {
              EXPECT_NEAR(t.at(j, y, x), referenceValue(g, f, int(k), j, y, x), 1e-4) << name << " " << y << "," << x;
            }
          }
        }
    }
  }
}

TEST(SparseHeadsTest, MarksCellsAboveTheThresholdsMirroredOnRequest) {
  Heads heads;
  heads.height = 3;
  heads.width = 4;
  heads.add(head::kHm, 1).at(0, 1, 0) = 0.5f;   // centre
  heads.get(head::kHm).at(0, 2, 2) = 0.3f;      // at the threshold: not above it
  HeadTensor& hp = heads.add(head::kHmHp, 8);
  hp.at(5, 1, 0) = 0.9f;                        // a corner on a centre cell stays a centre
  hp.at(7, 0, 3) = 0.2f;                        // corner
  hp.at(0, 2, 1) = 0.1f;                        // at the threshold
  const SparseCellThresholds t{0.3, 0.1};
  SparseCellMask mask;
  SparseHeads::markCells(heads, t, false, &mask);
  ASSERT_EQ(mask.size(), 12u);
  SparseCellMask expected(12, kCellNone);
  expected[1 * 4 + 0] = kCellCentre;
  expected[0 * 4 + 3] = kCellCorner;
  EXPECT_EQ(mask, expected);
  SparseCellMask mirrored;
  SparseHeads::markCells(heads, t, true, &mirrored);
  SparseCellMask expected_mirrored(12, kCellNone);
  expected_mirrored[1 * 4 + 3] = kCellCentre;
  expected_mirrored[0 * 4 + 0] = kCellCorner;
  EXPECT_EQ(mirrored, expected_mirrored);
  // Marks accumulate and are never lowered.
  SparseHeads::markCells(heads, t, true, &mask);
  EXPECT_EQ(mask[1 * 4 + 0], kCellCentre);
  EXPECT_EQ(mask[1 * 4 + 3], kCellCentre);
}

TEST(SparseHeadsTest, WeightsOfTheWrongShapeAreNamed) {
  std::mt19937 rng(1);
  const ModelDescription d = sparseDescription();
  {
    OnnxGraphInfo g = randomWeights(d, &rng);
    g.tensors.erase("sparse_heads.out.bias");
    EXPECT_NE(SparseHeads().load(g, d).find("no initializer 'sparse_heads.out.bias'"), std::string::npos);
  }
  {
    OnnxGraphInfo g = randomWeights(d, &rng);
    g.tensors["sparse_heads.hidden.weight"] = randomTensor({10 * kM, kC, 3, 3}, &rng);  // 10 heads, not 9
    EXPECT_NE(SparseHeads().load(g, d).find("[K*M, C, 3, 3] with K = 9"), std::string::npos);
  }
  {
    OnnxGraphInfo g = randomWeights(d, &rng);
    g.tensors["sparse_heads.out.weight"] = randomTensor({9 * 8, kM}, &rng);  // groups of 8 < hps' 16
    g.tensors["sparse_heads.out.bias"] = randomTensor({9 * 8}, &rng);
    EXPECT_NE(SparseHeads().load(g, d).find("more than the group width 8"), std::string::npos);
  }
  {
    OnnxGraphInfo g = randomWeights(d, &rng);
    g.tensors["sparse_heads.hidden.bias"].values[3] = std::nanf("");
    EXPECT_NE(SparseHeads().load(g, d).find("NaN"), std::string::npos);
  }
}

TEST(SparseHeadsTest, TheDescriptionRulesForTheFrontGraph) {
  ModelDescription d = sparseDescription();
  EXPECT_EQ(validateModelDescription(d), "");
  d.front_model.clear();
  EXPECT_NE(validateModelDescription(d).find("come together"), std::string::npos);
  d = sparseDescription();
  d.sparse_heads.push_back(head::kHm);
  EXPECT_NE(validateModelDescription(d).find("is a heatmap"), std::string::npos);
  d = sparseDescription();
  d.sparse_heads.pop_back();
  EXPECT_NE(validateModelDescription(d).find("every output except hm and hm_hp"), std::string::npos);
  d = sparseDescription();
  d.front_model = "../elsewhere.onnx";
  EXPECT_NE(validateModelDescription(d).find("beside the description"), std::string::npos);
}

// ------------------------------------------------------------ shipped model

// A description naming a front graph that is not there: one message naming it;
// without sparse heads the whole graph still loads.
TEST(SparseHeadsShippedModelTest, AMissingFrontGraphIsNamed) {
  const std::string dir = std::string(CPT_SOURCE_DIR) + "/models/";
  const std::string yaml = (std::filesystem::temp_directory_path() / "cpt_sparse_missing_front.yaml").string();
  {
    std::ifstream in(dir + "box.yaml");
    std::ofstream out(yaml);
    std::string line;
    while (std::getline(in, line))
      out << (line.rfind("front_model:", 0) == 0 ? "front_model: nowhere_front.onnx" : line) << "\n";
  }
  std::string error;
  OnnxNetworkOptions options;
  EXPECT_FALSE(OnnxNetwork::load(dir + "box.onnx", yaml, &error, options));
  EXPECT_NE(error.find("nowhere_front.onnx: cannot open the front graph"), std::string::npos) << error;
  options.sparse_heads = false;
  auto whole = OnnxNetwork::load(dir + "box.onnx", yaml, &error, options);
  ASSERT_TRUE(whole) << error;
  EXPECT_FALSE(whole->usesSparseHeads());
  std::filesystem::remove(yaml);
}

// The shipped model's tracks over rendered frames: the front graph with sparse
// heads against the whole graph, for each flip-test mode. Every value the
// decoder reads is the same up to float rounding, so are the tracks.
TEST(SparseHeadsShippedModelTest, SameTracksAsTheWholeGraph) {
  const std::string model = std::string(CPT_SOURCE_DIR) + "/models/box.onnx";
  render::RenderOptions o;
  o.width = 320;
  o.height = 240;
  o.num_frames = 6;
  const render::SequenceRenderer renderer(o, 31);
  const CameraIntrinsics camera = render::SequenceRenderer::intrinsicsFor(o);
  for (FlipTest mode : {FlipTest::kOff, FlipTest::kAlternate, FlipTest::kAverage}) {
    SCOPED_TRACE(flipTestName(mode));
    PipelineConfig config;
    config.model_path = model;
    config.flip_test = mode;
    std::string error;
    config.sparse_heads = true;
    auto sparse = Pipeline::create(config, &error);
    ASSERT_TRUE(sparse) << error;
    config.sparse_heads = false;
    auto dense = Pipeline::create(config, &error);
    ASSERT_TRUE(dense) << error;
    int tracks_seen = 0;
    for (int i = 0; i < o.num_frames; ++i) {
      const cv::Mat frame = renderer.render(i).image_bgr;
      const std::vector<Track> a = sparse->process(frame, camera);
      const std::vector<Track> b = dense->process(frame, camera);
      ASSERT_EQ(a.size(), b.size()) << "frame " << i;
      ASSERT_EQ(sparse->lastDetections().size(), dense->lastDetections().size()) << "frame " << i;
      for (size_t n = 0; n < a.size(); ++n) {
        EXPECT_EQ(a[n].id, b[n].id);
        for (int c = 0; c < kNumCorners; ++c) EXPECT_NEAR((a[n].corner_px[c] - b[n].corner_px[c]).norm(), 0.0, 1e-2);
        EXPECT_NEAR((a[n].dimensions_rel - b[n].dimensions_rel).norm(), 0.0, 1e-4);
        EXPECT_NEAR((a[n].pose.T_camera_object.translation() - b[n].pose.T_camera_object.translation()).norm(), 0.0,
                    1e-3);
      }
      tracks_seen += int(a.size());
    }
    EXPECT_GE(tracks_seen, o.num_frames);  // the scene's boxes are found: the comparison is not empty
  }
}

}  // namespace
}  // namespace centerpose_track
