#include "io/calibration_file.h"

#include <Eigen/LU>
#include <algorithm>
#include <opencv2/core.hpp>

#include "io/input_error.h"
#include "io/yaml_file.h"

namespace camsonar {

namespace {

constexpr const char* kFormat = "camsonar-calibration";

std::vector<double> Numbers(const cv::FileNode& n, const std::string& path, const std::string& name,
                            size_t count, double lo, double hi) {
  if (!n.isSeq() || n.size() != count)
    throw InputError(
        path, 0, "field '" + name + "': expected a list of " + std::to_string(count) + " numbers");
  std::vector<double> out;
  for (const cv::FileNode item : n)
    out.push_back(YamlNumber(item, path, name + "[" + std::to_string(out.size()) + "]", lo, hi));
  return out;
}

void RejectUnknown(const cv::FileNode& n, const std::vector<std::string>& known,
                   const std::string& path, const std::string& section) {
  for (const std::string& k : n.keys())
    if (std::find(known.begin(), known.end(), k) == known.end())
      throw InputError(path, 0,
                       "field '" + (section.empty() ? k : section + "." + k) + "': unknown field");
}

}  // namespace

CalibrationFile ReadCalibrationFile(const std::string& path) {
  cv::FileStorage fs = OpenYaml(path, "calibration file");
  const cv::FileNode root = fs.root();
  RejectUnknown(root, {"format", "camera", "time_offset_s", "noise", "sonar"}, path, "");
  if (!root["format"].isString() || static_cast<std::string>(root["format"]) != kFormat)
    throw InputError(path, 0, std::string("field 'format': must be ") + kFormat);
  CalibrationFile c;
  if (!root["camera"].empty()) {
    const cv::FileNode cam = root["camera"];
    if (!cam.isMap()) throw InputError(path, 0, "field 'camera': must be a mapping");
    RejectUnknown(cam, {"R_cam_robot", "t_cam_robot"}, path, "camera");
    if (cam["R_cam_robot"].empty() || cam["t_cam_robot"].empty())
      throw InputError(path, 0, "field 'camera': needs both R_cam_robot and t_cam_robot");
    const auto r = Numbers(cam["R_cam_robot"], path, "camera.R_cam_robot", 9, -1 - 1e-9, 1 + 1e-9);
    c.R_cam_robot = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r.data());
    if ((c.R_cam_robot.transpose() * c.R_cam_robot - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
        c.R_cam_robot.determinant() < 0)
      throw InputError(
          path, 0, "field 'camera.R_cam_robot': is not a rotation (orthonormal, determinant +1)");
    const auto t = Numbers(cam["t_cam_robot"], path, "camera.t_cam_robot", 3, -10, 10);
    c.t_cam_robot = Eigen::Vector3d(t[0], t[1], t[2]);
    c.has_extrinsics = true;
  }
  if (!root["time_offset_s"].empty()) {
    c.time_offset_s = YamlNumber(root["time_offset_s"], path, "time_offset_s", -10, 10);
    c.has_time_offset = true;
  }
  if (!root["noise"].empty()) {
    const cv::FileNode n = root["noise"];
    if (!n.isMap()) throw InputError(path, 0, "field 'noise': must be a mapping");
    RejectUnknown(n, {"q", "camera_scale", "sonar_scale"}, path, "noise");
    if (!n["q"].empty()) c.q = YamlNumber(n["q"], path, "noise.q", 1e-9, 1e3);
    if (!n["camera_scale"].empty() || !n["sonar_scale"].empty()) {
      c.has_scales = true;
      if (!n["camera_scale"].empty())
        c.camera_scale = YamlNumber(n["camera_scale"], path, "noise.camera_scale", 1e-3, 1e3);
      if (!n["sonar_scale"].empty())
        c.sonar_scale = YamlNumber(n["sonar_scale"], path, "noise.sonar_scale", 1e-3, 1e3);
    }
  }
  if (!root["sonar"].empty()) {
    const cv::FileNode n = root["sonar"];
    if (!n.isMap()) throw InputError(path, 0, "field 'sonar': must be a mapping");
    RejectUnknown(n, {"receivers"}, path, "sonar");
    if (n["receivers"].empty()) throw InputError(path, 0, "field 'sonar': needs receivers");
    const auto r = Numbers(n["receivers"], path, "sonar.receivers", 3 * kNumReceivers, -10, 10);
    for (int i = 0; i < kNumReceivers; ++i)
      c.receivers[i] = Eigen::Vector3d(r[3 * i], r[3 * i + 1], r[3 * i + 2]);
    const std::string line = ReceiverLineProblem(c.receivers);
    if (!line.empty()) throw InputError(path, 0, "field 'sonar.receivers': " + line);
    c.has_receivers = true;
  }
  return c;
}

void WriteCalibrationFile(const CalibrationFile& c, const std::string& path) {
  cv::FileStorage out(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
  if (!out.isOpened()) throw InputError(path, 0, "cannot write");
  out << "format" << kFormat;
  if (c.has_extrinsics) {
    out << "camera"
        << "{";
    out << "R_cam_robot"
        << "[:";
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) out << c.R_cam_robot(i, j);
    out << "]";
    out << "t_cam_robot"
        << "[:" << c.t_cam_robot.x() << c.t_cam_robot.y() << c.t_cam_robot.z() << "]";
    out << "}";
  }
  if (c.has_time_offset) out << "time_offset_s" << c.time_offset_s;
  if (c.q > 0 || c.has_scales) {
    out << "noise"
        << "{";
    if (c.q > 0) out << "q" << c.q;
    if (c.has_scales) out << "camera_scale" << c.camera_scale << "sonar_scale" << c.sonar_scale;
    out << "}";
  }
  if (c.has_receivers) {
    out << "sonar"
        << "{"
        << "receivers"
        << "[:";
    for (const Eigen::Vector3d& r : c.receivers) out << r.x() << r.y() << r.z();
    out << "]"
        << "}";
  }
  out.release();
}

void ApplyCalibration(const CalibrationFile& c, RunConfig* config, std::vector<Measurement>* log) {
  if (c.has_extrinsics) {
    config->camera.R_cam_robot = c.R_cam_robot;
    config->camera.t_cam_robot = c.t_cam_robot;
  }
  if (c.has_receivers) config->sonar.receivers = c.receivers;
  if (!log) return;
  for (Measurement& m : *log) {
    if (m.sensor == Sensor::kCamera) {
      if (c.has_time_offset) {
        m.t -= c.time_offset_s;
        m.arrival_t -= c.time_offset_s;
      }
      if (c.has_scales) m.covariance *= c.camera_scale;
    } else if (c.has_scales) {
      m.covariance *= c.sonar_scale;
    }
  }
  if (c.has_time_offset)
    std::stable_sort(log->begin(), log->end(), [](const Measurement& a, const Measurement& b) {
      return a.arrival_t < b.arrival_t;
    });
}

}  // namespace camsonar
