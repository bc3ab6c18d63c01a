#include "bags/bag_topics.h"

#include <cmath>
#include <filesystem>

#include "io/input_error.h"
#include "io/yaml_file.h"

namespace camsonar {
namespace {
const EnumNames<BagTopics::FrameFormat>& FrameOutputNames() {
  static const EnumNames<BagTopics::FrameFormat> names = {{"jpeg", BagTopics::FrameFormat::kJpeg},
                                                          {"video", BagTopics::FrameFormat::kVideo},
                                                          {"png", BagTopics::FrameFormat::kPng}};
  return names;
}
const EnumNames<bool>& StampNames() {
  static const EnumNames<bool> names = {{"header", false}, {"receive", true}};
  return names;
}
const EnumNames<bool>& InitialPositionNames() {
  static const EnumNames<bool> names = {{"truth", false}, {"run_yaml", true}};
  return names;
}
void RequireTopic(const std::string& path, const std::string& field, const std::string& topic) {
  if (topic.empty() || topic.size() > 256 || topic.find_first_of(" \t\n\r,") != std::string::npos)
    throw InputError(path, 0, "field '" + field + "': " + Excerpt(topic) + " is not a topic name");
}
}  // namespace

BagTopics ReadBagTopics(const std::string& path) {
  cv::FileStorage storage = OpenYaml(path, "topics file");
  BagTopics t;
  YamlFields top(storage.root(), path, "");
  {
    YamlFields f(top.Child("image"), path, "image");
    if (!f.Has("topic")) throw InputError(path, 0, "field 'image.topic': missing field");
    f.String("topic", &t.image_topic);
    RequireTopic(path, "image.topic", t.image_topic);
    f.Choice("stamp", StampNames(), &t.image_receive_time);
    f.Choice("write_as", FrameOutputNames(), &t.write_frames_as);
    f.RejectUnknown();
  }
  top.String("camera_info", &t.camera_info_topic);
  if (!t.camera_info_topic.empty()) RequireTopic(path, "camera_info", t.camera_info_topic);
  {
    YamlFields f(top.Child("frames"), path, "frames");
    f.String("robot", &t.robot_frame);
    f.String("camera", &t.camera_frame);
    f.RejectUnknown();
  }
  {
    YamlFields f(top.Child("sonar"), path, "sonar");
    f.String("topic", &t.sonar_topic);
    const cv::FileNode ranges = f.Child("range_topics");
    if (!ranges.empty()) {
      if (!ranges.isSeq() || ranges.size() != static_cast<size_t>(kNumReceivers))
        throw InputError(path, 0, "field 'sonar.range_topics': must list 4 topics, receivers 1-4");
      for (const cv::FileNode& n : ranges) {
        if (!n.isString()) throw InputError(path, 0, "field 'sonar.range_topics': not a string");
        t.sonar_range_topics.push_back(static_cast<std::string>(n));
        RequireTopic(path, "sonar.range_topics", t.sonar_range_topics.back());
      }
    }
    f.Number("pair_window_s", 1e-6, 1.0, &t.pair_window_s);
    f.RejectUnknown();
    if (!t.sonar_topic.empty() && !t.sonar_range_topics.empty())
      throw InputError(path, 0, "section 'sonar': give one of topic and range_topics, not both");
    if (!t.sonar_topic.empty()) RequireTopic(path, "sonar.topic", t.sonar_topic);
  }
  {
    YamlFields f(top.Child("truth"), path, "truth");
    f.String("topic", &t.truth_topic);
    f.String("frame", &t.truth_frame);
    f.RejectUnknown();
    if (!t.truth_topic.empty() && !t.truth_frame.empty())
      throw InputError(path, 0, "section 'truth': give one of topic and frame, not both");
    if (!t.truth_topic.empty()) RequireTopic(path, "truth.topic", t.truth_topic);
  }
  top.Number("time_zero_s", 0, kMaxTimeS, &t.time_zero_s);
  top.Choice("initial_position", InitialPositionNames(), &t.initial_position_from_run_yaml);
  top.String("run_yaml", &t.run_yaml);
  top.RejectUnknown();
  if (t.initial_position_from_run_yaml && t.run_yaml.empty())
    throw InputError(path, 0, "field 'initial_position': run_yaml is not given");
  if (!t.run_yaml.empty() && std::filesystem::path(t.run_yaml).is_relative())
    t.run_yaml = (std::filesystem::path(path).parent_path() / t.run_yaml).string();
  return t;
}

}  // namespace camsonar
