// sequence_to_bag: writes a sequence folder (docs/sequence_format.md) as a
// rosbag: images (JPEG/PNG CompressedImage as compressed_image_transport writes
// them, or raw bgr8) + CameraInfo, /tf world -> camera optical frame, and the
// ground truth as centerpose_track/TrackedCuboidArray (issue 3).
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <iostream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <rosbag/bag.h>
#include <ros/time.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_eigen/tf2_eigen.h>
#include <tf2_msgs/TFMessage.h>

#include "centerpose_track/TrackedCuboidArray.h"
#include "centerpose_track/io/sequence.h"

using namespace centerpose_track;

namespace {

struct Options {
  std::string sequence, output;
  std::string camera_ns = "/camera";
  std::string frame_id = "camera_color_optical_frame";
  std::string world_frame = "world";
  std::string ground_truth_topic = "/ground_truth/cuboids";
  double start_time_s = 1700000000.0;
  std::string compression = "lz4";
  int max_frames = -1;
  // jpeg keeps a few hundred frames well under 10 MB; raw is ~0.23 MB a frame at 320x240.
  std::string image_format = "jpeg";
  int jpeg_quality = 90;
};

void usage() {
  std::cerr << "usage: sequence_to_bag --sequence DIR --output FILE.bag [--camera-ns /camera]\n"
               "  [--frame-id camera_color_optical_frame] [--world-frame world]\n"
               "  [--ground-truth-topic /ground_truth/cuboids] [--start-time 1700000000]\n"
               "  [--compression none|lz4|bz2] [--max-frames N]\n"
               "  [--image-format jpeg|png|raw] [--jpeg-quality 90]\n"
               "jpeg/png: sensor_msgs/CompressedImage on <camera-ns>/image_raw/compressed\n"
               "(decode it with centerpose_track/DecompressNodelet, launch/decompress.launch);\n"
               "raw: sensor_msgs/Image bgr8 on <camera-ns>/image_raw.\n";
}

sensor_msgs::CameraInfo cameraInfo(const CameraIntrinsics& c, const std_msgs::Header& header) {
  sensor_msgs::CameraInfo info;
  info.header = header;
  info.width = c.width;
  info.height = c.height;
  info.distortion_model = c.distortion.size() > 5 ? "rational_polynomial" : "plumb_bob";
  info.D = c.distortion;
  if (info.distortion_model == "plumb_bob") info.D.resize(5, 0.0);
  info.K = {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1};
  info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  info.P = {c.fx, 0, c.cx, 0, 0, c.fy, c.cy, 0, 0, 0, 1, 0};
  return info;
}

TrackedCuboid groundTruthCuboid(const Sequence& seq, const FrameObject& fo, const std_msgs::Header& header, int age) {
  const SequenceObject* obj = seq.object(fo.id);
  const Eigen::Vector3d dims_m = obj ? obj->dimensions_m : Eigen::Vector3d(1, 1, 1);
  TrackedCuboid c;
  c.header = header;
  c.track_id = fo.id;
  c.class_name = obj ? obj->category : seq.category;
  c.score = 1.0f;
  c.confidence = 1.0f;  // ground truth: no doubt about the shape either
  c.state = TrackedCuboid::CONFIRMED;
  c.age = static_cast<uint32_t>(age);
  c.consecutive_misses = 0;
  c.pose.pose = tf2::toMsg(fo.T_camera_object);  // metric, camera optical frame
  c.is_metric = true;
  c.scale_m = dims_m.y();
  const Eigen::Vector3d rel = relativeDimensions(dims_m);
  c.dimensions.x = rel.x();
  c.dimensions.y = rel.y();
  c.dimensions.z = rel.z();
  c.metric_dimensions.x = dims_m.x();
  c.metric_dimensions.y = dims_m.y();
  c.metric_dimensions.z = dims_m.z();
  for (int k = 0; k < kNumKeypoints; ++k) {
    c.keypoints_px[2 * k] = c.reprojected_keypoints_px[2 * k] = float(fo.keypoints_px[k].x());
    c.keypoints_px[2 * k + 1] = c.reprojected_keypoints_px[2 * k + 1] = float(fo.keypoints_px[k].y());
    // Confidence carries the ground-truth visibility (1 visible, 0 hidden).
    c.keypoint_confidence[k] = fo.keypoint_visible[k] ? 1.0f : 0.0f;
  }
  for (int i = 0; i < 4; ++i) c.box_px[i] = float(fo.box_px[i]);
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      usage();
      return 0;
    }
    if (i + 1 >= argc) {
      usage();
      return 2;
    }
    const std::string v = argv[++i];
    if (a == "--sequence") o.sequence = v;
    else if (a == "--output") o.output = v;
    else if (a == "--camera-ns") o.camera_ns = v;
    else if (a == "--frame-id") o.frame_id = v;
    else if (a == "--world-frame") o.world_frame = v;
    else if (a == "--ground-truth-topic") o.ground_truth_topic = v;
    else if (a == "--start-time") o.start_time_s = std::stod(v);
    else if (a == "--compression") o.compression = v;
    else if (a == "--max-frames") o.max_frames = std::stoi(v);
    else if (a == "--image-format") o.image_format = v;
    else if (a == "--jpeg-quality") o.jpeg_quality = std::stoi(v);
    else {
      std::cerr << "sequence_to_bag: unknown option " << a << "\n";
      usage();
      return 2;
    }
  }
  const bool raw = o.image_format == "raw";
  if (o.sequence.empty() || o.output.empty() || !(o.start_time_s > 0) ||
      !(raw || o.image_format == "jpeg" || o.image_format == "png") || o.jpeg_quality < 1 || o.jpeg_quality > 100) {
    usage();
    return 2;
  }
  while (o.camera_ns.size() > 1 && o.camera_ns.back() == '/') o.camera_ns.pop_back();
  Sequence seq;
  std::string error;
  if (!loadSequence(o.sequence, &seq, &error)) {
    std::cerr << "sequence_to_bag: " << error << "\n";
    return 1;
  }
  rosbag::Bag bag;
  try {
    bag.open(o.output, rosbag::bagmode::Write);
    if (o.compression == "lz4") bag.setCompression(rosbag::compression::LZ4);
    else if (o.compression == "bz2") bag.setCompression(rosbag::compression::BZ2);
    else if (o.compression != "none") throw std::runtime_error("unknown compression " + o.compression);
  } catch (const std::exception& e) {
    std::cerr << "sequence_to_bag: " << e.what() << "\n";
    return 1;
  }
  // The compressed topic and format string follow compressed_image_transport,
  // so that its republisher (where installed) decodes these bags too.
  const std::string image_topic = o.camera_ns + (raw ? "/image_raw" : "/image_raw/compressed");
  const std::string info_topic = o.camera_ns + "/camera_info";
  const std::vector<int> encode_params =
      o.image_format == "jpeg" ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, o.jpeg_quality} : std::vector<int>{};
  std::map<int, int> seen;  // frames each object has been annotated in, for `age`
  int written = 0;
  for (const SequenceFrame& f : seq.frames) {
    if (o.max_frames >= 0 && written >= o.max_frames) break;
    const cv::Mat image = cv::imread(o.sequence + "/" + f.image, cv::IMREAD_COLOR);
    if (image.empty() || image.cols != seq.camera.width || image.rows != seq.camera.height) {
      std::cerr << "sequence_to_bag: cannot read " << f.image << " at the annotated size\n";
      return 1;
    }
    // Stamps: a fixed start + index / frame rate (never 0, which ROS treats as unset).
    const ros::Time stamp(o.start_time_s + f.index / seq.frame_rate);
    std_msgs::Header header;
    header.seq = static_cast<uint32_t>(f.index);
    header.stamp = stamp;
    header.frame_id = o.frame_id;

    if (raw) {
      sensor_msgs::Image img;
      img.header = header;
      img.width = image.cols;
      img.height = image.rows;
      img.encoding = sensor_msgs::image_encodings::BGR8;
      img.is_bigendian = 0;
      img.step = static_cast<uint32_t>(image.cols * 3);
      img.data.resize(size_t(img.step) * image.rows);
      for (int r = 0; r < image.rows; ++r)
        std::memcpy(&img.data[size_t(r) * img.step], image.ptr(r), img.step);
      bag.write(image_topic, stamp, img);
    } else {
      sensor_msgs::CompressedImage img;
      img.header = header;
      img.format = "bgr8; " + o.image_format + " compressed bgr8";
      if (!cv::imencode("." + o.image_format, image, img.data, encode_params)) {
        std::cerr << "sequence_to_bag: cannot encode " << f.image << " as " << o.image_format << "\n";
        return 1;
      }
      bag.write(image_topic, stamp, img);
    }
    bag.write(info_topic, stamp, cameraInfo(seq.camera, header));

    tf2_msgs::TFMessage tf;
    geometry_msgs::TransformStamped T = tf2::eigenToTransform(Eigen::Affine3d(f.T_world_camera.matrix()));
    T.header.stamp = stamp;
    T.header.frame_id = o.world_frame;
    T.child_frame_id = o.frame_id;
    tf.transforms.push_back(T);
    bag.write("/tf", stamp, tf);

    TrackedCuboidArray gt;
    gt.header = header;
    gt.model_name = "ground_truth";
    std::vector<FrameObject> objects = f.objects;
    std::sort(objects.begin(), objects.end(), [](const FrameObject& a, const FrameObject& b) { return a.id < b.id; });
    for (const FrameObject& fo : objects) gt.cuboids.push_back(groundTruthCuboid(seq, fo, header, seen[fo.id]++));
    bag.write(o.ground_truth_topic, stamp, gt);
    ++written;
  }
  bag.close();
  std::printf("wrote %d frames of %s to %s (%s %s, %s, /tf, %s)\n", written, o.sequence.c_str(), o.output.c_str(),
              o.image_format.c_str(), image_topic.c_str(), info_topic.c_str(), o.ground_truth_topic.c_str());
  return 0;
}
