// The recorded-run format (docs/run-format.md): a directory with run.yaml, frames (an MJPG .avi
// or an image sequence) with frames.csv, sonar.csv, and optionally truth.csv and measurements.csv.
// Every reader validates strictly and throws InputError naming the file and line.
#pragma once

#include <Eigen/Core>
#include <array>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "io/csv.h"
#include "io/measurement_log.h"
#include "models/box_model.h"
#include "models/camera_model.h"
#include "models/sonar_model.h"

namespace camsonar {

constexpr int kRunFormatVersion = 1;

enum class FrameSource { kNone, kVideo, kImages };

struct RunConfig {
  CameraModel camera;
  double camera_rate_hz = 25.0;
  SonarArray sonar;
  double sonar_rate_hz = 5.0;
  double person_height_m = 1.75;
  // How high the receiver line is above the floor the person walks on (metres; optional, NaN
  // when the run does not say): with it the estimators keep the pod between the floor and the
  // wearer's head (problems/height_bounds.h).
  double sonar_height_above_floor_m = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d initial_position = Eigen::Vector3d(3, 0, 0);  // pod, robot frame
  FrameSource frame_source = FrameSource::kVideo;
  std::string video_file = "frames.avi";          // relative to the run directory
  std::string image_pattern = "frames/%06d.png";  // printf pattern of the frame index
  std::string description;                        // free text, e.g. how it was made
  // The clock the run's times count from (seconds; e.g. the ROS time a bag's import took as 0),
  // so results can be put back on the recording's clock. 0 when the run has its own clock.
  double time_zero_s = 0;
};

// The floor's z in the robot frame (the receiver line's height above it below the array's
// origin); NaN when the run does not give sonar.height_above_floor_m.
inline double FloorZ(const RunConfig& c) {
  return c.sonar.Origin().z() - c.sonar_height_above_floor_m;  // NaN propagates
}

struct FrameStamp {
  long index = 0;
  double t = 0;
};

struct SonarReading {
  double t = 0;
  std::array<double, kNumReceivers> tof_s;  // NaN: no echo
};

struct TruthSample {
  double t = 0;
  Eigen::Vector3d position;  // pod, robot frame
  PixelBox box;              // the person's true extent in the image; NaN when not projectable
  double visible = 0;        // fraction of the person's pixels that are in the image and unoccluded
};

struct Run {
  std::string dir;
  RunConfig config;
  std::vector<FrameStamp> frames;
  std::vector<SonarReading> sonar;
  std::vector<TruthSample> truth;         // empty when truth.csv is absent
  std::vector<Measurement> measurements;  // empty when measurements.csv is absent
  bool has_truth = false;
  bool has_measurements = false;
};

// Physical limits the readers enforce.
constexpr double kMaxTofS = 0.1;          // ~34 m of travel: far beyond any array's range
constexpr double kMaxPositionM = 1000.0;  // sanity bound on truth, far beyond any sensor

RunConfig ReadRunConfig(const std::string& yaml_path);
// Empty when the receivers lie on one line parallel to the robot's y axis, listed in increasing
// y, as eq. (sonar_measure) assumes; otherwise what is wrong.
std::string ReceiverLineProblem(const std::array<Eigen::Vector3d, kNumReceivers>& receivers);
void WriteRunConfig(const RunConfig& config, const std::string& yaml_path);

std::vector<FrameStamp> ReadFramesCsv(const std::string& path);
std::vector<SonarReading> ReadSonarCsv(const std::string& path);
std::vector<TruthSample> ReadTruthCsv(const std::string& path);
// truth.csv row by row, with ReadTruthCsv's checks: memory is one row.
class TruthCsvReader {
 public:
  explicit TruthCsvReader(const std::string& path);
  bool Next(TruthSample* s);  // false at the end of the file
  const std::string& path() const { return csv_.path(); }

 private:
  CsvReader csv_;
  CsvRow row_;
  bool have_previous_ = false;
  double previous_t_ = 0;
};
void WriteFramesCsv(const std::vector<FrameStamp>& frames, const std::string& path);
void WriteSonarCsv(const std::vector<SonarReading>& readings, const std::string& path);
void WriteTruthCsv(const std::vector<TruthSample>& truth, const std::string& path);

// Reads and validates a whole run directory, including that the frames on disk match
// frames.csv (count and image size). `check_frames` = false skips opening the video.
Run LoadRun(const std::string& dir, bool check_frames = true);

// Path of frame `index` for an image-sequence run.
std::string FrameImagePath(const Run& run, long index);

// frames.image_pattern, parsed: text, one integer field (zero-padded to `width`), text.
struct FramePattern {
  std::string prefix, suffix;
  int width = 0;
  bool zero_pad = false;
};
// False (with the reason) unless the pattern holds exactly one "%[0][width]d" field ("%%" is a
// literal %); it is never used as a printf format.
bool ParseFramePattern(const std::string& pattern, FramePattern* out, std::string* why);
// What printf would make of the pattern for this index (the same bytes, for patterns that pass).
std::string FormatFramePattern(const FramePattern& p, long index);

// A directory written under a temporary name and renamed into place by Commit(), so a failed
// or interrupted command leaves nothing half-written. An existing target is replaced only at
// Commit(). Destruction without Commit() removes the temporary directory.
class OutputDir {
 public:
  // Refuses (InputError) a target that is or holds one of `inputs`, or that exists and is not
  // an earlier output (io/output_guard.h), before any work is done.
  explicit OutputDir(const std::string& target, const std::vector<std::string>& inputs = {});
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;
  const std::string& path() const { return tmp_; }
  std::string File(const std::string& name) const { return tmp_ + "/" + name; }
  void Commit();

 private:
  std::string target_;
  std::string tmp_;
  bool committed_ = false;
};

}  // namespace camsonar
