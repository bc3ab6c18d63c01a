// import-bag speed (issue: a 10-minute 640x480 30 fps raw-image bag at >= 5x real time on one
// core). A synthetic recording of --bag_seconds (default 60; the time scales with the frames)
// written with rosbag's C++ API: rgb8 frames with texture, CameraInfo, tf_static, the sonar
// array at 5 Hz. Measured beside it in the same run: reading the same bag and decoding every
// Image message without writing anything (the floor rosbag itself sets).
#include <benchmark/benchmark.h>
#include <geometry_msgs/TransformStamped.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Float64MultiArray.h>
#include <tf2_msgs/TFMessage.h>

#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "bags/import_bag.h"

namespace camsonar {
namespace {

double Seconds() {
  const char* s = std::getenv("CAMSONAR_BAG_SECONDS");
  return s ? std::atof(s) : 60.0;
}

const std::string& Bag() {
  static std::string path;
  if (!path.empty()) return path;
  const auto dir = std::filesystem::temp_directory_path() / "camsonar-bag-bench";
  std::filesystem::create_directories(dir);
  path = (dir / "raw.bag").string();
  rosbag::Bag bag(path, rosbag::bagmode::Write);
  const double t0 = 1000, duration = Seconds();
  sensor_msgs::CameraInfo info;
  info.header.stamp = ros::Time(t0);
  info.width = 640, info.height = 480;
  info.distortion_model = "plumb_bob";
  info.D = {0, 0, 0, 0, 0};
  info.K = {525, 0, 319.5, 0, 525, 239.5, 0, 0, 1};
  bag.write("/camera/camera_info", info.header.stamp, info);
  tf2_msgs::TFMessage tf;
  geometry_msgs::TransformStamped ts;
  ts.header.stamp = info.header.stamp;
  ts.header.frame_id = "base_link";
  ts.child_frame_id = "camera_optical";
  ts.transform.rotation.x = -0.5, ts.transform.rotation.y = 0.5;
  ts.transform.rotation.z = -0.5, ts.transform.rotation.w = 0.5;
  tf.transforms.push_back(ts);
  bag.write("/tf_static", info.header.stamp, tf);
  // A camera-like image: smooth structure (blurred noise) with a little sensor noise on it.
  cv::Mat texture(480, 640, CV_8UC3), noise(480, 640, CV_8UC3);
  cv::RNG rng(1);
  rng.fill(texture, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 6);
  cv::normalize(texture, texture, 20, 235, cv::NORM_MINMAX);
  rng.fill(noise, cv::RNG::NORMAL, 0, 3);
  texture += noise;
  sensor_msgs::Image im;
  im.width = 640, im.height = 480, im.encoding = "rgb8", im.step = 640 * 3;
  const int frames = static_cast<int>(duration * 30);
  for (int k = 0; k < frames; ++k) {
    im.header.stamp = ros::Time(t0 + k / 30.0);
    // A moving band over the noise, so frames differ and compress as camera images do.
    cv::Mat f = texture.clone();
    f.colRange((k * 7) % 600, (k * 7) % 600 + 40).setTo(cv::Scalar(k % 255, 90, 200));
    im.data.assign(f.data, f.data + f.total() * 3);
    bag.write("/camera/image_raw", im.header.stamp, im);
    if (k % 6 == 0) {
      std_msgs::Float64MultiArray a;
      a.data = {0.01, 0.011, 0.012, 0.013};
      bag.write("/sonar/tof", im.header.stamp, a);
    }
  }
  bag.close();
  return path;
}

void BM_ReadBagOnly(benchmark::State& state) {
  const std::string& path = Bag();
  long frames = 0;
  for (auto _ : state) {
    rosbag::Bag bag(path);
    rosbag::View view(bag, rosbag::TopicQuery("/camera/image_raw"));
    frames = 0;
    for (const rosbag::MessageInstance& m : view) {
      const auto im = m.instantiate<sensor_msgs::Image>();
      benchmark::DoNotOptimize(im->data.data());
      ++frames;
    }
  }
  state.counters["frames"] = static_cast<double>(frames);
  state.counters["x_real_time"] =
      benchmark::Counter(Seconds(), benchmark::Counter::kIsIterationInvariantRate);
}

// Arg 0: JPEG images (the default), 1: an MJPG video, 2: PNG images.
void BM_ImportBag(benchmark::State& state) {
  const std::string& path = Bag();
  const auto dir = std::filesystem::path(path).parent_path();
  BagTopics topics;
  topics.image_topic = "/camera/image_raw";
  topics.camera_info_topic = "/camera/camera_info";
  topics.camera_frame = "camera_optical";
  topics.sonar_topic = "/sonar/tof";
  const BagTopics::FrameFormat formats[] = {
      BagTopics::FrameFormat::kJpeg, BagTopics::FrameFormat::kVideo, BagTopics::FrameFormat::kPng};
  topics.write_frames_as = formats[state.range(0)];
  state.SetLabel(state.range(0) == 0 ? "jpeg" : state.range(0) == 1 ? "mjpg" : "png");
  long frames = 0;
  for (auto _ : state) {
    const auto out = dir / "out";
    std::filesystem::remove_all(out);
    std::filesystem::create_directories(out);
    ImportBagOptions o;
    o.bags = {path};
    o.topics = topics;
    o.out_dir = out.string();
    frames = ImportBags(o).frames;
  }
  std::filesystem::remove_all(dir / "out");
  state.counters["frames"] = static_cast<double>(frames);
  state.counters["x_real_time"] =
      benchmark::Counter(Seconds(), benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK(BM_ReadBagOnly)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_ImportBag)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace
}  // namespace camsonar

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  std::filesystem::remove_all(std::filesystem::temp_directory_path() / "camsonar-bag-bench");
  return 0;
}
