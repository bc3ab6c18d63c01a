#include <sys/stat.h>

// Every reader against every class of bad input, and round trips of every writer.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <regex>

#include "io/input_error.h"
#include "io/run.h"
#include "tests/test_util.h"

namespace camsonar {
namespace {

using testing::ReadText;
using testing::TempDir;
using testing::WriteText;

RunConfig SmallConfig() {
  RunConfig c;
  c.camera.width = 64;
  c.camera.height = 48;
  c.camera.fx = c.camera.fy = 60;
  c.camera.cx = 31.5;
  c.camera.cy = 23.5;
  c.camera.distortion = {0.01, -0.02, 0.0, 0.0, 0.0};
  SetForwardLookingExtrinsics(Eigen::Vector3d(0, 0, 0.12), 0.05, 0, &c.camera);
  for (int i = 0; i < kNumReceivers; ++i)
    c.sonar.receivers[i] = Eigen::Vector3d(0, -0.3 + 0.2 * i, 0);
  for (int j = 0; j < kNumEmitters; ++j)
    c.sonar.emitter_offsets[j] = Eigen::Vector3d(0.05, 0.01 * j, 0);
  c.sonar.speed_of_sound_mps = 343.5;
  c.initial_position = Eigen::Vector3d(3, 0.2, 0.05);
  c.frame_source = FrameSource::kImages;
  c.image_pattern = "img/%04d.png";
  c.description = "test fixture";
  return c;
}

// A complete, valid run of three image frames.
void WriteValidRun(const std::string& dir) {
  const RunConfig c = SmallConfig();
  WriteRunConfig(c, dir + "/run.yaml");
  std::filesystem::create_directories(dir + "/img");
  for (int i = 0; i < 3; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "/img/%04d.png", i);
    cv::imwrite(dir + name, cv::Mat(48, 64, CV_8UC3, cv::Scalar(10 * i, 20, 30)));
  }
  WriteText(dir + "/frames.csv", "index,t\n0,0.00\n1,0.04\n2,0.08\n");
  WriteText(
      dir + "/sonar.csv",
      "t,tof_1,tof_2,tof_3,tof_4\n0.01,0.0087,0.0088,,nan\n0.21,0.0090,0.0089,0.0089,0.0091\n");
  WriteText(
      dir + "/truth.csv",
      "t,x,y,z,u,v,w,h,visible\n0.00,3,0.2,0.05,30,24,8,35,1\n0.01,3,0.2,0.05,nan,nan,nan,nan,0\n");
  WriteText(dir + "/measurements.csv",
            "arrival_t,t,sensor,z0,z1,c00,c01,c11\n0.0,0.0,camera,30,24,9,0,9\n0.3,0.21,sonar,3.0,"
            "0.2,0.0025,0,0.0025\n");
}

// Expects LoadRun to fail with a message naming `file` (and `line` when > 0) and saying `what`.
void ExpectBad(const std::string& dir, const std::string& file, int line, const std::string& what) {
  try {
    LoadRun(dir);
    ADD_FAILURE() << "no error for " << file << ": " << what;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file), std::string::npos) << msg;
    if (line > 0) {
      EXPECT_EQ(e.line(), line) << msg;
      EXPECT_NE(msg.find(file + ":" + std::to_string(line) + ":"), std::string::npos) << msg;
    }
    EXPECT_NE(msg.find(what), std::string::npos) << "message: " << msg << "\nexpected: " << what;
  }
}

void Replace(const std::string& path, const std::string& from, const std::string& to) {
  std::string text = ReadText(path);
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from << " not in " << path;
  text.replace(at, from.size(), to);
  WriteText(path, text);
}

class BadRun : public ::testing::Test {
 protected:
  void SetUp() override { WriteValidRun(dir_.path()); }
  std::string F(const std::string& name) const { return dir_.File(name); }
  const std::string& D() const { return dir_.path(); }
  TempDir dir_;
};

TEST_F(BadRun, ValidFixtureLoads) {
  const camsonar::Run run = LoadRun(D());
  EXPECT_EQ(run.frames.size(), 3u);
  EXPECT_EQ(run.sonar.size(), 2u);
  EXPECT_TRUE(std::isnan(run.sonar[0].tof_s[2]));
  EXPECT_TRUE(std::isnan(run.sonar[0].tof_s[3]));
  EXPECT_TRUE(run.has_truth);
  EXPECT_TRUE(std::isnan(run.truth[1].box.u));
  ASSERT_EQ(run.measurements.size(), 2u);
  EXPECT_EQ(run.measurements[1].sensor, Sensor::kSonar);
}

