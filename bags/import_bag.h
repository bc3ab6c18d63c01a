// ROS 1 recordings into the run format (docs/run-format.md, docs/rosbag.md), read with Debian's
// rosbag_storage: the frames of the image topic (raw or compressed), the camera's intrinsics
// from CameraInfo and its pose from tf, the sonar's times of flight, and optional truth.
// Several bags (a split recording) make one run. Every refusal is an InputError naming the bag,
// and where it applies the topic and the message's index on it; the caller's OutputDir then
// leaves nothing behind.
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "bags/bag_topics.h"

namespace camsonar {

struct ImportBagOptions {
  std::vector<std::string> bags;
  BagTopics topics;
  std::string topics_path;  // for messages
  std::string out_dir;      // an OutputDir's path: run.yaml, frames, CSVs are written here
  // Seconds from the recording's first message (as rosbag play --start, --duration).
  double start_s = 0, end_s = std::numeric_limits<double>::infinity();
  std::string command_line;  // into run.yaml's description
  std::function<void(double fraction)> progress;
};

struct ImportBagSummary {
  long frames = 0, sonar_readings = 0, truth_samples = 0;
  double time_zero_s = 0, duration_s = 0;
  std::vector<std::string> notes;  // what was dropped and why
};

ImportBagSummary ImportBags(const ImportBagOptions& options);

// What the bags hold, like `rosbag info`: per bag its span and per topic its type, message
// count and rate.
std::string ListBags(const std::vector<std::string>& bags);

}  // namespace camsonar
