// topics.yaml (docs/rosbag.md): which topics of a ROS 1 recording make which part of a run.
// Read with the same checks as every other YAML camsonar reads (file and field in errors,
// unknown fields refused).
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "io/run.h"

namespace camsonar {

struct BagTopics {
  // The camera: sensor_msgs/Image or sensor_msgs/CompressedImage, told apart by the bag's type.
  std::string image_topic;
  bool image_receive_time = false;  // stamp frames by the bag's receive time, not header.stamp
  // How the frames are written: JPEG images at quality 95 (libjpeg-turbo: the fastest, about 9x
  // real time for 640x480 on one core), an MJPG video at quality 90 as the simulator writes
  // (OpenCV's own encoder: about 5x), or lossless PNG images (the recording's pixels exactly,
  // but PNG encoding holds the import near real time). docs/rosbag.md, Speed.
  enum class FrameFormat { kJpeg, kVideo, kPng };
  FrameFormat write_frames_as = FrameFormat::kJpeg;
  // sensor_msgs/CameraInfo (plumb_bob); "" takes the intrinsics of run_yaml.
  std::string camera_info_topic;
  // The camera's pose: the transform from `robot_frame` (the frame of the sonar receivers) to
  // `camera_frame` (an optical frame: x right, y down, z forward) in /tf_static or /tf; "" for
  // camera_frame takes the extrinsics of run_yaml.
  std::string robot_frame = "base_link", camera_frame;
  // The sonar (optional: without it sonar.csv is empty): one std_msgs/Float64MultiArray or
  // Float32MultiArray topic of the 4 times of flight in seconds (NaN: no echo), stamped by receive
  // time (the messages have no header) ...
  std::string sonar_topic;
  // ... or four sensor_msgs/Range topics, receivers 1 to 4 in order, range / speed of sound,
  // paired into one reading by header stamp within `pair_window_s` (docs/rosbag.md).
  std::vector<std::string> sonar_range_topics;
  double pair_window_s = 0.02;
  // Optional truth: geometry_msgs/PointStamped or PoseStamped in the robot frame ...
  std::string truth_topic;
  // ... or a tf frame (e.g. the skeleton tracker's torso) looked up in robot_frame.
  std::string truth_frame;
  // The person's start (run.yaml's person.initial_position, from which the tracker's first box
  // is projected): the truth's first sample when truth is imported, unless this is set; else
  // run_yaml's.
  bool initial_position_from_run_yaml = false;
  // Run time = bag time - time_zero; NaN: the first message's time, floored to a whole second.
  double time_zero_s = std::nan("");
  // A run.yaml giving what bags do not carry (sonar array, person, and the camera where the
  // bag has no CameraInfo or tf for it); "" for the defaults. Relative to topics.yaml.
  std::string run_yaml;
};

BagTopics ReadBagTopics(const std::string& path);

}  // namespace camsonar
