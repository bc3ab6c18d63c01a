// The CLI as a user meets it: help, exit status and messages on bad input, no partial output.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "tests/test_util.h"

namespace camsonar {
namespace {

using testing::TempDir;

struct Result {
  int status;
  std::string output;
};

Result RunCli(const std::string& args) {
  const std::string cmd = std::string(CAMSONAR_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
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
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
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
  EXPECT_EQ(
      RunCli("track --run=" + dir.File("r") + " --sensors=sonar --out=" + dir.File("t4")).status,
      0);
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

}  // namespace
}  // namespace camsonar
