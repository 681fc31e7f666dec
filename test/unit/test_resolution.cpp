// One scene at four camera resolutions (the renderer's width and height with
// one seed): the core's pixel constants are in network-input px (params.h), so
// the tracker gives the same tracks, out from the confirming frame, whatever
// the camera's size. Run with the simulated network and with the shipped model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "centerpose_track/core/decoder.h"
#include "centerpose_track/core/pipeline.h"
#include "centerpose_track/core/simulated_network.h"
#include "centerpose_track/core/tracker.h"
#include "centerpose_track/eval/evaluation_runner.h"
#include "centerpose_track/eval/metrics.h"
#include "centerpose_track/render/scene_renderer.h"

namespace centerpose_track {
namespace {

const std::vector<cv::Size> kSizes = {{320, 240}, {640, 480}, {1280, 720}, {1920, 1080}};
constexpr int kFrames = 12;
constexpr uint64_t kSeed = 910008;

struct RenderedSequence {
  CameraIntrinsics camera;
  Sequence header;
  std::vector<render::RenderedFrame> frames;
};

// Rendered once per size for every test of this file.
const RenderedSequence& renderedAt(cv::Size size) {
  static std::map<int, RenderedSequence> cache;
  auto it = cache.find(size.width);
  if (it != cache.end()) return it->second;
  render::RenderOptions o;
  o.width = size.width;
  o.height = size.height;
  o.fov_deg = 50.0;
  o.num_frames = kFrames;
  o.num_objects = 2;
  o.motion_blur = true;
  o.sensor_noise = true;
  const render::SequenceRenderer renderer(o, kSeed);
  RenderedSequence& r = cache[size.width];
  r.camera = render::SequenceRenderer::intrinsicsFor(o);
  r.header = renderer.header();
  for (int k = 0; k < kFrames; ++k) r.frames.push_back(renderer.render(k));
  return r;
}

// Output tracks per frame, and the mean corner error of each against the
// nearest true box in the labelling nearest the track's (the shipped model
// names corners by the view, not as annotated), in image widths: the renders
// share the horizontal field of view, so a width is the same angle at 4:3 and
// 16:9 (a height is not).
struct Result {
  std::vector<int> tracks_per_frame;
  double corner_error_norm = 0.0;
  int num_errors = 0;
};

void addErrors(const std::vector<Track>& tracks, const SequenceFrame& truth, const CameraIntrinsics& camera,
               Result* result) {
  result->tracks_per_frame.push_back(int(tracks.size()));
  for (const Track& t : tracks) {
    double best = 1e9;
    for (const FrameObject& o : truth.objects) {
      for (const Eigen::Matrix3d& R_old_new : cubeRotations()) {
        double sum = 0.0;
        for (int k = 1; k <= kNumCorners; ++k) {
          const Eigen::Vector2d d = t.reprojected_px[k] - o.keypoints_px[relabelledKeypoint(R_old_new, k)];
          sum += d.norm() / camera.width;
        }
        best = std::min(best, sum / kNumCorners);
      }
    }
    result->corner_error_norm += best;
    ++result->num_errors;
  }
}

Result runSimulated(cv::Size size) {
  const RenderedSequence& seq = renderedAt(size);
  const Letterbox letterbox(size.width, size.height, 256);
  SimulatedNetworkOptions sim;
  sim.seed = 3;
  sim.sigma_in_cells = true;  // the same noise in the network's cells at every size
  sim.displacement_sigma_px = 0.4;
  sim.heatmap_sigma_px = 0.4;
  sim.tracking_sigma_px = 0.2;
  SimulatedNetwork network(sim);
  const CoreParams core;
  const Decoder decoder(core);
  Tracker tracker(core);
  Result result;
  std::vector<EncoderObject> previous;
  for (int k = 0; k < kFrames; ++k) {
    const std::vector<EncoderObject> objects = frameEncoderObjects(seq.header, seq.frames[k].annotation);
    const Heads heads = network.infer(objects, letterbox, k > 0 ? &previous : nullptr);
    std::vector<Track> out;
    for (const Track& t : tracker.step(decoder.decode(heads, letterbox), seq.camera, letterbox))
      if (t.output) out.push_back(t);
    addErrors(out, seq.frames[k].annotation, seq.camera, &result);
    previous = objects;
  }
  return result;
}

Result runShippedModel(cv::Size size) {
  const RenderedSequence& seq = renderedAt(size);
  PipelineConfig config;
  config.model_path = std::string(CPT_SOURCE_DIR) + "/models/box.onnx";
  std::string error;
  auto pipeline = Pipeline::create(config, &error);
  EXPECT_TRUE(pipeline) << error;
  Result result;
  if (!pipeline) return result;
  for (int k = 0; k < kFrames; ++k)
    addErrors(pipeline->process(seq.frames[k].image_bgr, seq.camera), seq.frames[k].annotation, seq.camera,
              &result);
  return result;
}

// max_wide_over_4_3: the most the mean corner error of the 16:9 sizes may be
// over that of the 4:3 sizes; within each aspect the errors are held to their
// mean within 10 %.
void expectTheSameTracksAtEverySize(Result (*run)(cv::Size), int boxes_from_confirmation,
                                    double max_wide_over_4_3) {
  const int confirm_hits = CoreParams().confirm_hits;
  std::vector<Result> results;
  for (const cv::Size& size : kSizes) results.push_back(run(size));
  const Result& reference = results[1];  // 640 x 480
  auto wide = [](cv::Size size) { return size.width * 3 != size.height * 4; };
  double mean_error[2] = {0.0, 0.0};  // 4:3, 16:9
  int count[2] = {0, 0};
  for (size_t s = 0; s < kSizes.size(); ++s) {
    ASSERT_GT(results[s].num_errors, 0);
    mean_error[wide(kSizes[s])] += results[s].corner_error_norm / results[s].num_errors;
    ++count[wide(kSizes[s])];
  }
  for (int g = 0; g < 2; ++g) mean_error[g] /= count[g];
  for (size_t s = 0; s < kSizes.size(); ++s) {
    SCOPED_TRACE(std::to_string(kSizes[s].width) + "x" + std::to_string(kSizes[s].height));
    const Result& r = results[s];
    ASSERT_EQ(int(r.tracks_per_frame.size()), kFrames);
    for (int k = confirm_hits - 1; k < kFrames; ++k) {
      EXPECT_EQ(r.tracks_per_frame[k], reference.tracks_per_frame[k]) << "frame " << k;
      EXPECT_GE(r.tracks_per_frame[k], boxes_from_confirmation) << "frame " << k;
    }
    const double error = r.corner_error_norm / r.num_errors;
    std::string counts;
    for (int n : r.tracks_per_frame) counts += std::to_string(n) + " ";
    std::printf("%dx%d: tracks per frame %s corner error %.5f of the width\n", kSizes[s].width, kSizes[s].height,
                counts.c_str(), error);
    const double group_mean = mean_error[wide(kSizes[s])];
    EXPECT_NEAR(error, group_mean, 0.1 * group_mean) << "corner error against the mean of its aspect ratio";
  }
  std::printf("corner error 16:9 / 4:3: %.3f\n", mean_error[1] / mean_error[0]);
  EXPECT_LE(mean_error[1], max_wide_over_4_3 * mean_error[0]);
}

TEST(ResolutionTest, TheSimulatedNetworkGivesTheSameTracksAtEverySize) {
  // Both boxes of the scene, from the confirming frame on; the core's units do
  // not see the size or the framing.
  expectTheSameTracksAtEverySize(runSimulated, 2, 1.1);
}

TEST(ResolutionTest, TheShippedModelGivesTheSameTracksAtEverySize) {
  // A 16:9 frame is a band of the 4:3 view (the same corners, all inside it),
  // letterboxed with bars: another input for a trained network, and the
  // shipped one reads its corners less well there (open in the resolution
  // issue). On this one 12-frame scene, when a texture's draws still moved
  // the scene's later ones with the image width (other prints at every
  // width): box_movenet_dr6 1.38 x the 4:3 error, box_movenet_dr7 1.66 x,
  // box_movenet_ft1 1.72 x. With one scene at every size (Rng::child) the two
  // sizes of each aspect agree within 3 % and box_movenet_ft1 is at 1.80 x,
  // box_movenet_op1 (trained on its own priors) at 1.86 x, box_movenet_op2
  // (8000 steps more) at 1.85 x, box_movenet_op5 (13 % of its samples
  // rendered at 640 x 480 and 1280 x 720) at 1.53 x, 1.64 x with the prior's
  // corner peak at 0.5 as box.yaml ships it. The bound, set 0.1 above
  // box_movenet_ft1's, keeps the ratio from growing further.
  expectTheSameTracksAtEverySize(runShippedModel, 1, 1.9);
}

}  // namespace
}  // namespace centerpose_track
