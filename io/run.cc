#include "io/run.h"

#include <unistd.h>

#include <Eigen/LU>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "io/csv.h"
#include "io/input_error.h"
#include "io/input_file.h"
#include "io/output_guard.h"
#include "io/yaml_file.h"

namespace camsonar {
namespace fs = std::filesystem;
namespace {

// Reads typed fields out of run.yaml with errors that name the field's path.
class YamlReader {
 public:
  explicit YamlReader(const std::string& path) : path_(path) {}

  cv::FileNode Child(const cv::FileNode& parent, const std::string& parent_name,
                     const std::string& key, bool required = true) const {
    if (!parent.isMap())
      throw Error(parent_name.empty() ? "(top level)" : parent_name, "must be a mapping");
    const cv::FileNode n = parent[key];
    if (n.empty() && required) throw Error(Join(parent_name, key), "missing field");
    return n;
  }

  double Number(const cv::FileNode& parent, const std::string& parent_name, const std::string& key,
                double lo, double hi) const {
    const std::string name = Join(parent_name, key);
    const cv::FileNode n = Child(parent, parent_name, key);
    return YamlNumber(n, path_, name, lo, hi);
  }

  std::vector<double> Numbers(const cv::FileNode& parent, const std::string& parent_name,
                              const std::string& key, size_t count, double lo, double hi) const {
    const std::string name = Join(parent_name, key);
    const cv::FileNode n = Child(parent, parent_name, key);
    if (!n.isSeq() || n.size() != count) {
      throw Error(name, "expected a list of " + std::to_string(count) + " numbers");
    }
    std::vector<double> out;
    for (const cv::FileNode item : n)
      out.push_back(YamlNumber(item, path_, name + "[" + std::to_string(out.size()) + "]", lo, hi));
    return out;
  }

  std::string String(const cv::FileNode& parent, const std::string& parent_name,
                     const std::string& key, bool required = true) const {
    const cv::FileNode n = Child(parent, parent_name, key, required);
    if (n.empty()) return "";
    if (!n.isString()) throw Error(Join(parent_name, key), "expected a string");
    return static_cast<std::string>(n);
  }

  InputError Error(const std::string& name, const std::string& what) const {
    return InputError(path_, 0, "field '" + name + "': " + what);
  }

