// libFuzzer targets for every reader of untrusted input (scripts/fuzz.sh builds and runs them).
// Each writes the input to a private temporary file and reads it back as the reader would a
// user's file. A reader may refuse input only with InputError (or std::invalid_argument, for
// values the CLI maps to exit status 2); anything else that escapes, and every crash, leak or
// sanitizer report, is a finding. CAMSONAR_FUZZ_READER (a compile definition) picks the reader.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "bags/import_bag.h"
#include "eval/mot.h"
#include "eval/sequence.h"
#include "eval/study.h"
#include "io/calibration_file.h"
#include "io/input_error.h"
#include "io/measurement_log.h"
#include "io/run.h"
#include "io/sweep.h"
#include "sim/scene.h"
#include "sonar/sonar_gpr_model.h"
#include "vision/kcf_tracker.h"

namespace {

const std::string& Dir() {
  static const std::string dir = [] {
    std::string t = (std::filesystem::temp_directory_path() / "camsonar-fuzz-XXXXXX").string();
    if (!mkdtemp(t.data())) std::abort();
    return t;
  }();
  return dir;
}

std::string Write(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = Dir() + "/" + name;
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

void Read(const uint8_t* data, size_t size) {
  using namespace camsonar;
  const std::string reader = CAMSONAR_FUZZ_READER;
  if (reader == "run_yaml") {
    ReadRunConfig(Write("run.yaml", data, size));
  } else if (reader == "frames_csv") {
    ReadFramesCsv(Write("frames.csv", data, size));
  } else if (reader == "sonar_csv") {
    ReadSonarCsv(Write("sonar.csv", data, size));
  } else if (reader == "truth_csv") {
    ReadTruthCsv(Write("truth.csv", data, size));
  } else if (reader == "sweep_csv") {
    ReadSweepCsv(Write("sweep.csv", data, size));
  } else if (reader == "measurement_log") {
    ReadMeasurementLog(Write("measurements.csv", data, size));
  } else if (reader == "scene") {
    LoadScene(Write("scene.yaml", data, size));
  } else if (reader == "sonar_model") {
    SonarGprModel::Load(Write("model.yaml", data, size));
  } else if (reader == "tracker_options") {
    TrackerOptions::Load(Write("tracker.yaml", data, size));
  } else if (reader == "mot") {
    ReadMotGroundTruth(Write("gt.txt", data, size));
  } else if (reader == "topics_yaml") {
    ReadBagTopics(Write("topics.yaml", data, size));
  } else if (reader == "bag") {
    // A bag imported as data/rosbag/topics.yaml describes one, without a run_yaml.
    BagTopics t;
    t.image_topic = "/camera/image_raw";
    t.camera_info_topic = "/camera/camera_info";
    t.camera_frame = "camera_optical";
    t.sonar_topic = "/sonar/tof";
    t.truth_topic = "/person/position";
    t.write_frames_as = BagTopics::FrameFormat::kPng;
    ImportBagOptions o;
    o.bags = {Write("in.bag", data, size)};
    o.topics = t;
    o.out_dir = Dir() + "/out";
    std::filesystem::remove_all(o.out_dir);
    std::filesystem::create_directories(o.out_dir);
    ImportBags(o);
  } else if (reader == "study_spec") {
    LoadStudySpec(Write("study.yaml", data, size));
  } else if (reader == "calibration") {
    ReadCalibrationFile(Write("calibration.yaml", data, size));
  } else if (reader == "otb") {
    std::filesystem::create_directories(Dir() + "/otb/img");
    Write("otb/groundtruth_rect.txt", data, size);
    Sequence s(Dir() + "/otb");
  } else {
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    Read(data, size);
  } catch (const camsonar::InputError&) {
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
