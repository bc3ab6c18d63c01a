// The CLI as a user meets it: help, exit status and messages on bad input, no partial output.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "io/run.h"
#include "tests/test_util.h"

namespace camsonar {
namespace {

using testing::TempDir;

using Result = testing::ShellResult;

Result RunCli(const std::string& args) {
  return testing::RunShell(std::string(CAMSONAR_BINARY) + " " + args);
}

double JsonNumberAfter(const std::string& json, const std::string& section,
                       const std::string& key) {
  const size_t s = json.find("\"" + section + "\"");
  if (s == std::string::npos) return std::nan("");
  const size_t k = json.find("\"" + key + "\"", s);
  if (k == std::string::npos) return std::nan("");
  return std::strtod(json.c_str() + json.find(':', k) + 1, nullptr);
}

TEST(Cli, HelpExplainsEachCommand) {
  const Result top = RunCli("--help");
  EXPECT_EQ(top.status, 0);
  for (const char* c : {"simulate", "info", "demo", "contact-sheet"})
    EXPECT_NE(top.output.find(c), std::string::npos);
  const Result sim = RunCli("simulate --help");
  EXPECT_EQ(sim.status, 0);
  for (const char* f : {"--scene", "--duration_s", "--seed", "--out", "--measurements_only",
                        "--sweep", "--robot"}) {
    EXPECT_NE(sim.output.find(f), std::string::npos) << f;
  }
  EXPECT_EQ(RunCli("").status, 2);
  EXPECT_EQ(RunCli("frobnicate").status, 2);
}

TEST(Cli, BadRunExitsTwoNamingFileAndLine) {
  TempDir dir;
  ASSERT_EQ(
      RunCli("simulate --scene=indoor --duration_s=1 --seed=2 --out=" + dir.File("run")).status, 0);
  EXPECT_EQ(RunCli("info --run=" + dir.File("run")).status, 0);
  {
    std::ofstream f(dir.File("run/sonar.csv"), std::ios::app);
    f << "0.0,0.01,0.01,0.01,0.01\n";  // time going backwards
  }
  const Result r = RunCli("info --run=" + dir.File("run"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("sonar.csv:7:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("goes backwards"), std::string::npos) << r.output;
}

TEST(Cli, FailedSimulationLeavesNothingBehind) {
  TempDir dir;
  const Result r =
      RunCli("simulate --scene=" + dir.File("no-such-scene.yaml") + " --out=" + dir.File("out"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("no-such-scene.yaml"), std::string::npos);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
  EXPECT_EQ(RunCli("simulate --robot=fly --out=" + dir.File("out")).status, 2);
  EXPECT_EQ(RunCli("simulate --robot=follow --steer=hope --out=" + dir.File("out")).status, 2);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
  // A scene with a typo'd field: file, line and field, exit 2.
  testing::WriteText(dir.File("typo.yaml"), "%YAML:1.0\n---\nname: x\nsonar:\n  floor_echos: 1\n");
  const Result typo =
      RunCli("simulate --scene=" + dir.File("typo.yaml") + " --out=" + dir.File("o"));
  EXPECT_EQ(typo.status, 2) << typo.output;
  EXPECT_NE(typo.output.find("typo.yaml:5: field 'sonar.floor_echos': unknown field"),
            std::string::npos)
      << typo.output;
  std::filesystem::remove(dir.File("typo.yaml"));
  // A section that is not a mapping is named, not an OpenCV assertion.
  testing::WriteText(dir.File("scene.yaml"), "%YAML:1.0\nname: \"x\"\nperson: 7\n");
  const Result bad =
      RunCli("simulate --scene=" + dir.File("scene.yaml") + " --out=" + dir.File("o"));
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("field 'person': must be a mapping"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(dir.File("o")));
}

// A following robot steers on its own estimate by default: the front ends and the EKF run in the
// simulator's loop, and the run it writes is an ordinary run.
TEST(Cli, FollowingRobotSteersOnItsEstimate) {
  TempDir dir;
  const Result r =
      RunCli("simulate --scene=indoor-hard --robot=follow --duration_s=3 --seed=3 --out=" +
             dir.File("run"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("closed loop: the robot steered on its estimate"), std::string::npos)
      << r.output;
  EXPECT_EQ(RunCli("info --run=" + dir.File("run")).status, 0);
  const Result truth = RunCli(
      "simulate --scene=indoor-hard --robot=follow --steer=truth "
      "--duration_s=3 --seed=3 --out=" +
      dir.File("truth"));
  ASSERT_EQ(truth.status, 0) << truth.output;
  EXPECT_EQ(truth.output.find("closed loop"), std::string::npos) << truth.output;
  // The same frames are drawn until the two robots' paths part: the same scene, another path.
  EXPECT_NE(testing::ReadText(dir.File("run/truth.csv")),
            testing::ReadText(dir.File("truth/truth.csv")));
}

TEST(Cli, TrainAndEvaluateSonar) {
  TempDir dir;
  ASSERT_EQ(RunCli("simulate --sweep --sweep_step=0.5 --seed=4 --out=" + dir.File("sweep")).status,
            0);
  const Result train =
      RunCli("train-sonar --sweep_dir=" + dir.File("sweep") + " --out=" + dir.File("m.yaml"));
  ASSERT_EQ(train.status, 0) << train.output;
  ASSERT_EQ(
      RunCli("simulate --measurements_only --duration_s=20 --seed=4 --out=" + dir.File("m")).status,
      0);
  // A measurements-only run has no sonar readings to localise: a clear error.
  const Result none = RunCli("eval-sonar --run=" + dir.File("m") + " --out=" + dir.File("e"));
  EXPECT_EQ(none.status, 2);
  EXPECT_NE(none.output.find("sonar.csv"), std::string::npos) << none.output;
  ASSERT_EQ(RunCli("simulate --duration_s=10 --seed=4 --out=" + dir.File("run")).status, 0);
  const Result eval = RunCli("eval-sonar --run=" + dir.File("run") +
                             " --sonar_model=" + dir.File("m.yaml") + " --out=" + dir.File("e"));
  ASSERT_EQ(eval.status, 0) << eval.output;
  const std::string metrics = testing::ReadText(dir.File("e/metrics.json"));
  for (const char* key : {"\"gpr\"", "\"trilateration\"", "mean_abs_error_m", "rmse_m", "nees_mean",
                          "dropped_outliers", "localisations_per_s"}) {
    EXPECT_NE(metrics.find(key), std::string::npos) << key;
  }
  EXPECT_TRUE(std::filesystem::exists(dir.File("e/measurements_gpr.csv")));
  const Result bad_model =
      RunCli("eval-sonar --run=" + dir.File("run") + " --sonar_model=" + dir.File("run/truth.csv") +
             " --out=" + dir.File("e2"));
  EXPECT_EQ(bad_model.status, 2);
  EXPECT_FALSE(std::filesystem::exists(dir.File("e2")));
}

TEST(Cli, TrackWritesEveryEstimatorAndRefusesWhatItCannotDo) {
  TempDir dir;
  ASSERT_EQ(
      RunCli("simulate --measurements_only --duration_s=15 --seed=3 --out=" + dir.File("m")).status,
      0);
  const Result r = RunCli("track --run=" + dir.File("m") + " --out=" + dir.File("t"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("Table 1"), std::string::npos);
  for (const char* f :
       {"ekf.csv", "rts.csv", "batch.csv", "fixed_lag.csv", "fixed_lag_head.csv", "ekf.tum",
        "metrics.json", "positions.png", "errors.png", "measurements.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(dir.File("t/") + f)) << f;
  }
  const std::string metrics = testing::ReadText(dir.File("t/metrics.json"));
  for (const char* key : {"mean_abs_error_m", "rmse_m", "nees_mean", "crlb_ratio", "gated",
                          "late_dropped", "time_s"}) {
    EXPECT_NE(metrics.find(key), std::string::npos) << key;
  }
  // The same from the log and truth files, one sensor, one estimator.
  const Result m = RunCli("track --measurements=" + dir.File("m/measurements.csv") +
                          " --truth=" + dir.File("m/truth.csv") +
                          " --sensors=sonar --estimators=ekf --out=" + dir.File("t2"));
  ASSERT_EQ(m.status, 0) << m.output;
  EXPECT_TRUE(std::filesystem::exists(dir.File("t2/ekf.csv")));
  EXPECT_FALSE(std::filesystem::exists(dir.File("t2/batch.csv")));
  EXPECT_EQ(
      RunCli("track --run=" + dir.File("m") + " --estimators=ekf,kalman --out=" + dir.File("t3"))
          .status,
      2);
  EXPECT_EQ(
      RunCli("track --run=" + dir.File("m") + " --motion=teleport --out=" + dir.File("t3")).status,
      2);
  // A rendered run goes through the front ends: the tracker on the frames, GPR on the sonar.
  ASSERT_EQ(RunCli("simulate --duration_s=3 --seed=3 --out=" + dir.File("r")).status, 0);
  const Result cam = RunCli("track --run=" + dir.File("r") + " --out=" + dir.File("t3"));
  EXPECT_EQ(cam.status, 0) << cam.output;
  EXPECT_NE(testing::ReadText(dir.File("t3/metrics.json")).find("vision_front_end"),
            std::string::npos);
  EXPECT_NE(testing::ReadText(dir.File("t3/measurements.csv")).find("camera"), std::string::npos);
  {  // the front end per frame: a row for every frame of the run
    const std::string tracker = testing::ReadText(dir.File("t3/tracker.csv"));
    EXPECT_EQ(tracker.rfind("t,u,v,w,h,pce,s2d,sigma2d,sk,lost,redetected\n", 0), 0u);
    const std::string frames = testing::ReadText(dir.File("r/frames.csv"));
    EXPECT_EQ(std::count(tracker.begin(), tracker.end(), '\n'),
              std::count(frames.begin(), frames.end(), '\n'));
  }
  EXPECT_EQ(
      RunCli("track --run=" + dir.File("r") + " --sensors=sonar --out=" + dir.File("t4")).status,
      0);
}

// A measurement log tracked by ekf and fixed_lag alone streams: the same trajectories byte for
// byte and the same metrics as holding it in memory (the Cramer-Rao ratio from the bound's
// lookahead, here over two chunks), progress on the terminal, and a bad row near the end of
// the log still exit 2 with its line and nothing written.
TEST(Cli, TrackStreamsALogAsItWouldHoldItInMemory) {
  TempDir dir;
  ASSERT_EQ(RunCli("simulate --measurements_only --duration_s=100 --seed=6 --out=" + dir.File("m"))
                .status,
            0);
  const std::string args = "track --run=" + dir.File("m") + " --estimators=ekf,fixed_lag";
  const Result streamed = RunCli(args + " --out=" + dir.File("s"));
  ASSERT_EQ(streamed.status, 0) << streamed.output;
  EXPECT_NE(streamed.output.find("track: 100% of the log"), std::string::npos);
  const Result held = RunCli(args + " --stream=false --out=" + dir.File("h"));
  ASSERT_EQ(held.status, 0) << held.output;
  for (const char* f : {"ekf.csv", "ekf.tum", "fixed_lag.csv", "fixed_lag_head.csv",
                        "fixed_lag.tum", "measurements.csv"}) {
    EXPECT_EQ(testing::ReadText(dir.File("s/") + f), testing::ReadText(dir.File("h/") + f)) << f;
  }
  EXPECT_TRUE(std::filesystem::exists(dir.File("s/positions.png")));
  const std::string js = testing::ReadText(dir.File("s/metrics.json"));
  const std::string jh = testing::ReadText(dir.File("h/metrics.json"));
  EXPECT_NE(js.find("\"memory\": \"streamed\""), std::string::npos);
  EXPECT_NE(jh.find("\"memory\": \"in memory\""), std::string::npos);
  EXPECT_NE(js.find("\"fixed_lag_steps\""), std::string::npos);
  const std::string es = js.substr(js.find("\"estimators\""));
  const std::string eh = jh.substr(jh.find("\"estimators\""));
  for (const char* est : {"ekf", "fixed_lag", "fixed_lag_head"}) {
    for (const char* key : {"x", "nees_mean", "evaluated", "fused", "gated"}) {
      const double a = JsonNumberAfter(es, est, key), b = JsonNumberAfter(eh, est, key);
      EXPECT_TRUE(std::isfinite(a)) << est << " " << key;
      EXPECT_DOUBLE_EQ(a, b) << est << " " << key;
    }
    const std::string ss = es.substr(es.find(std::string("\"") + est + "\""));
    const std::string sh = eh.substr(eh.find(std::string("\"") + est + "\""));
    const double a = JsonNumberAfter(ss, "crlb_ratio", "x");
    const double b = JsonNumberAfter(sh, "crlb_ratio", "x");
    EXPECT_NEAR(a, b, 1e-6 * b) << est;
    // The truth's clock: the streamed track reads truth.csv beside its estimates.
    for (const char* axis : {"x", "y", "z"}) {
      const double c = JsonNumberAfter(ss, "truth_clock_mean_abs_error_m", axis);
      EXPECT_TRUE(std::isfinite(c)) << est << " " << axis;
      EXPECT_DOUBLE_EQ(c, JsonNumberAfter(sh, "truth_clock_mean_abs_error_m", axis)) << est;
    }
    EXPECT_EQ(JsonNumberAfter(ss, "truth_clock_samples", "truth_clock_samples"),
              JsonNumberAfter(sh, "truth_clock_samples", "truth_clock_samples"));
    EXPECT_GT(JsonNumberAfter(ss, "truth_clock_samples", "truth_clock_samples"), 0) << est;
  }
  // A bad row at the end: found when the stream gets there; nothing left behind.
  std::string log = testing::ReadText(dir.File("m/measurements.csv"));
  const int lines = static_cast<int>(std::count(log.begin(), log.end(), '\n'));
  testing::WriteText(dir.File("m/measurements.csv"), log + "1e3,5,camera,1,2,-9,0,9\n");
  const Result bad = RunCli(args + " --out=" + dir.File("b"));
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("measurements.csv:" + std::to_string(lines + 1)), std::string::npos)
      << bad.output;
  EXPECT_FALSE(std::filesystem::exists(dir.File("b")));
}

// The same bytes whatever SIMD code the CPU offers OpenCV and libjpeg-turbo: a following run
// (frames rendered and encoded, the tracker and the steering filter in the loop) and its track,
// once with OpenCV's dispatch to AVX, AVX2 and FMA turned off and libjpeg-turbo kept to its C
// code. On a CPU without them both runs take the same code and the test shows nothing; on one
// with them (the development machine) it failed before camsonar kept OpenCV to its baseline code.
TEST(Cli, OutputsDoNotDependOnTheSimdCodeOpenCvDispatchesTo) {
  TempDir dir;
  const std::string sim = " simulate --scene=outdoor-hard --seed=3 --duration_s=2 --robot=follow ";
  const std::string no_simd = "OPENCV_CPU_DISABLE=AVX,AVX2,FMA3,AVX512_SKX JSIMD_FORCENONE=1 ";
  ASSERT_EQ(RunCli(sim + "--out=" + dir.File("a")).status, 0);
  ASSERT_EQ(testing::RunShell(no_simd + CAMSONAR_BINARY + sim + "--out=" + dir.File("b")).status,
            0);
  for (const char* f : {"frames.avi", "truth.csv", "sonar.csv", "frames.csv"})
    EXPECT_TRUE(testing::ReadText(dir.File("a/") + f) == testing::ReadText(dir.File("b/") + f))
        << f;
  const std::string track = " track --run=" + dir.File("a") + " --estimators=ekf --out=";
  ASSERT_EQ(RunCli(track + dir.File("ta")).status, 0);
  ASSERT_EQ(testing::RunShell(no_simd + CAMSONAR_BINARY + track + dir.File("tb")).status, 0);
  for (const char* f : {"ekf.csv", "measurements.csv", "tracker.csv"})
    EXPECT_TRUE(testing::ReadText(dir.File("ta/") + f) == testing::ReadText(dir.File("tb/") + f))
        << f;
}

// Flags: another command's, an unknown one and a bad value are exit 2 with a message (gflags
// alone exits 1); --config sets every component, flags given override it, a bad or unknown field
// names the file and field, and the effective options land in metrics.json.
// No --out may lose data: not the input run itself, not a folder holding it, not a file or a
// folder camsonar did not write. Each is refused before any work, with exit 2 and the path;
// an earlier output of ours is replaced.
TEST(Cli, OutputNeverReplacesInputsOrForeignFiles) {
  TempDir dir;
  ASSERT_EQ(
      RunCli("simulate --measurements_only --duration_s=3 --seed=3 --out=" + dir.File("m")).status,
      0);
  EXPECT_TRUE(std::filesystem::exists(dir.File("m/.camsonar-output")));
  const std::string log = " --measurements=" + dir.File("m/measurements.csv");
  auto refused = [&](const std::string& args, const std::string& says) {
    const Result r = RunCli(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(says), std::string::npos) << args << "\n" << r.output;
  };
  refused("track --estimators=ekf" + log + " --out=" + dir.File("m"), "is (or holds) the input");
  refused("track --estimators=ekf" + log + " --out=" + dir.path(), "is (or holds) the input");
  refused("track --estimators=ekf" + log + " --out=" + dir.File("m") + "/../m/",
          "is (or holds) the input");
  EXPECT_TRUE(std::filesystem::exists(dir.File("m/measurements.csv")));
  EXPECT_TRUE(std::filesystem::exists(dir.File("m/run.yaml")));
  // A file, and a folder of the user's, are not ours to replace.
  testing::WriteText(dir.File("notes.txt"), "mine\n");
  refused("track --estimators=ekf" + log + " --out=" + dir.File("notes.txt"),
          "not an earlier output");
  EXPECT_EQ(testing::ReadText(dir.File("notes.txt")), "mine\n");
  std::filesystem::create_directories(dir.File("theirs"));
  testing::WriteText(dir.File("theirs/keep.txt"), "keep\n");
  refused("track --estimators=ekf" + log + " --out=" + dir.File("theirs"), "not an earlier output");
  EXPECT_TRUE(std::filesystem::exists(dir.File("theirs/keep.txt")));
  refused("simulate --duration_s=1 --out=" + dir.File("theirs"), "not an earlier output");
  // Single-file outputs: a foreign file is kept.
  ASSERT_EQ(RunCli("simulate --duration_s=1 --seed=2 --out=" + dir.File("r")).status, 0);
  refused("contact-sheet --run=" + dir.File("r") + " --out=" + dir.File("notes.txt"),
          "not a file camsonar wrote");
  EXPECT_EQ(testing::ReadText(dir.File("notes.txt")), "mine\n");
  refused("contact-sheet --run=" + dir.File("r") + " --out=" + dir.File("r/run.yaml"),
          "not a file camsonar wrote");
  // Ours is replaced, twice over.
  for (int k = 0; k < 2; ++k) {
    const Result r = RunCli("track --estimators=ekf" + log + " --out=" + dir.File("t"));
    EXPECT_EQ(r.status, 0) << r.output;
  }
  EXPECT_TRUE(std::filesystem::exists(dir.File("t/metrics.json")));
  // info decodes every frame: a recording cut short (the header still promising every frame)
  // fails there, naming the video.
  EXPECT_EQ(RunCli("info --run=" + dir.File("r")).status, 0);
  const std::string video = dir.File("r/frames.avi");
  ASSERT_TRUE(std::filesystem::exists(video));
  std::filesystem::resize_file(video, std::filesystem::file_size(video) / 2);
  const Result corrupt = RunCli("info --run=" + dir.File("r"));
  EXPECT_EQ(corrupt.status, 2) << corrupt.output;
  EXPECT_NE(corrupt.output.find("frames.avi"), std::string::npos) << corrupt.output;
  // A symbolic-link loop is bad input, not a crash.
  std::filesystem::create_symlink(dir.File("loop"), dir.File("loop"));
  const Result loop = RunCli("info --run=" + dir.File("loop"));
  EXPECT_EQ(loop.status, 2) << loop.output;
}

TEST(Cli, FlagsAndConfigFile) {
  TempDir dir;
  ASSERT_EQ(
      RunCli("simulate --measurements_only --duration_s=5 --seed=3 --out=" + dir.File("m")).status,
      0);
  Result r = RunCli("track --run=" + dir.File("m") + " --sweep_step=2 --out=" + dir.File("t"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--sweep_step is not a flag of this command"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("simulate"), std::string::npos) << r.output;
  r = RunCli("track --run=" + dir.File("m") + " --frobnicate --out=" + dir.File("t"));
  EXPECT_EQ(r.status, 2);
  r = RunCli("track --run=" + dir.File("m") + " --lag_s=abc --out=" + dir.File("t"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("'abc' is not a valid value"), std::string::npos) << r.output;
  EXPECT_EQ(RunCli("simulate --seed=-4 --out=" + dir.File("s")).status, 2);
  r = RunCli("track --run=" + dir.File("m") + " --vertical_q_ratio=-1 --out=" + dir.File("t"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("--vertical_q_ratio must be"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.File("t")));

  testing::WriteText(dir.File("c.yaml"),
                     "%YAML:1.0\nestimator:\n  motion: constant_velocity\n  gate_probability: "
                     "0.99\nfixed_lag:\n  lag_s: 0.5\nsolve:\n  loss: huber\n");
  r = RunCli("track --run=" + dir.File("m") + " --config=" + dir.File("c.yaml") +
             " --lag_s=1.5 --estimators=ekf,fixed_lag --out=" + dir.File("t"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("effective options"), std::string::npos);
  const std::string metrics = testing::ReadText(dir.File("t/metrics.json"));
  EXPECT_NE(metrics.find("\"motion\": \"constant_velocity\""), std::string::npos) << metrics;
  EXPECT_EQ(JsonNumberAfter(metrics, "options", "gate_probability"), 0.99) << metrics;
  EXPECT_EQ(JsonNumberAfter(metrics, "fixed_lag", "lag_s"), 1.5) << metrics;  // the flag wins
  EXPECT_EQ(JsonNumberAfter(metrics, "estimator", "q"), 1) << metrics;        // CV's default q
  EXPECT_EQ(JsonNumberAfter(metrics, "options", "history_s"), 2) << metrics;
  EXPECT_NE(metrics.find("\"loss\": \"huber\""), std::string::npos) << metrics;
  EXPECT_EQ(JsonNumberAfter(metrics, "options", "vertical_q_ratio"), 1) << metrics;
  // The simulated run gives its floor: the pod is held between it and the wearer's head.
  EXPECT_NEAR(JsonNumberAfter(metrics, "front_end", "height_min_z"), -0.85, 1e-9) << metrics;
  EXPECT_NEAR(JsonNumberAfter(metrics, "front_end", "height_max_z"), -0.85 + 1.75, 1e-9) << metrics;
  // The steering filter follows the estimator section.
  const size_t steering = metrics.find("\"steering\"");
  ASSERT_NE(steering, std::string::npos);
  EXPECT_NE(metrics.find("constant_velocity", steering), std::string::npos);

  for (const std::string& bad :
       {std::string("estimator:\n  gate_probabilty: 0.9\n"), std::string("solve:\n  loss: l1\n"),
        std::string("tracker:\n  cell: 2.5\n"), std::string("trackr:\n  cell: 4\n"),
        std::string("steering:\n  history_s: 3\n")}) {
    testing::WriteText(dir.File("bad.yaml"), "%YAML:1.0\n" + bad);
    r = RunCli("track --run=" + dir.File("m") + " --config=" + dir.File("bad.yaml") +
               " --out=" + dir.File("t5"));
    EXPECT_EQ(r.status, 2) << bad << r.output;
    EXPECT_NE(r.output.find("bad.yaml"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("field '"), std::string::npos) << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir.File("t5")));
  }
}

// Median over the frames from 3 s on where the person is in full view and the box on them: the
// tracked box's centre below the true one, in the true box's heights.
double MedianBoxOffset(const std::string& tracker_csv, const std::vector<TruthSample>& truth) {
  std::ifstream f(tracker_csv);
  std::string line;
  std::getline(f, line);
  std::vector<double> offsets;
  size_t k = 0;
  while (std::getline(f, line)) {
    double t, u, v, w, h, pce, s2d, sigma2d, sk;
    int lost;
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%d", &t, &u, &v, &w, &h,
                    &pce, &s2d, &sigma2d, &sk, &lost) != 10)
      continue;
    while (k < truth.size() && truth[k].t < t - 1e-4) ++k;
    if (k == truth.size()) break;
    const PixelBox& b = truth[k].box;
    if (t < 3 || lost || !(truth[k].visible >= 0.9) || !(std::abs(u - b.u) < 0.5 * b.w)) continue;
    offsets.push_back((v - b.v) / b.h);
  }
  if (offsets.size() < 50) return std::nan("");
  std::nth_element(offsets.begin(), offsets.begin() + offsets.size() / 2, offsets.end());
  return offsets[offsets.size() / 2];
}

// A start position 15 cm too high sets the first box, and with it the tracker's template, a
// twelfth of the person's height above them, and the template keeps it. Registered against a
// standing wearer's box (the floor and the sonar's range known), the boxes come back onto them.
TEST(Cli, StandingRegistrationTakesTheFirstBoxsOffsetOff) {
  TempDir dir;
  ASSERT_EQ(RunCli("simulate --scene=indoor --duration_s=8 --seed=3 --out=" + dir.File("r")).status,
            0);
  RunConfig c = ReadRunConfig(dir.File("r/run.yaml"));
  c.initial_position.z() += 0.15;
  WriteRunConfig(c, dir.File("r/run.yaml"));
  const auto truth = ReadTruthCsv(dir.File("r/truth.csv"));
  const std::string track = "track --run=" + dir.File("r") + " --estimators=ekf --out=";
  const Result off = RunCli(track + dir.File("off") + " --standing_registration_s=0");
  ASSERT_EQ(off.status, 0) << off.output;
  const Result on = RunCli(track + dir.File("on"));  // on by default
  ASSERT_EQ(on.status, 0) << on.output;
  const double before = MedianBoxOffset(dir.File("off/tracker.csv"), truth),
               after = MedianBoxOffset(dir.File("on/tracker.csv"), truth);
  EXPECT_LT(before, -0.05);
  EXPECT_LT(std::abs(after), 0.02);
  EXPECT_NE(testing::ReadText(dir.File("on/metrics.json")).find("\"standing_registration_s\": 30"),
            std::string::npos);
  EXPECT_EQ(RunCli(track + dir.File("bad") + " --standing_registration_s=-1").status, 2);
  EXPECT_FALSE(std::filesystem::exists(dir.File("bad")));
}

TEST(Cli, EvalTrackerOnARunAndOnAPlainVideo) {
  TempDir dir;
  ASSERT_EQ(RunCli("simulate --duration_s=4 --seed=2 --out=" + dir.File("r")).status, 0);
  const Result e = RunCli("eval-tracker --sequence=" + dir.File("r") + " --out=" + dir.File("e"));
  ASSERT_EQ(e.status, 0) << e.output;
  const std::string metrics = testing::ReadText(dir.File("e/metrics.json"));
  for (const char* key : {"camsonar", "opencv_kcf", "opencv_csrt", "opencv_mosse", "precision_20px",
                          "success_auc", "fps", "lost_frames", "reacquire_s", "pce"}) {
    EXPECT_NE(metrics.find(key), std::string::npos) << key;
  }
  EXPECT_TRUE(std::filesystem::exists(dir.File("e/pce_histogram.png")));
  // With the estimator's prior (the front ends as track runs them), and a bad --prior.
  const Result pe = RunCli("eval-tracker --sequence=" + dir.File("r") +
                           " --prior=estimator --peers=false --out=" + dir.File("pe"));
  ASSERT_EQ(pe.status, 0) << pe.output;
  const std::string pm = testing::ReadText(dir.File("pe/metrics.json"));
  EXPECT_NE(pm.find("\"prior\": \"estimator\""), std::string::npos) << pm;
  EXPECT_EQ(pm.find("opencv_kcf"), std::string::npos);
  EXPECT_EQ(RunCli("eval-tracker --sequence=" + dir.File("r") +
                   " --prior=oracle --out=" + dir.File("pe2"))
                .status,
            2);
  EXPECT_FALSE(std::filesystem::exists(dir.File("pe2")));
  const Result v = RunCli("eval-tracker --video=" + dir.File("r/frames.avi") +
                          " --init=250,100,70,230 --out=" + dir.File("v"));
  ASSERT_EQ(v.status, 0) << v.output;
  EXPECT_TRUE(std::filesystem::exists(dir.File("v/overlay.avi")));
  EXPECT_EQ(RunCli("eval-tracker --video=" + dir.File("r/frames.avi") +
                   " --init=250,100 --out=" + dir.File("v2"))
                .status,
            2);
  EXPECT_EQ(RunCli("eval-tracker --video=" + dir.File("r/frames.avi") +
                   " --init=900,100,70,230 --out=" + dir.File("v2"))
                .status,
            2);
  EXPECT_FALSE(std::filesystem::exists(dir.File("v2")));
}

// A small OTB-format sequence: a coloured figure gliding over a textured background;
// groundtruth_rect.txt with commas on some lines and tabs or spaces on others.
void WriteOtbSequence(const std::string& dir, int frames) {
  std::filesystem::create_directories(dir + "/img");
  cv::Mat background(240, 320, CV_8UC3);
  cv::RNG rng(5);
  rng.fill(background, cv::RNG::UNIFORM, 60, 140);
  cv::GaussianBlur(background, background, cv::Size(5, 5), 1.5);
  std::ofstream gt(dir + "/groundtruth_rect.txt");
  for (int k = 0; k < frames; ++k) {
    cv::Mat f = background.clone();
    const int x = 100 + 2 * k, y = 70 + k / 2, w = 36, h = 80;
    // A figure: head, shirt, two legs, a bag on one side.
    cv::circle(f, {x + w / 2, y + 9}, 8, cv::Scalar(120, 160, 220), cv::FILLED);
    cv::rectangle(f, cv::Rect(x + 2, y + 18, w - 4, 30), cv::Scalar(30, 40, 200), cv::FILLED);
    cv::rectangle(f, cv::Rect(x + 5, y + 48, 11, 32), cv::Scalar(90, 30, 20), cv::FILLED);
    cv::rectangle(f, cv::Rect(x + 20, y + 48, 11, 32), cv::Scalar(90, 30, 20), cv::FILLED);
    cv::rectangle(f, cv::Rect(x + 24, y + 30, 12, 14), cv::Scalar(40, 200, 230), cv::FILLED);
    char name[64];
    std::snprintf(name, sizeof name, "/img/%04d.jpg", k + 1);
    cv::imwrite(dir + name, f, {cv::IMWRITE_JPEG_QUALITY, 95});
    if (k % 3 == 0) {
      gt << x << "," << y << "," << w << "," << h << "\n";
    } else if (k % 3 == 1) {
      gt << x << "\t" << y << "\t" << w << "\t" << h << "\r\n";
    } else {
      gt << x << " " << y << "  " << w << " " << h << "\n";
    }
  }
  gt << "\n";  // a trailing blank line, as some sequences have
}

TEST(Cli, EvalTrackerReadsOtbSequences) {
  TempDir dir;
  WriteOtbSequence(dir.File("otb"), 40);
  const Result e = RunCli("eval-tracker --sequence=" + dir.File("otb") + " --out=" + dir.File("e"));
  ASSERT_EQ(e.status, 0) << e.output;
  const std::string metrics = testing::ReadText(dir.File("e/metrics.json"));
  EXPECT_EQ(JsonNumberAfter(metrics, "sequence", "frames"), 40) << metrics;
  EXPECT_GE(JsonNumberAfter(metrics, "camsonar", "precision_20px"), 0.95) << metrics;
  EXPECT_GE(JsonNumberAfter(metrics, "camsonar", "success_auc"), 0.6) << metrics;
  EXPECT_EQ(JsonNumberAfter(metrics, "camsonar", "lost_frames"), 0) << metrics;
  EXPECT_GE(JsonNumberAfter(metrics, "opencv_csrt", "precision_20px"), 0.9) << metrics;

  // A frame without the target (four NaN) is left out of precision, not an error.
  {
    std::string gt = testing::ReadText(dir.File("otb/groundtruth_rect.txt"));
    gt.replace(0, gt.find('\n'), "NaN,NaN,NaN,NaN");
    testing::WriteText(dir.File("otb/groundtruth_rect.txt"), gt);
    const Result r =
        RunCli("eval-tracker --sequence=" + dir.File("otb") + " --out=" + dir.File("e2"));
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(JsonNumberAfter(testing::ReadText(dir.File("e2/metrics.json")), "sequence", "frames"),
              39);
  }

  // Every class of bad input: exit 2, the file (and line) named, nothing written.
  struct Bad {
    int line;             // 1-based line to replace (0: none)
    std::string text;     // its new text
    std::string message;  // expected in the output
  };
  const std::vector<Bad> bad = {
      {3, "120,71,36", "groundtruth_rect.txt:3:"},
      {4, "120,71,36,80,5", "groundtruth_rect.txt:4:"},
      {5, "108,7l,36,80", "groundtruth_rect.txt:5:"},
      {6, "110,73,0,80", "groundtruth_rect.txt:6:"},
      {7, "NaN,73,36,80", "groundtruth_rect.txt:7:"},
      {2, "", "groundtruth_rect.txt:2:"},
  };
  const std::string good = testing::ReadText(dir.File("otb/groundtruth_rect.txt"));
  for (const Bad& b : bad) {
    std::istringstream in(good);
    std::string out, line;
    for (int n = 1; std::getline(in, line); ++n) out += (n == b.line ? b.text : line) + "\n";
    testing::WriteText(dir.File("otb/groundtruth_rect.txt"), out);
    const Result r =
        RunCli("eval-tracker --sequence=" + dir.File("otb") + " --out=" + dir.File("bad"));
    EXPECT_EQ(r.status, 2) << b.text << "\n" << r.output;
    EXPECT_NE(r.output.find(b.message), std::string::npos) << b.text << "\n" << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir.File("bad")));
  }
  testing::WriteText(dir.File("otb/groundtruth_rect.txt"), "");
  EXPECT_EQ(
      RunCli("eval-tracker --sequence=" + dir.File("otb") + " --out=" + dir.File("bad")).status, 2);
  testing::WriteText(dir.File("otb/groundtruth_rect.txt"), good);
  // A missing image, and one that is not an image.
  std::filesystem::rename(dir.File("otb/img/0017.jpg"), dir.File("otb/0017.jpg"));
  Result r = RunCli("eval-tracker --sequence=" + dir.File("otb") + " --out=" + dir.File("bad"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("img/0017.jpg"), std::string::npos) << r.output;
  testing::WriteText(dir.File("otb/img/0017.jpg"), "not a jpeg");
  r = RunCli("eval-tracker --sequence=" + dir.File("otb") + " --out=" + dir.File("bad"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("img/0017.jpg"), std::string::npos) << r.output;
  // One of another size.
  cv::imwrite(dir.File("otb/img/0017.jpg"), cv::Mat(100, 100, CV_8UC3, cv::Scalar(9, 9, 9)));
  r = RunCli("eval-tracker --sequence=" + dir.File("otb") + " --out=" + dir.File("bad"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("100x100"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.File("bad")));
}

// Real footage: the first 21 frames of PETS 2009 S2L1 view 1 as Debian's opencv-doc ships it
// (or $CAMSONAR_VTEST), cut at test time into an OTB sequence, with three boxes of one walker
// annotated by hand for this test (frames 1, 11, 21; the frames between carry no box). Our
// tracker, started from the first box without a prior, must still be on the walker 1 and 2 s
// later. Skipped with a message where the video is not installed.
TEST(Cli, RealFootageRegression) {
  const std::string video = testing::VtestVideo();
  if (!std::filesystem::exists(video)) GTEST_SKIP() << testing::NoVtestMessage(video);
  TempDir dir;
  std::filesystem::create_directories(dir.File("otb/img"));
  cv::VideoCapture cap(video);
  ASSERT_TRUE(cap.isOpened());
  cv::Mat f;
  for (int k = 1; k <= 21; ++k) {
    ASSERT_TRUE(cap.read(f));
    char name[32];
    std::snprintf(name, sizeof name, "otb/img/%04d.jpg", k);
    cv::imwrite(dir.File(name), f);
  }
  std::string gt;
  for (int k = 1; k <= 21; ++k) {
    gt += k == 1    ? "640,241,44,80\n"  // x, y 1-based, as OTB writes them
          : k == 11 ? "550,239,35,85\n"
          : k == 21 ? "439,234,42,87\n"
                    : "NaN,NaN,NaN,NaN\n";
  }
  testing::WriteText(dir.File("otb/groundtruth_rect.txt"), gt);
  const Result r = RunCli("eval-tracker --sequence=" + dir.File("otb") + " --out=" + dir.File("e"));
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string metrics = testing::ReadText(dir.File("e/metrics.json"));
  EXPECT_EQ(JsonNumberAfter(metrics, "camsonar", "precision_20px"), 1.0) << metrics;
  EXPECT_GE(JsonNumberAfter(metrics, "camsonar", "success_auc"), 0.5) << metrics;
  EXPECT_EQ(JsonNumberAfter(metrics, "camsonar", "lost_flag_on_clear"), 0.0) << metrics;
}

}  // namespace
}  // namespace camsonar