 private:
  static std::string Join(const std::string& a, const std::string& b) {
    return a.empty() ? b : a + "." + b;
  }
  std::string path_;
};

Eigen::Vector3d ToVector3(const std::vector<double>& v, size_t offset = 0) {
  return Eigen::Vector3d(v[offset], v[offset + 1], v[offset + 2]);
}

void RequireIncreasing(const std::string& path, int line, double t, double previous,
                       const char* what) {
  if (!(t > previous)) {
    throw InputError(path, line,
                     std::string(what) + " goes backwards or repeats (" + std::to_string(t) +
                         " after " + std::to_string(previous) + ")");
  }
}

}  // namespace

std::string ReceiverLineProblem(const std::array<Eigen::Vector3d, kNumReceivers>& receivers) {
  for (int i = 1; i < kNumReceivers; ++i) {
    const Eigen::Vector3d d = receivers[i] - receivers[0];
    if (!(std::abs(d.x()) <= 1e-6 && std::abs(d.z()) <= 1e-6))
      return "receivers must lie on one line parallel to the robot's y axis (equal x and z), as "
             "eq. (sonar_measure) assumes";
    if (!(receivers[i].y() > receivers[i - 1].y()))
      return "receivers must be listed in increasing y, distinct";
  }
  return "";
}

RunConfig ReadRunConfig(const std::string& path) {
  cv::FileStorage storage = OpenYaml(path, "file");
  const YamlReader yaml(path);
  const cv::FileNode root = storage.root();
  RunConfig c;
  const double version = yaml.Number(root, "", "format_version", 1, 1000);
  if (version != kRunFormatVersion) {
    throw yaml.Error("format_version",
                     "this camsonar reads version " + std::to_string(kRunFormatVersion));
  }
  c.description = yaml.String(root, "", "description", false);
  if (!root["time_zero_s"].empty())
    c.time_zero_s = yaml.Number(root, "", "time_zero_s", 0, kMaxTimeS);

  const cv::FileNode cam = yaml.Child(root, "", "camera");
  if (!cam.isMap()) throw yaml.Error("camera", "expected a map");
  CameraModel& k = c.camera;
  k.width = static_cast<int>(yaml.Number(cam, "camera", "image_width", 16, 20000));
  k.height = static_cast<int>(yaml.Number(cam, "camera", "image_height", 16, 20000));
  k.fx = yaml.Number(cam, "camera", "fx", 1, 1e5);
  k.fy = yaml.Number(cam, "camera", "fy", 1, 1e5);
  k.cx = yaml.Number(cam, "camera", "cx", 0, k.width);
  k.cy = yaml.Number(cam, "camera", "cy", 0, k.height);
  const auto dist = yaml.Numbers(cam, "camera", "distortion", 5, -100, 100);
  std::copy(dist.begin(), dist.end(), k.distortion.begin());
  const auto r = yaml.Numbers(cam, "camera", "R_cam_robot", 9, -1.0 - 1e-9, 1.0 + 1e-9);
  k.R_cam_robot = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r.data());
  if ((k.R_cam_robot.transpose() * k.R_cam_robot - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      k.R_cam_robot.determinant() < 0) {
    throw yaml.Error("camera.R_cam_robot", "is not a rotation (orthonormal, determinant +1)");
  }
  k.t_cam_robot = ToVector3(yaml.Numbers(cam, "camera", "t_cam_robot", 3, -10, 10));
  c.camera_rate_hz = yaml.Number(cam, "camera", "rate_hz", 0.1, 1000);

  const cv::FileNode sonar = yaml.Child(root, "", "sonar");
  if (!sonar.isMap()) throw yaml.Error("sonar", "expected a map");
  const auto rec = yaml.Numbers(sonar, "sonar", "receivers", 3 * kNumReceivers, -10, 10);
  for (int i = 0; i < kNumReceivers; ++i) c.sonar.receivers[i] = ToVector3(rec, 3 * i);
  const std::string line = ReceiverLineProblem(c.sonar.receivers);
  if (!line.empty()) throw yaml.Error("sonar.receivers", line);
  const auto em = yaml.Numbers(sonar, "sonar", "emitter_offsets", 3 * kNumEmitters, -1, 1);
  for (int j = 0; j < kNumEmitters; ++j) c.sonar.emitter_offsets[j] = ToVector3(em, 3 * j);
  const bool has_speed = !sonar["speed_of_sound_mps"].empty();
  const bool has_temp = !sonar["temperature_c"].empty();
  if (has_speed == has_temp) {
    throw yaml.Error("sonar", "give exactly one of speed_of_sound_mps and temperature_c");
  }
  c.sonar.speed_of_sound_mps =
      has_speed
          ? yaml.Number(sonar, "sonar", "speed_of_sound_mps", 300, 400)
          : SpeedOfSoundFromTemperature(yaml.Number(sonar, "sonar", "temperature_c", -40, 60));
  c.sonar_rate_hz = yaml.Number(sonar, "sonar", "rate_hz", 0.1, 1000);
  if (!sonar["height_above_floor_m"].empty())
    c.sonar_height_above_floor_m = yaml.Number(sonar, "sonar", "height_above_floor_m", 0, 10);

  const cv::FileNode person = yaml.Child(root, "", "person");
  c.person_height_m = yaml.Number(person, "person", "height_m", 0.5, 2.5);
  c.initial_position = ToVector3(yaml.Numbers(person, "person", "initial_position", 3, -50, 50));
  if (c.initial_position.x() <= c.sonar.Origin().x()) {
    throw yaml.Error("person.initial_position",
                     "must be in front of the sonar array (x > array x)");
  }

  const cv::FileNode frames = yaml.Child(root, "", "frames");
  const std::string source = yaml.String(frames, "frames", "source");
  if (source == "video") {
    c.frame_source = FrameSource::kVideo;
    c.video_file = yaml.String(frames, "frames", "video");
  } else if (source == "images") {
    c.frame_source = FrameSource::kImages;
    c.image_pattern = yaml.String(frames, "frames", "image_pattern");
    std::string why;
    if (!ParseFramePattern(c.image_pattern, nullptr, &why))
      throw yaml.Error("frames.image_pattern", why);
  } else if (source == "none") {
    c.frame_source = FrameSource::kNone;
  } else {
    throw yaml.Error("frames.source", Excerpt(source) + " is not one of video, images, none");
  }
  return c;
}

void WriteRunConfig(const RunConfig& c, const std::string& path) {
  cv::FileStorage out(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
  if (!out.isOpened()) throw InputError(path, 0, "cannot create file");
  out << "format_version" << kRunFormatVersion;
  out << "description" << c.description;
  if (c.time_zero_s != 0) out << "time_zero_s" << c.time_zero_s;
  const CameraModel& k = c.camera;
  out << "camera"
      << "{";
  out << "image_width" << k.width << "image_height" << k.height;
  out << "fx" << k.fx << "fy" << k.fy << "cx" << k.cx << "cy" << k.cy;
  out << "distortion"
      << "[:";
  for (double d : k.distortion) out << d;
  out << "]";
  out << "R_cam_robot"
      << "[:";
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out << k.R_cam_robot(i, j);
  out << "]";
  out << "t_cam_robot"
      << "[:" << k.t_cam_robot.x() << k.t_cam_robot.y() << k.t_cam_robot.z() << "]";
  out << "rate_hz" << c.camera_rate_hz;
  out << "}";
  out << "sonar"
      << "{";
  out << "receivers"
      << "[:";
  for (const auto& r : c.sonar.receivers) out << r.x() << r.y() << r.z();
  out << "]";
  out << "emitter_offsets"
      << "[:";
  for (const auto& e : c.sonar.emitter_offsets) out << e.x() << e.y() << e.z();
  out << "]";
  out << "speed_of_sound_mps" << c.sonar.speed_of_sound_mps;
  out << "rate_hz" << c.sonar_rate_hz;
  if (std::isfinite(c.sonar_height_above_floor_m))
    out << "height_above_floor_m" << c.sonar_height_above_floor_m;
  out << "}";
  out << "person"
      << "{";
  out << "height_m" << c.person_height_m;
  out << "initial_position"
      << "[:" << c.initial_position.x() << c.initial_position.y() << c.initial_position.z() << "]";
  out << "}";
  out << "frames"
      << "{";
  switch (c.frame_source) {
    case FrameSource::kVideo:
      out << "source"
          << "video"
          << "video" << c.video_file;
      break;
    case FrameSource::kImages:
      out << "source"
          << "images"
          << "image_pattern" << c.image_pattern;
      break;
    case FrameSource::kNone:
      out << "source"
          << "none";
      break;
  }
  out << "}";
  out.release();
}

namespace {
const std::vector<std::string> kFramesHeader = {"index", "t"};
const std::vector<std::string> kSonarHeader = {"t", "tof_1", "tof_2", "tof_3", "tof_4"};
const std::vector<std::string> kTruthHeader = {"t", "x", "y", "z", "u", "v", "w", "h", "visible"};
}  // namespace

std::vector<FrameStamp> ReadFramesCsv(const std::string& path) {
  std::vector<FrameStamp> out;
  for (const CsvRow& row : ReadCsv(path, kFramesHeader)) {
    FrameStamp f;
    const double index = ParseCsvNumber(path, row, 0, kFramesHeader);
    f.t = ParseCsvTime(path, row, 1, kFramesHeader);
    if (index != static_cast<double>(static_cast<long>(out.size()))) {
      throw InputError(path, row.line,
                       "index " + row.fields[0] + " breaks the sequence 0, 1, 2, ... (expected " +
                           std::to_string(out.size()) + ")");
    }
    if (f.t < 0) throw InputError(path, row.line, "column 2 (t): time is negative");
    if (!out.empty()) RequireIncreasing(path, row.line, f.t, out.back().t, "time");
    f.index = static_cast<long>(index);
    out.push_back(f);
  }
  return out;
}

std::vector<SonarReading> ReadSonarCsv(const std::string& path) {
  std::vector<SonarReading> out;
  for (const CsvRow& row : ReadCsv(path, kSonarHeader)) {
    SonarReading s;
    s.t = ParseCsvTime(path, row, 0, kSonarHeader);
    if (s.t < 0) throw InputError(path, row.line, "column 1 (t): time is negative");
    if (!out.empty()) RequireIncreasing(path, row.line, s.t, out.back().t, "time");
    for (int i = 0; i < kNumReceivers; ++i) {
      const double tof = ParseCsvNumber(path, row, i + 1, kSonarHeader, /*allow_missing=*/true);
      if (!std::isnan(tof) && !(tof > 0 && tof <= kMaxTofS)) {
        throw InputError(path, row.line,
                         "column " + std::to_string(i + 2) + " (" + kSonarHeader[i + 1] +
                             "): " + row.fields[i + 1] + " s is out of physical range (0, " +
                             std::to_string(kMaxTofS) + "] s");
      }
      s.tof_s[i] = tof;
    }
    out.push_back(s);
  }
  return out;
}

TruthCsvReader::TruthCsvReader(const std::string& path) : csv_(path, kTruthHeader) {}

bool TruthCsvReader::Next(TruthSample* out) {
  if (!csv_.Next(&row_)) return false;
  const std::string& path = csv_.path();
  const CsvRow& row = row_;
  TruthSample s;
  s.t = ParseCsvTime(path, row, 0, kTruthHeader);
  if (s.t < 0) throw InputError(path, row.line, "column 1 (t): time is negative");
  if (have_previous_) RequireIncreasing(path, row.line, s.t, previous_t_, "time");
  for (int i = 0; i < 3; ++i) {
    s.position(i) = ParseCsvNumber(path, row, i + 1, kTruthHeader);
    if (std::abs(s.position(i)) > kMaxPositionM) {
      throw InputError(path, row.line,
                       "column " + std::to_string(i + 2) + " (" + kTruthHeader[i + 1] +
                           "): position beyond " + std::to_string(kMaxPositionM) + " m");
    }
  }
  s.box.u = ParseCsvNumber(path, row, 4, kTruthHeader, true);
  s.box.v = ParseCsvNumber(path, row, 5, kTruthHeader, true);
  s.box.w = ParseCsvNumber(path, row, 6, kTruthHeader, true);
  s.box.h = ParseCsvNumber(path, row, 7, kTruthHeader, true);
  if (s.box.w < 0 || s.box.h < 0) {
    throw InputError(path, row.line, "box width and height must not be negative");
  }
  // nan: not known (truth from a recording, docs/rosbag.md).
  s.visible = ParseCsvNumber(path, row, 8, kTruthHeader, true);
  if (s.visible < 0 || s.visible > 1) {
    throw InputError(path, row.line, "column 9 (visible): must be a fraction in [0, 1] or nan");
  }
  have_previous_ = true;
  previous_t_ = s.t;
  *out = s;
  return true;
}

std::vector<TruthSample> ReadTruthCsv(const std::string& path) {
  TruthCsvReader reader(path);
  std::vector<TruthSample> out;
  TruthSample s;
  while (reader.Next(&s)) out.push_back(s);
  return out;
}

void WriteFramesCsv(const std::vector<FrameStamp>& frames, const std::string& path) {
  CsvWriter w(path, kFramesHeader);
  for (const FrameStamp& f : frames) {
    w.Field(f.index).Field(f.t, 6);
    w.EndRow();
  }
  w.Close();
}

void WriteSonarCsv(const std::vector<SonarReading>& readings, const std::string& path) {
  CsvWriter w(path, kSonarHeader);
  for (const SonarReading& s : readings) {
    w.Field(s.t, 6);
    for (double tof : s.tof_s) w.Field(tof, 9);
    w.EndRow();
  }
  w.Close();
}

void WriteTruthCsv(const std::vector<TruthSample>& truth, const std::string& path) {
  CsvWriter w(path, kTruthHeader);
  for (const TruthSample& s : truth) {
    w.Field(s.t, 6).Field(s.position.x(), 6).Field(s.position.y(), 6).Field(s.position.z(), 6);
    w.Field(s.box.u, 3).Field(s.box.v, 3).Field(s.box.w, 3).Field(s.box.h, 3);
    w.Field(s.visible, 4);
    w.EndRow();
  }
  w.Close();
}

bool ParseFramePattern(const std::string& pattern, FramePattern* out, std::string* why) {
  // Never a format string: the pattern is parsed here, and only "%[0][width]d" (i, u, and the
  // l, ll length modifiers accepted) may appear, once; "%%" is a literal percent sign.
  FramePattern p;
  int fields = 0;
  auto fail = [&](const std::string& w) {
    if (why) *why = w + " (the frame index as one integer field, e.g. frames/%06d.png)";
    return false;
  };
  if (pattern.size() > 1024) return fail("is longer than 1024 characters");
  std::string* text = &p.prefix;
  for (size_t i = 0; i < pattern.size(); ++i) {
    const char ch = pattern[i];
    if (ch == '\0') return fail("holds a NUL byte");
    if (ch != '%') {
      *text += ch;
      continue;
    }
    if (i + 1 < pattern.size() && pattern[i + 1] == '%') {
      *text += '%';
      ++i;
      continue;
    }
    size_t j = i + 1;
    if (j < pattern.size() && pattern[j] == '0') {
      p.zero_pad = true;
      ++j;
    }
    int width = 0;
    while (j < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[j]))) {
      width = width * 10 + (pattern[j] - '0');
      if (width > 32) return fail("has a field wider than 32 digits");
      ++j;
    }
    for (int k = 0; k < 2 && j < pattern.size() && pattern[j] == 'l'; ++k) ++j;
    if (j >= pattern.size() || std::string("diu").find(pattern[j]) == std::string::npos)
      return fail("has a % conversion that is not an integer field");
    if (++fields > 1) return fail("has more than one % field");
    p.width = width;
    text = &p.suffix;
    i = j;
  }
  if (fields == 0) return fail("has no % field");
  if (out) *out = p;
  return true;
}