TEST_F(BadRun, MissingFiles) {
  for (const char* name : {"run.yaml", "frames.csv", "sonar.csv"}) {
    WriteValidRun(D());
    std::filesystem::remove(F(name));
    ExpectBad(D(), name, 0, "missing");
  }
  WriteValidRun(D());
  std::filesystem::remove(F("img/0002.png"));
  ExpectBad(D(), "img/0002.png", 0, "missing frame image");
  EXPECT_THROW(LoadRun(D() + "/nope"), InputError);
}

TEST_F(BadRun, MissingYamlField) {
  Replace(F("run.yaml"), "fx:", "fx_typo:");
  ExpectBad(D(), "run.yaml", 0, "'camera.fx': missing field");
}

TEST_F(BadRun, MalformedYaml) {
  Replace(F("run.yaml"), "fy: 60.", "fy: abc60.");
  ExpectBad(D(), "run.yaml", 0, "'camera.fy': is not a number");
  WriteValidRun(D());
  WriteText(F("run.yaml"), "%YAML:1.0\n---\ncamera: [1, 2\n  fx: {\n");
  ExpectBad(D(), "run.yaml", 0, "not valid YAML");
}

TEST_F(BadRun, YamlValuesOutOfRange) {
  Replace(F("run.yaml"), "height_m: 1.7500000000000000e+00", "height_m: 5.0");
  ExpectBad(D(), "run.yaml", 0, "'person.height_m': 5 is out of range");
  WriteValidRun(D());
  Replace(F("run.yaml"), "speed_of_sound_mps: 3.4350000000000000e+02",
          "speed_of_sound_mps: 1.0e+03");
  ExpectBad(D(), "run.yaml", 0, "'sonar.speed_of_sound_mps'");
  WriteValidRun(D());
  Replace(F("run.yaml"), "fx: 60.", "fx: -60.");
  ExpectBad(D(), "run.yaml", 0, "'camera.fx'");
}

TEST_F(BadRun, NotARotation) {
  RunConfig c = SmallConfig();
  c.camera.R_cam_robot(0, 0) += 0.1;
  WriteRunConfig(c, F("run.yaml"));
  ExpectBad(D(), "run.yaml", 0, "is not a rotation");
}

TEST_F(BadRun, ReceiversNotCollinear) {
  RunConfig c = SmallConfig();
  c.sonar.receivers[2].x() += 0.05;
  WriteRunConfig(c, F("run.yaml"));
  ExpectBad(D(), "run.yaml", 0, "one line parallel");
}

TEST_F(BadRun, HeightAboveFloorIsOptionalAndChecked) {
  EXPECT_TRUE(std::isnan(LoadRun(D()).config.sonar_height_above_floor_m));
  RunConfig c = SmallConfig();
  c.sonar_height_above_floor_m = 0.75;
  WriteRunConfig(c, F("run.yaml"));
  EXPECT_DOUBLE_EQ(LoadRun(D()).config.sonar_height_above_floor_m, 0.75);
  // The floor in the robot frame: that far below the receiver line's origin; NaN without it.
  EXPECT_DOUBLE_EQ(FloorZ(LoadRun(D()).config), c.sonar.Origin().z() - 0.75);
  EXPECT_TRUE(std::isnan(FloorZ(SmallConfig())));
  for (const char* bad : {"-0.2", "12.0"}) {
    WriteRunConfig(c, F("run.yaml"));
    Replace(F("run.yaml"), "height_above_floor_m: 7.5000000000000000e-01",
            std::string("height_above_floor_m: ") + bad);
    ExpectBad(D(), "run.yaml", 0, "'sonar.height_above_floor_m'");
  }
  WriteRunConfig(c, F("run.yaml"));
  Replace(F("run.yaml"), "height_above_floor_m: 7.5000000000000000e-01",
          "height_above_floor_m: high");
  ExpectBad(D(), "run.yaml", 0, "'sonar.height_above_floor_m': is not a number");
}

