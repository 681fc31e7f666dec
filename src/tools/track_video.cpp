// track_video: runs the tracker (no ROS) on a video file, a folder of images or
// a glob, and writes what a person checks first: overlay.avi (or overlay
// frames), tracks.csv (one row per output track and frame) and summary.txt.
// The same Pipeline as the nodelet, with the node's default parameters.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <boost/program_options.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "centerpose_track/core/pipeline.h"
#include "centerpose_track/core/track_drawing.h"
#include "centerpose_track/io/camera_info_file.h"
#include "centerpose_track/io/video_input.h"

namespace po = boost::program_options;
namespace fs = std::filesystem;
using namespace centerpose_track;

namespace {

const char* stateName(TrackState s) {
  switch (s) {
    case TrackState::kTentative: return "tentative";
    case TrackState::kConfirmed: return "confirmed";
    case TrackState::kCoasting: return "coasting";
  }
  return "?";
}

std::string tracksCsvHeader() {
  std::string h =
      "frame,stamp_s,track_id,state,score,confidence,tx,ty,tz,qx,qy,qz,qw,width,height,depth,"
      "sigma_width,sigma_height,sigma_depth,unit";
  for (int k = 0; k < kNumKeypoints; ++k) h += ",kp" + std::to_string(k) + "_x,kp" + std::to_string(k) + "_y";
  return h + "\n";
}

// One row: the pose and dimensions in units of the object's height (unit "h"),
// or metres with --object-height-m (unit "m"); keypoints reprojected, image px.
std::string tracksCsvRow(int frame, double stamp_s, const Track& t, double height_m) {
  const double unit = height_m > 0 ? height_m : 1.0;
  const Eigen::Vector3d p = t.pose.T_camera_object.translation() * unit;
  const Eigen::Quaterniond q(t.pose.T_camera_object.linear());
  const Eigen::Vector3d d = t.dimensions_rel * unit, s = t.dimensions_sigma * unit;
  std::ostringstream o;
  o.precision(6);
  o << frame << ',' << stamp_s << ',' << t.id << ',' << stateName(t.state) << ',' << t.score << ',' << t.confidence
    << ',' << p.x() << ',' << p.y() << ',' << p.z() << ',' << q.x() << ',' << q.y() << ',' << q.z() << ',' << q.w()
    << ',' << d.x() << ',' << d.y() << ',' << d.z() << ',' << s.x() << ',' << s.y() << ',' << s.z() << ','
    << (height_m > 0 ? "m" : "h");
  for (int k = 0; k < kNumKeypoints; ++k) o << ',' << t.reprojected_px[k].x() << ',' << t.reprojected_px[k].y();
  return o.str() + "\n";
}

void progress(int done, int total, double ms_per_frame) {
  constexpr int kWidth = 30;
  const double f = total > 0 ? std::min(1.0, double(done) / total) : 0.0;
  const int filled = int(f * kWidth);
  std::fprintf(stderr, "\r[%s%s] %d/%s frames  %.1f ms/frame ", std::string(filled, '#').c_str(),
               std::string(kWidth - filled, '-').c_str(), done, total > 0 ? std::to_string(total).c_str() : "?",
               ms_per_frame);
  std::fflush(stderr);
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * (v.size() - 1) + 0.5))];
}

}  // namespace

