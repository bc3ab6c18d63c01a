// ROS 1 bags: a rendered run written as bags by an independent writer (Debian's python3-rosbag,
// tests/rosbag/write_bag.py) in every form import-bag reads, imported back and held to the
// original; a split recording as one run; export-bag read back; every class of bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "io/frame_reader.h"
#include "io/run.h"
#include "tests/test_util.h"

namespace camsonar {
namespace {

using testing::TempDir;

using Result = testing::ShellResult;
using testing::RunShell;
Result Shell(const std::string& cmd) { return RunShell(cmd); }
Result Cli(const std::string& args) { return Shell(std::string(CAMSONAR_BINARY) + " " + args); }

// The rendered run, its frames as raw BGR and PNG, and the rig's numbers for the writer.
class Bags : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    ASSERT_EQ(Cli("simulate --duration_s=3 --seed=4 --out=" + F("run")).status, 0);
    const camsonar::Run run = LoadRun(F("run"));
    std::filesystem::create_directories(F("frames"));
    FrameReader reader(run);
    for (size_t i = 0; i < run.frames.size(); ++i) {
      const cv::Mat im = reader.Read(i);
      char name[32];
      std::snprintf(name, sizeof name, "frames/%06zu", i);
      std::ofstream(F(name) + ".bgr", std::ios::binary)
          .write(reinterpret_cast<const char*>(im.data), im.total() * im.elemSize());
      cv::imwrite(F(name) + ".png", im);
    }
    const CameraModel& k = run.config.camera;
    std::ofstream rig(F("rig.txt"));
    rig.precision(17);
    rig << k.width << " " << k.height << " " << k.fx << " " << k.fy << " " << k.cx << " " << k.cy;
    for (double d : k.distortion) rig << " " << d;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) rig << " " << k.R_cam_robot(r, c);
    for (int i = 0; i < 3; ++i) rig << " " << k.t_cam_robot(i);
    rig << " " << run.config.sonar.speed_of_sound_mps << "\n";
    rig.close();
    // What bags do not hold: the sonar array and the person, from the original run.
    testing::WriteText(F("rig.yaml"), testing::ReadText(F("run/run.yaml")));
  }
  static void TearDownTestSuite() {
    if (!std::getenv("KEEP"))
      delete dir_;
    else
      std::printf("kept %s\n", dir_->path().c_str());
  }
  static std::string F(const std::string& name) { return dir_->File(name); }

  // Writes bags with python3-rosbag; returns their paths.
  static std::vector<std::string> WriteBags(const std::string& name, const std::string& args,
                                            int split = 1) {
    const Result r =
        Shell("/usr/bin/python3 " + std::string(CAMSONAR_SOURCE_DIR) +
              "/tests/rosbag/write_bag.py " + F("run") + " " + F("frames") + " " + F("rig.txt") +
              " " + F(name) + " " + args + " --split=" + std::to_string(split));
    EXPECT_EQ(r.status, 0) << r.output;
    std::vector<std::string> bags;
    for (int k = 0; k < split; ++k) bags.push_back(F(name) + "_" + std::to_string(k) + ".bag");
    return bags;
  }
  static std::string Topics(const std::string& name, const std::string& body) {
    testing::WriteText(F(name), "%YAML:1.0\n" + body +
                                    "time_zero_s: 1000\nrun_yaml: rig.yaml\n"
                                    "initial_position: run_yaml\n");
    return F(name);
  }
  static std::string BagFlags(const std::vector<std::string>& bags) {
    std::string s;
    for (const std::string& b : bags) s += " --bag=" + b;
    return s;
  }
  static TempDir* dir_;
};
TempDir* Bags::dir_ = nullptr;

std::vector<std::vector<double>> CsvNumbers(const std::string& path, size_t columns) {
  std::vector<std::vector<double>> out;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<double> row;
    size_t at = 0;
    for (size_t c = 0; c < columns; ++c) {
      const size_t next = line.find(',', at);
      row.push_back(std::strtod(line.substr(at, next - at).c_str(), nullptr));
      at = next + 1;
    }
    out.push_back(row);
  }
  return out;
}

