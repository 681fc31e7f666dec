// render_sequences: writes synthetic Objectron-like sequences (issue 3) as
// sequence folders (docs/sequence_format.md). Sequence i uses seed S + i.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>

#include <opencv2/core.hpp>

#include "centerpose_track/render/photo_library.h"
#include "centerpose_track/render/scene.h"
#include "centerpose_track/render/scene_renderer.h"

using namespace centerpose_track;

namespace {

void usage() {
  std::cerr
      << "usage: render_sequences --output DIR [options]\n"
         "  --sequences N      number of sequences (default 1); sequence i uses seed S + i\n"
         "  --frames F         frames per sequence (default 100)\n"
         "  --width W --height H   image size (default 640x480)\n"
         "  --seed S           first seed (default 0)\n"
         "  --objects K        objects per scene (default 2)\n"
         "  --category NAME    object category (default box)\n"
         "  --fov-deg DEG      horizontal field of view (default 60)\n"
         "  --distortion k1,k2,p1,p2,k3   OpenCV distortion (default none)\n"
         "  --frame-rate HZ    (default 30)\n"
         "  --supersample N    N x N samples per pixel (default 1)\n"
         "  --blur             motion blur     --noise     sensor noise\n"
         "  --no-exposure      no auto-exposure drift or vignetting\n"
         "  --static-camera    the camera does not move\n"
         "  --jitter X         hand tremor scale (default 1)\n"
         "  --debug-flat       flat colour per face, no texture/effects\n"
         "  --domain-randomise photo textures, packaging prints, distractors, coloured\n"
         "                     lights, grey frames, close-ups, boxes 3-60 cm on any face\n"
         "  --photos DIR       photo folder (scripts/photo_assets.sh); implies --domain-randomise\n"
         "  --grey-prob P --close-up-prob P --border-prob P --lying-prob P --table-prob P\n"
         "                     per-sequence / per-object chances (defaults 0.15 0.2 0.2 0.5 0.5)\n"
         "  --distractors MIN,MAX   distractors per scene (default 2,7)\n"
         "  --lights N         at most N lights (default 3)\n"
         "  --jpeg [--jpeg-quality Q]   JPEG images instead of PNG\n"
         "  --threads N        OpenCV threads (default 1)\n"
         "  --quiet            no progress display\n";
}

std::vector<double> parseList(const std::string& s) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::stod(item));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  render::RenderOptions options;
  render::WriteOptions write;
  std::string output;
  int sequences = 1, threads = 1;
  long long seed = 0;
  bool quiet = false;
  std::string photos;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::runtime_error("missing value after " + a);
        return argv[++i];
      };
      if (a == "--output") output = value();
      else if (a == "--sequences") sequences = std::stoi(value());
      else if (a == "--frames") options.num_frames = std::stoi(value());
      else if (a == "--width") options.width = std::stoi(value());
      else if (a == "--height") options.height = std::stoi(value());
      else if (a == "--seed") seed = std::stoll(value());
      else if (a == "--objects") options.num_objects = std::stoi(value());
      else if (a == "--category") options.category = value();
      else if (a == "--fov-deg") options.fov_deg = std::stod(value());
      else if (a == "--distortion") options.distortion = parseList(value());
      else if (a == "--frame-rate") options.frame_rate = std::stod(value());
      else if (a == "--supersample") options.supersample = std::stoi(value());
      else if (a == "--blur") options.motion_blur = true;
      else if (a == "--noise") options.sensor_noise = true;
      else if (a == "--no-exposure") options.exposure_changes = false;
      else if (a == "--static-camera") options.static_camera = true;
      else if (a == "--jitter") options.jitter_scale = std::stod(value());
      else if (a == "--debug-flat") options.debug_flat = true;
      else if (a == "--domain-randomise") options.domain.enabled = true;
      else if (a == "--photos") photos = value(), options.domain.enabled = true;
      else if (a == "--grey-prob") options.domain.grey_probability = std::stod(value());
      else if (a == "--close-up-prob") options.domain.close_up_probability = std::stod(value());
      else if (a == "--border-prob") options.domain.border_probability = std::stod(value());
      else if (a == "--lying-prob") options.domain.lying_probability = std::stod(value());
      else if (a == "--table-prob") options.domain.table_probability = std::stod(value());
      else if (a == "--lights") options.domain.max_lights = std::stoi(value());
      else if (a == "--distractors") {
        const std::vector<double> range = parseList(value());
        if (range.size() != 2) throw std::runtime_error("--distractors needs MIN,MAX");
        options.domain.min_distractors = int(range[0]);
        options.domain.max_distractors = int(range[1]);
      }
      else if (a == "--jpeg") write.jpeg = true;
      else if (a == "--jpeg-quality") write.jpeg_quality = std::stoi(value());
      else if (a == "--threads") threads = std::stoi(value());
      else if (a == "--quiet") quiet = true;
      else if (a == "--help" || a == "-h") { usage(); return 0; }
      else throw std::runtime_error("unknown option " + a);
    }
  } catch (const std::exception& e) {
    std::cerr << "render_sequences: " << e.what() << "\n";
    usage();
    return 2;
  }
  if (output.empty() || sequences < 1 || options.num_frames < 1 || options.width < 16 || options.height < 16 ||
      options.num_objects < 1 || seed < 0 || !(options.fov_deg > 1 && options.fov_deg < 170)) {
    usage();
    return 2;
  }
  if (!render::isKnownCategory(options.category)) {
    std::cerr << "render_sequences: unknown category '" << options.category << "'\n";
    return 2;
  }
  if (!photos.empty()) {
    std::string error;
    options.domain.photos = render::PhotoLibrary::load(photos, &error);
    if (!options.domain.photos) {
      std::cerr << "render_sequences: " << error << "\n";
      return 2;
    }
  }
  cv::setNumThreads(threads);

  const long long total = static_cast<long long>(sequences) * options.num_frames;
  long long done = 0;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&start] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  for (int i = 0; i < sequences; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "seq_%04d", i);
    const std::string folder = (std::filesystem::path(output) / name).string();
    std::string error;
    const bool ok = render::renderSequenceToFolder(
        options, static_cast<uint64_t>(seed + i), folder, name, write,
        [&](int) {
          ++done;
          if (!quiet && (done % 10 == 0 || done == total)) {
            std::fprintf(stderr, "\r%lld / %lld frames, %.1f frames/s   ", done, total, done / std::max(1e-9, elapsed()));
            std::fflush(stderr);
          }
        },
        &error);
    if (!ok) {
      std::cerr << "\nrender_sequences: " << error << "\n";
      return 1;
    }
  }
  const double seconds = elapsed();
  if (!quiet) std::fprintf(stderr, "\n");
  std::printf("rendered %lld frames (%d sequences, %dx%d) in %.2f s: %.1f frames/s\n", total, sequences, options.width,
              options.height, seconds, total / std::max(1e-9, seconds));
  return 0;
}