TEST_F(BadRun, BothOrNeitherSpeedOfSound) {
  Replace(F("run.yaml"), "speed_of_sound_mps:", "temperature_c: 20\n   speed_of_sound_mps:");
  ExpectBad(D(), "run.yaml", 0, "exactly one of");
}

TEST_F(BadRun, CsvMalformedNumber) {
  Replace(F("sonar.csv"), "0.0090,", "0.00x90,");
  ExpectBad(D(), "sonar.csv", 3, "column 2 (tof_1): '0.00x90' is not a finite number");
  WriteValidRun(D());
  Replace(F("frames.csv"), "1,0.04", "1,inf");
  ExpectBad(D(), "frames.csv", 3, "not a finite number");
  WriteValidRun(D());
  Replace(F("truth.csv"), "0.00,3,0.2", "0.00,,0.2");
  ExpectBad(D(), "truth.csv", 2, "column 2 (x): a value is required");
}

TEST_F(BadRun, CsvWrongColumnCount) {
  Replace(F("sonar.csv"), "0.21,0.0090,0.0089,0.0089,0.0091", "0.21,0.0090,0.0089,0.0089");
  ExpectBad(D(), "sonar.csv", 3, "has 4 columns, expected 5");
  WriteValidRun(D());
  Replace(F("measurements.csv"), "camera,30,24,9,0,9", "camera,30,24,9,0,9,1");
  ExpectBad(D(), "measurements.csv", 2, "has 9 columns, expected 8");
}

TEST_F(BadRun, CsvWrongHeaderOrEmpty) {
  Replace(F("frames.csv"), "index,t", "idx,t");
  ExpectBad(D(), "frames.csv", 1, "expected 'index,t'");
  WriteValidRun(D());
  WriteText(F("sonar.csv"), "");
  ExpectBad(D(), "sonar.csv", 0, "is empty");
}

TEST_F(BadRun, TimeGoingBackwards) {
  Replace(F("frames.csv"), "2,0.08", "2,0.03");
  ExpectBad(D(), "frames.csv", 4, "goes backwards");
  WriteValidRun(D());
  Replace(F("sonar.csv"), "0.21,", "0.005,");
  ExpectBad(D(), "sonar.csv", 3, "goes backwards");
  WriteValidRun(D());
  Replace(F("truth.csv"), "0.01,3", "0.00,3");
  ExpectBad(D(), "truth.csv", 3, "goes backwards or repeats");
  WriteValidRun(D());
  Replace(F("measurements.csv"), "0.3,0.21,sonar", "-0.1,0.21,sonar");
  ExpectBad(D(), "measurements.csv", 3, "before t");
}

TEST_F(BadRun, FrameIndexSequence) {
  Replace(F("frames.csv"), "1,0.04", "5,0.04");
  ExpectBad(D(), "frames.csv", 3, "breaks the sequence");
}

TEST_F(BadRun, CsvValuesOutOfPhysicalRange) {
  Replace(F("sonar.csv"), "0.0087,", "0.5,");
  ExpectBad(D(), "sonar.csv", 2, "out of physical range");
  WriteValidRun(D());
  Replace(F("sonar.csv"), "0.0087,", "-0.0087,");
  ExpectBad(D(), "sonar.csv", 2, "out of physical range");
  WriteValidRun(D());
  Replace(F("truth.csv"), "35,1\n", "35,1.5\n");
  ExpectBad(D(), "truth.csv", 2, "(visible): must be a fraction");
  WriteValidRun(D());
  Replace(F("truth.csv"), "0.00,3,", "0.00,3000,");
  ExpectBad(D(), "truth.csv", 2, "position beyond");
  WriteValidRun(D());
  Replace(F("frames.csv"), "0,0.00", "0,-1.0");
  ExpectBad(D(), "frames.csv", 2, "negative");
}