void ExpectSameRun(const std::string& original, const std::string& imported, bool exact_sonar) {
  EXPECT_EQ(testing::ReadText(imported + "/frames.csv"),
            testing::ReadText(original + "/frames.csv"));
  const auto a = CsvNumbers(original + "/sonar.csv", 5), b = CsvNumbers(imported + "/sonar.csv", 5);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    for (size_t c = 0; c < 5; ++c) {
      if (std::isnan(a[i][c])) {
        EXPECT_TRUE(std::isnan(b[i][c])) << i;
      } else {
        EXPECT_NEAR(a[i][c], b[i][c], exact_sonar ? 0 : 2e-9) << i << " " << c;
      }
    }
  }
  const auto ta = CsvNumbers(original + "/truth.csv", 4),
             tb = CsvNumbers(imported + "/truth.csv", 4);
  ASSERT_EQ(ta.size(), tb.size());
  for (size_t i = 0; i < ta.size(); ++i)
    for (size_t c = 0; c < 4; ++c) EXPECT_EQ(ta[i][c], tb[i][c]) << i;
  const camsonar::Run ro = LoadRun(original), ri = LoadRun(imported);
  EXPECT_EQ(ri.config.camera.fx, ro.config.camera.fx);
  EXPECT_EQ(ri.config.camera.cx, ro.config.camera.cx);
  EXPECT_LT((ri.config.camera.R_cam_robot - ro.config.camera.R_cam_robot).norm(), 1e-12);
  EXPECT_LT((ri.config.camera.t_cam_robot - ro.config.camera.t_cam_robot).norm(), 1e-12);
  EXPECT_EQ(ri.config.time_zero_s, 1000);
  FrameReader fa(ro), fb(ri);
  for (size_t i = 0; i < ro.frames.size(); ++i) {
    const cv::Mat x = fa.Read(i).clone();
    const cv::Mat y = fb.Read(i);
    ASSERT_EQ(cv::norm(x, y, cv::NORM_INF), 0) << "frame " << i;
  }
}

const char* kRawTopics =
    "image: { topic: /camera/image_raw, write_as: png }\ncamera_info: /camera/camera_info\n"
    "frames: { robot: base_link, camera: camera_optical }\nsonar: { topic: /sonar/tof }\n"
    "truth: { topic: /person/position }\n";
const char* kCompressedTopics =
    "image: { topic: /camera/image_raw/compressed, write_as: png }\n"
    "camera_info: /camera/camera_info\n"
    "frames: { robot: base_link, camera: camera_optical }\n"
    "sonar: { range_topics: [ /sonar/range_1, /sonar/range_2, /sonar/range_3, /sonar/range_4 ] }\n"
    "truth: { frame: torso }\n";

TEST_F(Bags, RawImagesAndTheSonarArrayImportAsTheOriginalRun) {
  const auto bags = WriteBags("raw", "--images=raw --sonar=array --truth=point");
  const Result r = Cli("import-bag" + BagFlags(bags) +
                       " --topics=" + Topics("raw.yaml", kRawTopics) + " --out=" + F("raw-run"));
  ASSERT_EQ(r.status, 0) << r.output;
  ExpectSameRun(F("run"), F("raw-run"), true);
  // track gives the same metrics on the imported run as on the original.
  ASSERT_EQ(Cli("track --run=" + F("run") + " --estimators=ekf,batch --out=" + F("t0")).status, 0);
  ASSERT_EQ(Cli("track --run=" + F("raw-run") + " --estimators=ekf,batch --out=" + F("t1")).status,
            0);
  for (const char* f : {"ekf.csv", "batch.csv", "tracker.csv", "measurements.csv"})
    EXPECT_EQ(testing::ReadText(F("t0/") + f), testing::ReadText(F("t1/") + f)) << f;
  // JPEG images (the default) and an MJPG video: the same frames, near the original's pixels.
  for (const std::string format : {"", ", write_as: video"}) {
    std::string body = kRawTopics;
    body.replace(body.find(", write_as: png"), 15, format);
    const std::string out = F(format.empty() ? "jpeg-run" : "video-run");
    const Result v = Cli("import-bag" + BagFlags(bags) + " --topics=" + Topics("lossy.yaml", body) +
                         " --out=" + out);
    ASSERT_EQ(v.status, 0) << v.output;
    EXPECT_TRUE(
        std::filesystem::exists(out + (format.empty() ? "/frames/000000.jpg" : "/frames.avi")));
    const camsonar::Run ro = LoadRun(F("run")), rv = LoadRun(out);
    ASSERT_EQ(rv.frames.size(), ro.frames.size());
    FrameReader fa(ro), fb(rv);
    for (size_t i = 0; i < ro.frames.size(); i += 10) {
      const cv::Mat a = fa.Read(i), b = fb.Read(i);
      EXPECT_LT(cv::norm(a, b, cv::NORM_L1) / a.total() / 3, 3.0) << out << " frame " << i;
    }
  }
  // --stamps=receive takes the frames' times from the bag's record times (the writer records
  // each frame at its header stamp, so the times are the same here).
  {
    const Result rt = Cli("import-bag" + BagFlags(bags) + " --stamps=receive --topics=" +
                          Topics("raw.yaml", kRawTopics) + " --out=" + F("receive-run"));
    ASSERT_EQ(rt.status, 0) << rt.output;
    EXPECT_EQ(testing::ReadText(F("receive-run/frames.csv")),
              testing::ReadText(F("run/frames.csv")));
    EXPECT_EQ(Cli("import-bag" + BagFlags(bags) + " --stamps=sometimes --topics=" + F("raw.yaml") +
                  " --out=" + F("bad-stamps"))
                  .status,
              2);
  }
  // --list names every topic with its type.
  const Result list = Cli("import-bag --list" + BagFlags(bags));
  EXPECT_EQ(list.status, 0);
  for (const char* s : {"/camera/image_raw", "sensor_msgs/Image", "/tf_static", "/sonar/tof"})
    EXPECT_NE(list.output.find(s), std::string::npos) << s;
}