int main(int argc, char** argv) {
  po::options_description opts(
      "track_video: the tracker on a video, an image folder or a glob (no ROS)\n"
      "usage: track_video --input FILE.mp4|DIR|'GLOB' (--camera-info FILE.yaml | --intrinsics fx,fy,cx,cy |\n"
      "                   --hfov-deg D) --output DIR [options]");
  std::string input, camera_info, intrinsics, output, model, description, flip, overlay;
  double hfov_deg = 0.0, frame_rate = 0.0, object_height_m = 0.0;
  int every = 1, max_frames = 0, threads = 0;
  bool frame_by_frame = false;
  CoreParams core;  // the tracker's defaults (params.h); a few are options for trying them on a video
  opts.add_options()("help,h", "this help")(
      "input", po::value(&input)->required(), "video file (any FFmpeg format), image folder, or glob ('dir/*.png')")(
      "camera-info", po::value(&camera_info), "camera calibration YAML (camera_calibration's / camera_info_manager's)")(
      "intrinsics", po::value(&intrinsics), "fx,fy,cx,cy in image px (no distortion)")(
      "hfov-deg", po::value(&hfov_deg), "guess the intrinsics from the horizontal field of view (deg)")(
      "output", po::value(&output)->required(), "folder for overlay.avi, tracks.csv, summary.txt")(
      "model", po::value(&model)->default_value(CPT_DEFAULT_MODEL), "ONNX model")(
      "description", po::value(&description), "its description file (default: beside the model, .yaml)")(
      "flip-test", po::value(&flip)->default_value("alternate"), "off, alternate (the node's default) or average")(
      "frame-by-frame", po::bool_switch(&frame_by_frame), "no prior heatmaps (the tracker still filters)")(
      "every", po::value(&every)->default_value(1), "process every N-th frame")(
      "max-frames", po::value(&max_frames)->default_value(0), "stop after this many processed frames (0: all)")(
      "frame-rate", po::value(&frame_rate)->default_value(0.0), "stamps of image inputs (default 30; videos: theirs)")(
      "object-height-m", po::value(&object_height_m)->default_value(0.0), "metric output with this height")(
      "overlay", po::value(&overlay)->default_value("avi"), "avi (overlay.avi, MJPG), frames (overlay/*.jpg), none")(
      "threads", po::value(&threads)->default_value(0), "OpenCV threads (0: OpenCV's default)")(
      "new-thresh", po::value(&core.new_thresh)->default_value(core.new_thresh),
      "tracker: centre score that starts a track (node parameter core/new_thresh)")(
      "vis-thresh", po::value(&core.vis_thresh)->default_value(core.vis_thresh),
      "tracker: detections below this centre score are dropped (core/vis_thresh)")(
      "confirm-hits", po::value(&core.confirm_hits)->default_value(core.confirm_hits),
      "tracker: detections before a track is CONFIRMED (core/confirm_hits)");
  po::variables_map vm;
  try {
    po::store(po::parse_command_line(argc, argv, opts), vm);
    if (vm.count("help")) {
      std::cout << opts << "\n";
      return 0;
    }
    po::notify(vm);
    if (every < 1) throw std::runtime_error("--every must be at least 1");
    if (const char* core_error = coreParamsError(core))
      throw std::runtime_error(std::string(core_error) + " (--new-thresh, --vis-thresh, --confirm-hits)");
    if (overlay != "avi" && overlay != "frames" && overlay != "none")
      throw std::runtime_error("--overlay is avi, frames or none");
  } catch (const std::exception& e) {
    std::cerr << "track_video: " << e.what() << "\n(--help lists the options)\n";
    return 2;
  }

  std::string error;
  // 1. The frames.
  std::unique_ptr<VideoInput> video = VideoInput::open(input, frame_rate, &error);
  if (!video) {
    std::cerr << "track_video: " << error << "\n";
    return 1;
  }
  cv::Mat frame;
  double stamp_s = 0.0;
  if (!video->read(&frame, &stamp_s)) {
    std::cerr << "track_video: no frame can be decoded from " << input << "\n";
    return 1;
  }
  // 2. The camera.
  CameraIntrinsics camera;
  std::string camera_note;
  if (!cameraFromOptions(camera_info, intrinsics, hfov_deg, frame.size(), &camera, &camera_note, &error)) {
    std::cerr << "track_video: " << error << "\n";
    return 1;
  }
  // 3. The network and the tracker.
  if (threads > 0) cv::setNumThreads(threads);
  PipelineConfig config;
  config.core = core;
  config.model_path = model;
  config.description_path = description.empty() ? fs::path(model).replace_extension(".yaml").string() : description;
  config.use_prior_heatmaps = !frame_by_frame;
  if (flip == "off") config.flip_test = FlipTest::kOff;
  else if (flip == "alternate") config.flip_test = FlipTest::kAlternate;
  else if (flip == "average") config.flip_test = FlipTest::kAverage;
  else {
    std::cerr << "track_video: --flip-test is off, alternate or average\n";
    return 2;
  }
  std::error_code exists_ec;
  if (!fs::is_regular_file(config.model_path, exists_ec)) {
    std::cerr << "track_video: the model file " << config.model_path << " does not exist\n";
    return 1;
  }
  if (!fs::is_regular_file(config.description_path, exists_ec)) {
    std::cerr << "track_video: the model's description " << config.description_path
              << " does not exist (it lies beside the model, or give --description)\n";
    return 1;
  }
  std::unique_ptr<Pipeline> pipeline = Pipeline::create(config, &error);
  if (!pipeline) {
    std::cerr << "track_video: model: " << error << "\n";
    return 1;
  }
  const std::string class_name = pipeline->classNames().empty() ? "object" : pipeline->classNames().front();

  // 4. Outputs.
  std::error_code ec;
  fs::create_directories(output, ec);
  std::ofstream csv(fs::path(output) / "tracks.csv");
  if (!csv) {
    std::cerr << "track_video: cannot write into " << output << "\n";
    return 1;
  }
  csv << tracksCsvHeader();
  cv::VideoWriter writer;
  if (overlay == "avi") {
    const double fps = video->framesPerSecond() / every;
    writer.open((fs::path(output) / "overlay.avi").string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps,
                frame.size());
    if (!writer.isOpened()) {
      std::cerr << "track_video: cannot write overlay.avi (no MJPG encoder?); writing overlay/*.jpg instead\n";
      overlay = "frames";
    }
  }
  if (overlay == "frames") fs::create_directories(fs::path(output) / "overlay", ec);

  std::cout << "track_video: " << input << " (" << frame.cols << " x " << frame.rows << "), model "
            << pipeline->modelName() << ", " << camera_note << "\n";
  const bool tty = isatty(STDERR_FILENO);
  const int total_hint = video->frameCountHint() > 0 ? (video->frameCountHint() + every - 1) / every : -1;
  const int total = max_frames > 0 && (total_hint < 0 || max_frames < total_hint) ? max_frames : total_hint;

  std::vector<double> total_ms, network_ms, track_ms;
  std::map<int, int> tracks_per_frame;  // count -> frames
  std::set<int> ids;
  std::set<int> previous_ids;
  int processed = 0, with_output = 0, id_switches = 0, index = 0, frames_read = 1;
  cv::Mat bgr;
  do {
    if (index % every == 0) {
      if (frame.channels() == 1) cv::cvtColor(frame, bgr, cv::COLOR_GRAY2BGR);
      else if (frame.channels() == 4) cv::cvtColor(frame, bgr, cv::COLOR_BGRA2BGR);
      else bgr = frame;
      if (bgr.depth() != CV_8U) bgr.convertTo(bgr, CV_8U, bgr.depth() == CV_16U ? 1.0 / 256 : 1.0);
      if (bgr.size() != cv::Size(camera.width, camera.height)) {
        std::cerr << "\ntrack_video: frame " << index << " is " << bgr.cols << " x " << bgr.rows
                  << ", the camera is " << camera.width << " x " << camera.height << "; stopping\n";
        break;
      }
      StageTimings timings;
      const std::vector<Track>& tracks = pipeline->process(bgr, camera, &timings);
      total_ms.push_back(timings.total_ms);
      network_ms.push_back(timings.network_ms);
      track_ms.push_back(timings.decode_ms + timings.track_ms + timings.prior_ms);
      std::set<int> now;
      for (const Track& t : tracks) {
        csv << tracksCsvRow(index, stamp_s, t, object_height_m);
        now.insert(t.id);
        ids.insert(t.id);
      }
      ++tracks_per_frame[int(tracks.size())];
      if (!tracks.empty()) ++with_output;
      // An id switch: a new id appears in the frame in which an id of the
      // previous frame is gone (one track replaced by another).
      bool born = false, lost = false;
      for (int id : now) born |= !previous_ids.count(id);
      for (int id : previous_ids) lost |= !now.count(id);
      if (born && lost) ++id_switches;
      previous_ids = now;
      if (overlay != "none") {
        cv::Mat canvas = bgr.clone();
        drawTracks(tracks, camera, class_name, &canvas);
        char text[64];
        std::snprintf(text, sizeof text, "frame %d", index);
        cv::putText(canvas, text, {8, canvas.rows - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 3, cv::LINE_AA);
        cv::putText(canvas, text, {8, canvas.rows - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1,
                    cv::LINE_AA);
        if (overlay == "avi") writer.write(canvas);
        else {
          char name[32];
          std::snprintf(name, sizeof name, "%06d.jpg", index);
          cv::imwrite((fs::path(output) / "overlay" / name).string(), canvas);
        }
      }
      ++processed;
      if (tty) progress(processed, total, timings.total_ms);
      if (max_frames > 0 && processed >= max_frames) break;
    }
    ++index;
  } while (video->read(&frame, &stamp_s) && ++frames_read);
  if (tty) std::fprintf(stderr, "\n");

  std::ostringstream s;
  s.precision(4);
  s << "input: " << input << "\n"
    << "image_size: " << camera.width << " x " << camera.height << "\n"
    << "camera: " << camera_note << "\n"
    << "model: " << pipeline->modelName() << " (flip test " << flip << ", "
    << (frame_by_frame ? "frame by frame" : "prior heatmaps") << ")\n"
    << "frames_read: " << frames_read << "\n"
    << "frames_processed: " << processed << " (every " << every << ")\n"
    << "frames_with_output: " << with_output << " (" << (processed ? 100.0 * with_output / processed : 0.0)
    << " %)\n";
  double mean_tracks = 0.0;
  for (const auto& [count, frames] : tracks_per_frame) mean_tracks += double(count) * frames;
  s << "tracks_per_frame_mean: " << (processed ? mean_tracks / processed : 0.0) << "\n"
    << "tracks_per_frame_histogram:";
  for (const auto& [count, frames] : tracks_per_frame) s << " " << count << ":" << frames;
  s << "  (tracks: frames)\n"
    << "distinct_track_ids: " << ids.size() << "\n"
    << "id_switches: " << id_switches << "  (frames where a new id appears as an id of the previous frame ends)\n"
    << "ms_per_frame_mean: " << (total_ms.empty() ? 0.0 : std::accumulate(total_ms.begin(), total_ms.end(), 0.0) /
                                                              total_ms.size())
    << "\n"
    << "ms_per_frame_median: " << percentile(total_ms, 0.5) << "\n"
    << "ms_per_frame_p95: " << percentile(total_ms, 0.95) << "\n"
    << "network_ms_median: " << percentile(network_ms, 0.5) << "  (preprocess + inference)\n"
    << "tracker_ms_median: " << percentile(track_ms, 0.5) << "  (decode + tracker + prior)\n";
  std::ofstream(fs::path(output) / "summary.txt") << s.str();
  std::cout << s.str() << "wrote " << output << "/{"
            << (overlay == "avi" ? "overlay.avi," : overlay == "frames" ? "overlay/," : "") << "tracks.csv,summary.txt}\n";
  return processed > 0 ? 0 : 1;
}