TEST_F(BadRun, MeasurementLogContents) {
  Replace(F("measurements.csv"), "camera,30", "lidar,30");
  ExpectBad(D(), "measurements.csv", 2, "'lidar' is not a sensor");
  WriteValidRun(D());
  Replace(F("measurements.csv"), "9,0,9", "9,10,9");
  ExpectBad(D(), "measurements.csv", 2, "not positive definite");
  WriteValidRun(D());
  Replace(F("measurements.csv"), "0.3,0.21,sonar", "0.3,0.21,sonar");
  WriteText(F("measurements.csv"), ReadText(F("measurements.csv")) + "0.2,0.1,camera,1,1,1,0,1\n");
  ExpectBad(D(), "measurements.csv", 4, "arrival_t goes backwards");
  // Positive definite but useless: the inverse would overflow and give NaN metrics.
  WriteValidRun(D());
  Replace(F("measurements.csv"), "9,0,9", "1e-150,0,1e-150");
  ExpectBad(D(), "measurements.csv", 2, "nearly singular");
  WriteValidRun(D());
  Replace(F("measurements.csv"), "9,0,9", "9,8.99999999999,9");
  ExpectBad(D(), "measurements.csv", 2, "nearly singular");
  WriteValidRun(D());
  Replace(F("measurements.csv"), "0.3,0.21,sonar", "1e308,1e308,sonar");
  ExpectBad(D(), "measurements.csv", 3, "beyond the 1e10 s");
  WriteValidRun(D());
  Replace(F("truth.csv"), "0.01,3,", "1e300,3,");
  ExpectBad(D(), "truth.csv", 3, "beyond the 1e10 s");
}

TEST_F(BadRun, ImageSizeMismatch) {
  cv::imwrite(F("img/0000.png"), cv::Mat(40, 64, CV_8UC3, cv::Scalar(1, 2, 3)));
  ExpectBad(D(), "img/0000.png", 0, "image is 64x40, run.yaml says 64x48");
}

TEST_F(BadRun, VideoFrameCountMismatch) {
  RunConfig c = SmallConfig();
  c.frame_source = FrameSource::kVideo;
  c.video_file = "frames.avi";
  WriteRunConfig(c, F("run.yaml"));
  ExpectBad(D(), "frames.avi", 0, "missing file");
  cv::VideoWriter w(F("frames.avi"), cv::CAP_OPENCV_MJPEG,
                    cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, cv::Size(64, 48));
  ASSERT_TRUE(w.isOpened());
  for (int i = 0; i < 2; ++i) w.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(i, 2, 3)));
  w.release();
  ExpectBad(D(), "frames.avi", 0, "holds 2 frames but frames.csv lists 3");
  WriteText(F("frames.avi"), "not a video");
  ExpectBad(D(), "frames.avi", 0, "");
}

// frames.image_pattern is never a printf format: "%n" would write memory, "%s" read the stack.
// Exactly one integer field is accepted, and it formats as printf would.
TEST_F(BadRun, ImagePatternIsNotAFormatString) {
  for (const std::string bad :
       {"img/%n.png", "img/%s%s%s.png", "img/%04d_%d.png", "img/%x.png", "img/frame.png", "img/%",
        "img/%-4d.png", "img/%099d.png", "img/%04.2d.png", "img/%p"}) {
    Replace(F("run.yaml"), "img/%04d.png", bad);
    ExpectBad(D(), "run.yaml", 0, "frames.image_pattern");
    Replace(F("run.yaml"), bad, "img/%04d.png");
  }
  struct Case {
    const char* pattern;
    long index;
    const char* path;
  };
  for (const Case& c :
       {Case{"img/%04d.png", 7, "img/0007.png"}, Case{"%d", 123456, "123456"},
        Case{"a%%b_%6ld.jpg", 42, "a%b_    42.jpg"}, Case{"%lld%%", 12345678, "12345678%"},
        Case{"x%02u", 3, "x03"}, Case{"f%03i", 12345, "f12345"}}) {
    FramePattern p;
    std::string why;
    ASSERT_TRUE(ParseFramePattern(c.pattern, &p, &why)) << c.pattern << ": " << why;
    EXPECT_EQ(FormatFramePattern(p, c.index), c.path) << c.pattern;
  }
}