TEST_F(Bags, CompressedImagesRangesAndTfTruthInASplitRecordingImportAsOneRun) {
  const auto bags = WriteBags("cmp", "--images=compressed --sonar=range --truth=tf", 3);
  const Result r =
      Cli("import-bag" + BagFlags(bags) + " --topics=" + Topics("cmp.yaml", kCompressedTopics) +
          " --out=" + F("cmp-run"));
  ASSERT_EQ(r.status, 0) << r.output;
  ExpectSameRun(F("run"), F("cmp-run"), false);
}

TEST_F(Bags, ExportedEstimatesReadBackWithPythonRosbag) {
  ASSERT_EQ(Cli("track --run=" + F("run") + " --estimators=ekf --out=" + F("te")).status, 0);
  const Result e = Cli("export-bag --track=" + F("te") + " --out=" + F("est.bag"));
  ASSERT_EQ(e.status, 0) << e.output;
  const Result py = Shell(
      "/usr/bin/python3 -c \"import rosbag; b = rosbag.Bag('" + F("est.bag") +
      "'); print({t: n.message_count for t, n in b.get_type_and_topic_info().topics.items()}); "
      "m = next(b.read_messages(topics=['/camsonar/ekf']))[1]; print('x=%.6f' % m.point.x)\"");
  ASSERT_EQ(py.status, 0) << py.output;
  const std::string ekf = testing::ReadText(F("te/ekf.csv"));
  const size_t row = ekf.find('\n') + 1;
  const std::string x = ekf.substr(ekf.find(',', row) + 1, 8);
  EXPECT_NE(py.output.find("x=" + x), std::string::npos) << py.output << " vs " << x;
  const long estimates = std::count(ekf.begin(), ekf.end(), '\n') - 1;
  EXPECT_NE(py.output.find("'/camsonar/ekf': " + std::to_string(estimates)), std::string::npos)
      << py.output;
  EXPECT_NE(py.output.find("/camsonar/tracker/box"), std::string::npos);
  // Ours is replaced; a foreign file is not.
  EXPECT_EQ(Cli("export-bag --track=" + F("te") + " --out=" + F("est.bag")).status, 0);
  testing::WriteText(F("notes.bag"), "mine\n");
  EXPECT_EQ(Cli("export-bag --track=" + F("te") + " --out=" + F("notes.bag")).status, 2);
  EXPECT_EQ(testing::ReadText(F("notes.bag")), "mine\n");
}