std::string FormatFramePattern(const FramePattern& p, long index) {
  const std::string sign = index < 0 ? "-" : "";
  const std::string digits = std::to_string(index < 0 ? -static_cast<long long>(index) : index);
  const int pad = std::max(0, p.width - static_cast<int>(sign.size() + digits.size()));
  const std::string field =
      p.zero_pad ? sign + std::string(pad, '0') + digits : std::string(pad, ' ') + sign + digits;
  return p.prefix + field + p.suffix;
}

std::string FrameImagePath(const Run& run, long index) {
  FramePattern p;
  std::string why;
  if (!ParseFramePattern(run.config.image_pattern, &p, &why))
    throw InputError(run.dir + "/run.yaml", 0, "frames.image_pattern " + why);
  return run.dir + "/" + FormatFramePattern(p, index);
}

Run LoadRun(const std::string& dir, bool check_frames) {
  if (!fs::is_directory(dir)) throw InputError(dir, 0, "is not a run directory");
  Run run;
  run.dir = dir;
  run.config = ReadRunConfig(dir + "/run.yaml");
  const RunConfig& c = run.config;
  if (c.frame_source != FrameSource::kNone) run.frames = ReadFramesCsv(dir + "/frames.csv");
  if (fs::exists(dir + "/sonar.csv") || c.frame_source != FrameSource::kNone) {
    run.sonar = ReadSonarCsv(dir + "/sonar.csv");
  }
  run.has_truth = fs::exists(dir + "/truth.csv");
  if (run.has_truth) run.truth = ReadTruthCsv(dir + "/truth.csv");
  run.has_measurements = fs::exists(dir + "/measurements.csv");
  if (run.has_measurements) run.measurements = ReadMeasurementLog(dir + "/measurements.csv");
  if (c.frame_source == FrameSource::kNone && !run.has_measurements) {
    throw InputError(dir, 0, "a run without frames (frames.source: none) needs measurements.csv");
  }

  if (check_frames && c.frame_source == FrameSource::kVideo) {
    const std::string video = dir + "/" + c.video_file;
    RequireRegularFile(video, "file (the video named by run.yaml)");
    cv::VideoCapture cap(video, cv::CAP_ANY);
    if (!cap.isOpened()) throw InputError(video, 0, "cannot be opened as a video");
    const long count = static_cast<long>(cap.get(cv::CAP_PROP_FRAME_COUNT));
    if (count != static_cast<long>(run.frames.size())) {
      throw InputError(video, 0,
                       "holds " + std::to_string(count) + " frames but frames.csv lists " +
                           std::to_string(run.frames.size()));
    }
    const int w = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH));
    const int h = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_HEIGHT));
    if (w != c.camera.width || h != c.camera.height) {
      throw InputError(video, 0,
                       "frames are " + std::to_string(w) + "x" + std::to_string(h) +
                           ", run.yaml says " + std::to_string(c.camera.width) + "x" +
                           std::to_string(c.camera.height));
    }
  } else if (check_frames && c.frame_source == FrameSource::kImages) {
    for (const FrameStamp& f : run.frames) {
      const std::string p = FrameImagePath(run, f.index);
      RequireRegularFile(p, "frame image (listed in frames.csv)", std::uintmax_t{1} << 30);
    }
    if (!run.frames.empty()) {
      const std::string p = FrameImagePath(run, 0);
      const cv::Mat first = cv::imread(p, cv::IMREAD_COLOR);
      if (first.empty()) throw InputError(p, 0, "cannot be read as an image");
      if (first.cols != c.camera.width || first.rows != c.camera.height) {
        throw InputError(p, 0,
                         "image is " + std::to_string(first.cols) + "x" +
                             std::to_string(first.rows) + ", run.yaml says " +
                             std::to_string(c.camera.width) + "x" +
                             std::to_string(c.camera.height));
      }
    }
  }
  return run;
}

OutputDir::OutputDir(const std::string& target, const std::vector<std::string>& inputs)
    : target_(target) {
  CheckOutputTarget(target, inputs, OutputKind::kDirectory);
  fs::path t(target);
  if (t.has_parent_path() && !fs::exists(t.parent_path())) {
    fs::create_directories(t.parent_path());
  }
  tmp_ = FreshPathBeside(target);
  if (!fs::create_directory(tmp_)) throw InputError(tmp_, 0, "cannot create directory");
  std::ofstream(fs::path(tmp_) / kOutputMarker)
      << "written by camsonar; a later run may replace this directory\n";
}
OutputDir::~OutputDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(tmp_, ec);
  }
}
void OutputDir::Commit() {
  std::error_code ec;
  const bool had_old = fs::exists(fs::symlink_status(target_, ec));
  std::string old;
  if (had_old) {
    CheckOutputTarget(target_, {}, OutputKind::kDirectory);  // still ours
    old = FreshPathBeside(target_);
    fs::rename(target_, old);
  }
  fs::rename(tmp_, target_);
  if (had_old) fs::remove_all(old);
  committed_ = true;
}

}  // namespace camsonar