// YAML the parser must never see: nested 100,000 deep (OpenCV's parser recurses per level and
// would overflow the stack), a repeated key (OpenCV would silently read the first), a section
// that is a number instead of a mapping, a top level that is a list, a FIFO (would block).
TEST_F(BadRun, HostileYaml) {
  WriteText(F("run.yaml"), "%YAML:1.0\nformat_version: 1\ncamera: " + std::string(100000, '[') +
                               std::string(100000, ']') + "\n");
  ExpectBad(D(), "run.yaml", 3, "nested deeper than 64 levels");
  WriteText(F("run.yaml"), "%YAML:1.0\nformat_version: 1\n" + std::string(100000, ' ') + "a: 1\n");
  ExpectBad(D(), "run.yaml", 3, "indented more than 256 columns");
  // Found by the fuzzer (tests/fuzz): OpenCV's parser loops forever on these.
  WriteText(F("run.yaml"), "%YAML:1.0\n  s:5\n.0e-\n\n");
  ExpectBad(D(), "run.yaml", 2, "the first entry must start in column 1");
  WriteText(F("run.yaml"), "%YAML:1.\n -o\nF: -\nQ");
  ExpectBad(D(), "run.yaml", 2, "the first entry must start in column 1");
  WriteText(F("run.yaml"), "%YAML:1.0\na:\n    b: 1\n  c: 2\n");
  ExpectBad(D(), "run.yaml", 4, "indentation matches no enclosing level");
  WriteText(F("run.yaml"), "%YAML:1.0vL:1.0libration s[ 128\n    x: 1\n  y: 2\n");
  ExpectBad(D(), "run.yaml", 1, "a directive line must be %YAML:1.0 alone");
  WriteText(F("run.yaml"), "%YAML:1.\n---d:]\n: --\nF");
  ExpectBad(D(), "run.yaml", 2, "the document marker alone");
  WriteText(F("run.yaml"), "%YAML:1.0\n---\n: --\nF");
  ExpectBad(D(), "run.yaml", 3, "an entry without a key");
  WriteText(F("run.yaml"), "%YAML:1.\n---\n[]tar-\na");
  ExpectBad(D(), "run.yaml", 3, "the top level must be fields");
  WriteText(F("run.yaml"), "%YAML:1.0\nformat_version: 1\n{ a: 1 }\n");
  ExpectBad(D(), "run.yaml", 3, "the top level must be fields");
  WriteValidRun(D());
  std::string text = ReadText(F("run.yaml"));
  WriteText(F("run.yaml"), text + "format_version: 1\n");
  ExpectBad(D(), "run.yaml", 0, "field 'format_version' appears twice");
  Replace(F("run.yaml"), "format_version: 1\n", "");
  Replace(F("run.yaml"), "   fx: 60.", "   fx: 60.\n   fx: 61.");
  ExpectBad(D(), "run.yaml", 0, "field 'camera.fx' appears twice");
  WriteValidRun(D());
  const size_t camera = text.find("camera:");
  ASSERT_NE(camera, std::string::npos);
  WriteText(F("run.yaml"), text.substr(0, camera) + "camera: 7\n");
  ExpectBad(D(), "run.yaml", 0, "field 'camera': expected a map");
  WriteText(F("run.yaml"), "%YAML:1.0\n- 1\n- 2\n");
  ExpectBad(D(), "run.yaml", 0, "mapping at its top level");
  // Found by the fuzzer (tests/fuzz): OpenCV's parser threw std::length_error past every catch
  // (OpenYaml now also catches it); the shape check refuses this one before parsing.
  WriteText(F("run.yaml"), "%YAML:1.\n   t:0\n   :");
  ExpectBad(D(), "run.yaml", 2, "the first entry must start in column 1");
  WriteValidRun(D());
  std::filesystem::remove(F("run.yaml"));
  ASSERT_EQ(mkfifo(F("run.yaml").c_str(), 0600), 0);
  ExpectBad(D(), "run.yaml", 0, "is not a regular file");
}

// A CSV is read only from a regular file, and what a message quotes of it is short and
// printable: a 10 MB header, a BOM, binary bytes.
TEST_F(BadRun, CsvMessagesQuoteAShortPrintableExcerpt) {
  std::filesystem::remove(F("sonar.csv"));
  ASSERT_EQ(mkfifo(F("sonar.csv").c_str(), 0600), 0);
  ExpectBad(D(), "sonar.csv", 0, "is not a regular file");
  std::filesystem::remove(F("sonar.csv"));
  WriteText(F("sonar.csv"), std::string(10 << 20, 'x') + "\n");
  ExpectBad(D(), "sonar.csv", 1, "line longer than 65536 bytes");
  WriteText(F("sonar.csv"), std::string(60000, 'y') + "\n");
  try {
    LoadRun(D());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_LT(std::string(e.what()).size(), 400u) << e.what();
    EXPECT_NE(std::string(e.what()).find("(60000 bytes)"), std::string::npos) << e.what();
  }
  WriteValidRun(D());
  Replace(F("frames.csv"), "index,t", "\xEF\xBB\xBFindex,t");
  ExpectBad(D(), "frames.csv", 1, "header is '\\xEF\\xBB\\xBFindex,t'");
  WriteValidRun(D());
  Replace(F("sonar.csv"), "0.0087,", std::string("\x01\x02\xff", 3) + ",");
  ExpectBad(D(), "sonar.csv", 2, "'\\x01\\x02\\xFF' is not a finite number");
}