// Each class of bad input: exit 2, a message naming the bag (and topic and message where one
// is at fault), and no output directory left behind.
TEST_F(Bags, BadInputIsRefusedNamingBagTopicAndMessage) {
  const auto bags = WriteBags("good", "--images=raw --sonar=array --truth=pose");
  const std::string good = bags[0];
  auto refused = [&](const std::string& args, const std::string& says) {
    const Result r = Cli("import-bag " + args + " --out=" + F("bad-out"));
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(says), std::string::npos) << args << "\n" << r.output;
    EXPECT_FALSE(std::filesystem::exists(F("bad-out"))) << args;
  };
  const std::string base =
      "camera_info: /camera/camera_info\nframes: { robot: base_link, camera: camera_optical }\n";
  const std::string raw = "image: { topic: /camera/image_raw }\n";
  // A truncated bag, and a file that is not a bag.
  {
    const std::string text = testing::ReadText(good);
    testing::WriteText(F("cut.bag"), text.substr(0, text.size() / 2));
    testing::WriteText(F("not.bag"), "hello\n");
  }
  const std::string t_ok = Topics("ok.yaml", raw + base + "sonar: { topic: /sonar/tof }\n");
  refused("--bag=" + F("cut.bag") + " --topics=" + t_ok, "cut.bag");
  // A record claiming a 2 GB header (what the fuzzer found rosbag would allocate): refused
  // before rosbag reads it.
  {
    std::string text = testing::ReadText(good);
    text.replace(13, 4, std::string("\xff\xff\xff\x7f", 4));
    testing::WriteText(F("huge.bag"), text);
  }
  refused("--bag=" + F("huge.bag") + " --topics=" + t_ok,
          "the record at byte 13 claims a header beyond the end");
  // A connection record's field longer than its record (roscpp's header parser read past its
  // buffer on one: the bag fuzzer's crash).
  {
    std::string text = testing::ReadText(good);
    const size_t at = text.find("message_definition=");
    ASSERT_NE(at, std::string::npos);
    text.replace(at - 4, 4, std::string("\xff\xff\xff\x00", 4));
    testing::WriteText(F("field.bag"), text);
  }
  refused("--bag=" + F("field.bag") + " --topics=" + t_ok,
          "has a header field longer than its header");
  // A message record's 'time' field one byte short, so its header ends inside the next field's
  // length (roscpp read 4 bytes past it: the fuzzer's second heap overflow).
  {
    std::string text = testing::ReadText(good);
    const size_t at = text.find(std::string("\x0d\x00\x00\x00time=", 9));
    ASSERT_NE(at, std::string::npos);
    text[at] = '\x0c';
    testing::WriteText(F("short-field.bag"), text);
  }
  refused("--bag=" + F("short-field.bag") + " --topics=" + t_ok, "not a readable ROS 1 bag");
  // An image whose data length claims 4 GB in a bag of a few MB (roscpp would zero-fill it
  // before finding the bytes missing: the bag fuzzer's out-of-memory): a corrupt message.
  {
    std::string text = testing::ReadText(good);
    const std::string step_and_length("\x80\x07\x00\x00\x00\x10\x0e\x00", 8);
    const size_t at = text.find(step_and_length);
    ASSERT_NE(at, std::string::npos);
    text.replace(at + 4, 4, std::string("\x00\x00\x00\xf0", 4));
    testing::WriteText(F("length.bag"), text);
  }
  refused("--bag=" + F("length.bag") + " --topics=" + t_ok,
          "topic '/camera/image_raw', message 1: the message claims more memory than there is");
  refused("--bag=" + F("not.bag") + " --topics=" + t_ok, "not a readable ROS 1 bag");
  // A topic that is not there, one of the wrong type.
  refused("--bag=" + good +
              " --topics=" + Topics("t1.yaml", "image: { topic: /camera/nothing }\n" + base),
          "topic '/camera/nothing' (image) is not in");
  refused("--bag=" + good + " --topics=" +
              Topics("t2.yaml", raw + base + "sonar: { topic: /camera/camera_info }\n"),
          "is sensor_msgs/CameraInfo, sonar must be");
  // CameraInfo named but absent; no tf path between the frames.
  refused("--bag=" + good + " --topics=" +
              Topics("t3.yaml", raw + "camera_info: /no/info\n"
                                      "frames: { robot: base_link, camera: camera_optical }\n"),
          "topic '/no/info' (camera_info) is not in");
  refused("--bag=" + good + " --topics=" +
              Topics("t4.yaml", raw + "camera_info: /camera/camera_info\n"
                                      "frames: { robot: odom, camera: camera_optical }\n"),
          "no tf path between frames 'odom' and 'camera_optical'");
  // Unknown field and topics.yaml errors name the file.
  refused("--bag=" + good + " --topics=" + Topics("t5.yaml", raw + base + "colour: 1\n"),
          "t5.yaml: field 'colour': unknown field");
  // Messages a bag can hold but camsonar cannot use: an unsupported encoding, a sonar array of
  // the wrong length, stamps going backwards; each names topic and message.
  const Result w = Shell(
      "/usr/bin/python3 - <<'EOF'\n"
      "import rosbag, rospy\n"
      "from sensor_msgs.msg import Image\n"
      "from std_msgs.msg import Float64MultiArray\n"
      "def im(s, enc='rgb8'):\n"
      "  m = Image(); m.header.stamp = rospy.Time(1000 + s); m.width = 32\n"
      "  m.height = 24; m.encoding = enc; m.step = 96; m.data = bytes(96 * 24)\n"
      "  return m\n"
      "for name, msgs in [('enc', [im(1), im(2, '16UC1')]),\n"
      "                   ('back', [im(2), im(1)])]:\n"
      "  b = rosbag.Bag('" +
      F("") +
      "' + name + '.bag', 'w')\n"
      "  for i, m in enumerate(msgs): b.write('/camera/image_raw', m, rospy.Time(1010 + i))\n"
      "  b.close()\n"
      "b = rosbag.Bag('" +
      F("") +
      "short.bag', 'w')\n"
      "b.write('/camera/image_raw', im(1), rospy.Time(1001))\n"
      "a = Float64MultiArray(); a.data = [0.01, 0.01, 0.01]\n"
      "b.write('/sonar/tof', a, rospy.Time(1001.5))\n"
      "b.close()\n"
      "EOF");
  ASSERT_EQ(w.status, 0) << w.output;
  const std::string no_tf = Topics("t6.yaml", raw + "sonar: { topic: /sonar/tof }\n");
  const std::string img_only = Topics("t7.yaml", raw);
  refused("--bag=" + F("enc.bag") + " --topics=" + img_only,
          "topic '/camera/image_raw', message 2: image encoding '16UC1'");
  refused("--bag=" + F("back.bag") + " --topics=" + img_only,
          "topic '/camera/image_raw', message 2: frame stamps go backwards");
  refused("--bag=" + F("short.bag") + " --topics=" + no_tf,
          "topic '/sonar/tof', message 1: sonar array of 3 values");
  // No CameraInfo and no run_yaml: no intrinsics, refused before anything is read.
  testing::WriteText(F("t8.yaml"), "%YAML:1.0\n" + raw + "frames: { camera: camera_optical }\n");
  refused("--bag=" + good + " --topics=" + F("t8.yaml"), "no camera intrinsics");
}

