// encode_heads: the HeadEncoder targets (docs/head_targets.md) of one annotated
// frame, written with cv::FileStorage, for the comparison with the Python
// training targets (centerpose_track_training.targets, same command line).
#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "centerpose_track/core/head_encoder.h"
#include "centerpose_track/core/letterbox.h"
#include "centerpose_track/eval/evaluation_runner.h"
#include "centerpose_track/io/sequence.h"

using namespace centerpose_track;

namespace {

void usage() {
  std::cerr
      << "usage: encode_heads --sequence DIR --frame N [--previous K] [--input-size S] --out FILE.yml\n"
         "  --sequence DIR    sequence folder (annotation.json, docs/sequence_format.md)\n"
         "  --frame N         frame index\n"
         "  --previous K      previous frame for the tracking heads (default: max(N - 1, 0))\n"
         "  --input-size S    network input width (and height) in pixels (default 256; heads are S / 4)\n"
         "  --input-height H  network input height when it differs from the width\n"
         "  --out FILE        output, .yml / .yml.gz / .json (cv::FileStorage)\n"
         "Objects as the training data builds them: every object of the frame, class 0,\n"
         "keypoints_px and visible_fraction of the frame, dimensions_m of the sequence's\n"
         "object with that id (1, 1, 1 if absent); no augmentation, letterbox of SPEC 1.\n"
         "Output layout: integers input_size, input_height, output_stride, height, width (head cells),\n"
         "frame, previous; then one CV_32F Mat per tensor, named as the head (heads.h):\n"
         "rows = channels, cols = height * width, element (c, y * width + x). Masks are\n"
         "1-row Mats named <head>_mask (wh, reg, hps, hp_offset, scale, tracking; the\n"
         "tracking mask also covers tracking_hp). The uncertainty heads are written too\n"
         "(HeadEncoder's constant log(lambda sigma^2), they have no training target).\n";
}

}  // namespace

int main(int argc, char** argv) {
  std::string sequence_dir, out_path;
  int frame = -1, previous = -1, input_size = 256, input_height = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) { usage(); std::exit(2); }
      return argv[++i];
    };
    if (a == "--sequence") sequence_dir = next();
    else if (a == "--frame") frame = std::stoi(next());
    else if (a == "--previous") previous = std::stoi(next());
    else if (a == "--input-size") input_size = std::stoi(next());
    else if (a == "--input-height") input_height = std::stoi(next());
    else if (a == "--out") out_path = next();
    else if (a == "-h" || a == "--help") { usage(); return 0; }
    else { std::cerr << "unknown argument " << a << "\n"; usage(); return 2; }
  }
  if (input_height == 0) input_height = input_size;
  if (sequence_dir.empty() || out_path.empty() || frame < 0 || input_size < 4 || input_height < 4) {
    usage();
    return 2;
  }

  Sequence seq;
  std::string error;
  if (!loadSequence(sequence_dir, &seq, &error)) {
    std::cerr << "encode_heads: " << error << "\n";
    return 1;
  }
  if (previous < 0) previous = std::max(frame - 1, 0);
  const int n = int(seq.frames.size());
  if (frame >= n || previous >= n) {
    std::cerr << "encode_heads: frame index out of range (" << n << " frames)\n";
    return 1;
  }

  const Letterbox letterbox(seq.camera.width, seq.camera.height, cv::Size(input_size, input_height), 4);
  HeadEncoderOptions options;
  options.num_classes = 1;
  options.write_masks = true;
  const HeadEncoder encoder(options);
  const std::vector<EncoderObject> objects = frameEncoderObjects(seq, seq.frames[size_t(frame)]);
  const std::vector<EncoderObject> prev_objects = frameEncoderObjects(seq, seq.frames[size_t(previous)]);
  const Heads heads = encoder.encode(objects, letterbox, &prev_objects);

  cv::FileStorage fs(out_path, cv::FileStorage::WRITE);
  if (!fs.isOpened()) {
    std::cerr << "encode_heads: cannot write " << out_path << "\n";
    return 1;
  }
  fs << "input_size" << input_size << "input_height" << input_height << "output_stride" << letterbox.outputStride()
     << "height" << heads.height
     << "width" << heads.width << "frame" << frame << "previous" << previous;
  for (const auto& kv : heads.tensors) {
    const HeadTensor& t = kv.second;
    // Wraps the channel-major buffer without copying: row c = channel c.
    const cv::Mat m(t.channels, t.height * t.width, CV_32F, const_cast<float*>(t.data.data()));
    fs << kv.first << m;
  }
  fs.release();
  std::cout << "wrote " << out_path << ": " << heads.tensors.size() << " tensors of " << heads.height << " x "
            << heads.width << " cells\n";
  return 0;
}