TEST(RunFormat, ConfigRoundTrips) {
  TempDir dir;
  const RunConfig c = SmallConfig();
  WriteRunConfig(c, dir.File("run.yaml"));
  const RunConfig r = ReadRunConfig(dir.File("run.yaml"));
  EXPECT_EQ(r.camera.width, c.camera.width);
  EXPECT_DOUBLE_EQ(r.camera.fx, c.camera.fx);
  EXPECT_DOUBLE_EQ(r.camera.distortion[1], c.camera.distortion[1]);
  EXPECT_LT((r.camera.R_cam_robot - c.camera.R_cam_robot).norm(), 1e-15);
  EXPECT_LT((r.camera.t_cam_robot - c.camera.t_cam_robot).norm(), 1e-15);
  for (int i = 0; i < kNumReceivers; ++i) EXPECT_EQ(r.sonar.receivers[i], c.sonar.receivers[i]);
  EXPECT_DOUBLE_EQ(r.sonar.speed_of_sound_mps, c.sonar.speed_of_sound_mps);
  EXPECT_EQ(r.initial_position, c.initial_position);
  EXPECT_EQ(r.image_pattern, c.image_pattern);
  EXPECT_EQ(r.description, c.description);
}

TEST(RunFormat, CsvFilesRoundTrip) {
  TempDir dir;
  std::vector<SonarReading> sonar = {{0.1, {0.01, std::nan(""), 0.0123456789, 0.02}}};
  WriteSonarCsv(sonar, dir.File("sonar.csv"));
  const auto s = ReadSonarCsv(dir.File("sonar.csv"));
  ASSERT_EQ(s.size(), 1u);
  EXPECT_TRUE(std::isnan(s[0].tof_s[1]));
  EXPECT_NEAR(s[0].tof_s[2], 0.0123456789, 1e-9);
  std::vector<Measurement> log(2);
  log[0].sensor = Sensor::kCamera;
  log[0].z = {320.1234, 240.5};
  log[0].covariance << 9, 0.5, 0.5, 9;
  log[1].arrival_t = log[1].t = 0.2;
  log[1].sensor = Sensor::kSonar;
  log[1].z = {3.123456, -0.5};
  log[1].covariance << 1e-7, 0, 0, 2.5e-3;
  WriteMeasurementLog(log, dir.File("m.csv"));
  const auto m = ReadMeasurementLog(dir.File("m.csv"));
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].z, log[0].z);
  EXPECT_DOUBLE_EQ(m[0].covariance(0, 1), 0.5);
  EXPECT_DOUBLE_EQ(m[1].covariance(0, 0), 1e-7);  // small variances keep their digits
  EXPECT_EQ(m[1].sensor, Sensor::kSonar);
}

TEST(OutputDir, NothingHalfWritten) {
  TempDir dir;
  const std::string target = dir.File("out");
  {
    OutputDir out(target);
    WriteText(out.File("a.txt"), "partial");
    // Destroyed without Commit(), as when a command fails part-way.
  }
  EXPECT_FALSE(std::filesystem::exists(target));
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
  {
    OutputDir out(target);
    WriteText(out.File("a.txt"), "first");
    out.Commit();
  }
  {
    OutputDir out(target);
    WriteText(out.File("b.txt"), "second");
    EXPECT_EQ(ReadText(target + "/a.txt"), "first");  // old output intact until commit
    out.Commit();
  }
  EXPECT_FALSE(std::filesystem::exists(target + "/a.txt"));
  EXPECT_EQ(ReadText(target + "/b.txt"), "second");
}

}  // namespace
}  // namespace camsonar