// mono8, bgr8 and Bayer frames become BGR as cv_bridge makes them; a Float32MultiArray sonar
// reads as the Float64 one.
TEST_F(Bags, EncodingsAndFloat32SonarImport) {
  const Result w = Shell(
      "/usr/bin/python3 - <<'EOF'\n"
      "import rosbag, rospy\n"
      "from sensor_msgs.msg import Image\n"
      "from std_msgs.msg import Float32MultiArray\n"
      "b = rosbag.Bag('" +
      F("enc-ok.bag") +
      "', 'w')\n"
      "for k, (enc, ch) in enumerate([('mono8', 1), ('bgr8', 3), "
      "('bayer_rggb8', 1), ('bgra8', 4)]):\n"
      "  m = Image(); m.header.stamp = rospy.Time(1000 + k); m.width = 640\n"
      "  m.height = 480; m.encoding = enc; m.step = 640 * ch\n"
      "  m.data = bytes([40 + k] * (640 * ch * 480))\n"
      "  b.write('/camera/image_raw', m, m.header.stamp)\n"
      "  a = Float32MultiArray(); a.data = [0.01, 0.02, float('nan'), 0.03]\n"
      "  b.write('/sonar/tof', a, m.header.stamp)\n"
      "b.close()\n"
      "EOF");
  ASSERT_EQ(w.status, 0) << w.output;
  const Result r = Cli("import-bag --bag=" + F("enc-ok.bag") + " --topics=" +
                       Topics("enc-ok.yaml",
                              "image: { topic: /camera/image_raw, write_as: png }\n"
                              "sonar: { topic: /sonar/tof }\n") +
                       " --out=" + F("enc-run"));
  ASSERT_EQ(r.status, 0) << r.output;
  const camsonar::Run run = LoadRun(F("enc-run"));
  ASSERT_EQ(run.frames.size(), 4u);
  FrameReader frames(run);
  for (int k : {0, 1, 3}) {  // uniform frames: every channel the value written
    const cv::Scalar mean = cv::mean(frames.Read(k));
    for (int c = 0; c < 3; ++c) EXPECT_EQ(mean[c], 40 + k) << k << " " << c;
  }
  EXPECT_EQ(frames.Read(2).type(), CV_8UC3);
  ASSERT_EQ(run.sonar.size(), 4u);
  EXPECT_FLOAT_EQ(run.sonar[0].tof_s[1], 0.02f);
  EXPECT_TRUE(std::isnan(run.sonar[0].tof_s[2]));
}

}  // namespace
}  // namespace camsonar
