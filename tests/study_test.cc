// camsonar study: the spec reader against bad input, the tables from hand-written cell outputs,
// a small study end to end (resume, a failing cell), and the plan run through GNU parallel and
// the Slurm array script giving the same tables as the in-process run.
#include "eval/study.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "io/input_error.h"
#include "io/run.h"
#include "tests/test_util.h"

namespace camsonar {
namespace {

namespace fs = std::filesystem;
using testing::ReadText;
using testing::RunShell;
using testing::TempDir;
using testing::WriteText;

std::string Cli(const std::string& args) { return std::string(CAMSONAR_BINARY) + " " + args; }

TEST(StudySpec, ReadsTheShippedTable1Spec) {
  const StudySpec s = LoadStudySpec(std::string(CAMSONAR_DATA_DIR) + "/studies/table1.yaml");
  EXPECT_EQ(s.scenes, (std::vector<std::string>{"indoor", "outdoor"}));
  EXPECT_EQ(s.seeds.size(), 10u);
  EXPECT_EQ(s.sensor_sets, (std::vector<std::string>{"camera,sonar", "camera", "sonar"}));
  const std::vector<StudyCell> cells = StudyCells(s);
  ASSERT_EQ(cells.size(), 60u);
  EXPECT_EQ(cells[0].id, "indoor-seed01-follow-60s.camera+sonar");
  EXPECT_EQ(cells[59].id, "outdoor-seed10-follow-60s.sonar");
  const StudySpec lag = LoadStudySpec(std::string(CAMSONAR_DATA_DIR) + "/studies/lag.yaml");
  ASSERT_EQ(lag.vary.size(), 1u);
  EXPECT_EQ(lag.vary[0].values, (std::vector<std::string>{"0.25", "0.5", "1", "2", "4"}));
  EXPECT_EQ(StudyCells(lag).size(), 50u);
}

TEST(StudySpec, RejectsEveryClassOfBadInputWithFileAndLine) {
  TempDir dir;
  struct Case {
    std::string text, message;
    int line;
  };
  const std::string head = "%YAML:1.0\n";
  const std::vector<Case> cases = {
      {head + "scenes: [indoor]\nseeds: [1]\nsensor_set: [sonar]\n", "unknown field", 4},
      {head + "name: x\nrobot: follow\n", "the grid is empty", 0},
      {head + "scenes: [indoor]\nseeds: [1]\nsensor_sets: []\n", "is empty", 4},
      {head + "scenes: []\nseeds: [1]\nsensor_sets: [sonar]\n", "is empty", 2},
      {head + "scenes: [indoor]\nseeds: [1]\nsensor_sets: [sonar]\nrobot: walk\n",
       "must be static or follow", 5},
      {head + "scenes: [indoor]\nseeds: [1, 1]\nsensor_sets: [sonar]\n", "appears twice", 3},
      {head + "scenes: [indoor]\nseeds: [1.5]\nsensor_sets: [sonar]\n", "whole numbers", 3},
      {head + "scenes: [indoor]\nsensor_sets: [sonar]\n", "need seeds", 2},
      {head + "scenes: [indoor]\nseeds: [1]\nsensor_sets: [radar]\n", "a set is camera", 4},
      {head + "scenes: [nowhere]\nseeds: [1]\nsensor_sets: [sonar]\n", "neither a shipped scene",
       2},
      {head + "scenes: [indoor]\nseeds: [1]\nsensor_sets: [sonar]\nduration_s: -3\n",
       "must be in [1, 86400]", 5},
      {head + "scenes: [indoor]\nseeds: [1]\nsensor_sets: [sonar]\nestimators: \"ekf,ukf\"\n",
       "need distinct", 5},
      {head + "scenes: [indoor]\nseeds: [1]\nsensor_sets: [sonar]\nvary:\n  lag: [1]\n",
       "unknown option", 6},
      {head + "scenes: [indoor]\nseeds: [1]\nsensor_sets: [sonar]\nvary:\n  lag_s: [1, -2]\n",
       "not a number in", 6},
      {head + "scenes: [indoor]\nseeds: [1]\nsensor_sets: [sonar]\nvary:\n  motion: [jump]\n",
       "not allowed", 6},
      {head +
           "scenes: [indoor]\nseeds: [1]\nsensor_sets: [sonar]\nvary:\n  vertical_q_ratio: [0]\n",
       "not a number in", 6},
      {head + "scenes: [indoor]\nseeds: [1]\nsensor_sets: [sonar]\nvary:\n  loss: []\n",
       "non-empty list", 6},
      {head + "runs: [no-such-run]\nsensor_sets: [sonar]\n", "not a run directory", 2},
      {head + "scenes: [indoor]\nseeds: [1]\nsensor_sets: [sonar]\nseed_count: 3\n", "not both", 5},
      // A name the file system refuses (too long: found by tests/fuzz) is bad input too.
      {head + "scenes: [" + std::string(300, 'x') + "]\nseeds: [1]\nsensor_sets: [sonar]\n",
       "neither a shipped scene", 2},
      {"scenes: [indoor\n", "", 0},  // not YAML
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string path = dir.File("spec" + std::to_string(i) + ".yaml");
    WriteText(path, cases[i].text);
    try {
      LoadStudySpec(path);
      ADD_FAILURE() << "case " << i << " accepted:\n" << cases[i].text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(cases[i].message), std::string::npos)
          << "case " << i << ": " << e.what();
      if (!cases[i].message.empty()) {
        EXPECT_EQ(e.line(), cases[i].line) << "case " << i << ": " << e.what();
      }
      EXPECT_EQ(e.file(), path);
    }
  }
  // Through the CLI: exit 2, the file and line in the message, nothing written.
  const testing::ShellResult r =
      RunShell(Cli("study --spec=" + dir.File("spec0.yaml") + " --out=" + dir.File("out")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("spec0.yaml:4: field 'sensor_set': unknown field"), std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir.File("out")));
  const testing::ShellResult flags = RunShell(Cli("study --spec=x.yaml --out=o --jobs=zero"));
  EXPECT_EQ(flags.status, 2) << flags.output;
}

// Cell outputs written by hand: the tables' means, deviations and paired tests checked against
// figures worked out here.
TEST(StudyAggregate, TablesFromHandWrittenCellOutputs) {
  TempDir dir;
  WriteText(dir.File("spec.yaml"),
            "%YAML:1.0\nname: hand\nscenes: [outdoor]\nseeds: [1, 2, 3]\nsensor_sets: "
            "[\"camera,sonar\"]\nestimators: \"ekf,batch\"\n");
  const StudySpec spec = LoadStudySpec(dir.File("spec.yaml"));
  const std::vector<StudyCell> cells = StudyCells(spec);
  ASSERT_EQ(cells.size(), 3u);
  // EKF x errors 0.1, 0.2, 0.3 (mean 0.2, sd 0.1); batch 0.05 below on every seed but the last,
  // where it is 0.1 above: differences -0.05, -0.05, +0.1 (mean 0), 2 better : 1 worse.
  const double ekf[3] = {0.1, 0.2, 0.3}, batch[3] = {0.05, 0.15, 0.4};
  const std::string header =
      "estimator,evaluated,mae_x,mae_y,mae_z,rmse_x,rmse_y,rmse_z,nees,crlb_ratio_x,crlb_ratio_y,"
      "crlb_ratio_z,time_s,clock_samples,clock_mae_x,clock_mae_y,clock_mae_z\n";
  for (size_t i = 0; i < 2; ++i) {  // the third cell is left missing first
    fs::create_directories(CellOutDir(cells[i], dir.path()));
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "%sekf,100,%.2f,0.05,0.07,0.2,0.1,0.1,3,1,1,1,0.01,900,0.5,0.6,0.7\n"
                  "batch,100,%.2f,0.04,0.06,0.2,0.1,0.1,3,1,1,1,0.02,900,0.4,0.6,0.7\n",
                  header.c_str(), ekf[i], batch[i]);
    WriteText(CellOutDir(cells[i], dir.path()) + "/errors.csv", buf);
  }
  StudyAggregate a = AggregateStudy(spec, dir.path());
  EXPECT_EQ(a.complete, 2);
  ASSERT_EQ(a.missing.size(), 1u);
  EXPECT_EQ(a.missing[0], cells[2].id);
  EXPECT_NE(
      ReadText(dir.File("table1.md")).find("Missing cells (not in the figures): " + cells[2].id),
      std::string::npos);
  {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "%sekf,100,0.30,0.05,0.07,0.2,0.1,0.1,3,1,1,1,0.01,900,0.8,0.6,0.7\n"
                  "batch,100,0.40,0.04,0.06,0.2,0.1,0.1,3,1,1,1,0.02,900,0.4,0.6,0.7\n",
                  header.c_str());
    fs::create_directories(CellOutDir(cells[2], dir.path()));
    WriteText(CellOutDir(cells[2], dir.path()) + "/errors.csv", buf);
  }
  EXPECT_TRUE(CellComplete(spec, cells[2], dir.path()));
  a = AggregateStudy(spec, dir.path());
  EXPECT_EQ(a.complete, 3);
  const std::string table = ReadText(dir.File("table1.md"));
  EXPECT_NE(table.find("## ekf\n\n| axis | SO(C+U) |"), std::string::npos) << table;
  EXPECT_NE(table.find("| x (m) | 0.200 ± 0.100 (0.075) |"), std::string::npos) << table;
  EXPECT_NE(table.find("| y (m) | 0.050 ± 0.000 (0.038) |"), std::string::npos) << table;
  // batch x: mean 0.2, sd sqrt(((0.15)^2 + (0.05)^2 + (0.2)^2) / 2) = 0.1803
  EXPECT_NE(table.find("| x (m) | 0.200 ± 0.180 (0.075) |"), std::string::npos) << table;
  EXPECT_NE(table.find("above the paper's fused error on x y"), std::string::npos) << table;
  // The truth's clock: EKF x 0.5, 0.5, 0.8 (mean 0.6, sd 0.173).
  EXPECT_NE(table.find("| x, truth's clock (m) | 0.600 ± 0.173 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| y, truth's clock (m) | 0.600 ± 0.000 |"), std::string::npos) << table;
  const std::string cmp = ReadText(dir.File("ekf_vs_smoothers.md"));
  // The sign test: 2 better, 1 worse, two-sided p = 2 * (1 + 3) / 8 = 1.
  EXPECT_NE(cmp.find("| batch | x | 0.2000 | 0.2000 | +0.0000 |"), std::string::npos) << cmp;
  EXPECT_NE(cmp.find("| 2 : 1 | 1 |"), std::string::npos) << cmp;
  // y: better on all 3 seeds by 0.01: interval [-0.01, -0.01], p = 2 / 8 = 0.25.
  EXPECT_NE(
      cmp.find("| batch | y | 0.0500 | 0.0400 | -0.0100 | [-0.0100, -0.0100] | 3 : 0 | 0.25 |"),
      std::string::npos)
      << cmp;
  const std::string json = ReadText(dir.File("study.json"));
  EXPECT_NE(json.find("\"" + cells[1].id + "\""), std::string::npos);
  EXPECT_NE(json.find("\"x\": 0.15"), std::string::npos) << json;
  EXPECT_TRUE(fs::exists(dir.File("boxplots.png")));
}

// The paper's pattern on both scorings, runs paired by seed: as emitted fused loses x to
// sonar-only, though at sonar-only's own instants (read from the trajectories and the truth) it
// is lower; on the truth's clock sonar-only is lower on x in the mean (0.25 against 0.3) and in
// one of the two runs.
TEST(StudyAggregate, PatternOnBothScoringsFromHandWrittenCellOutputs) {
  TempDir dir;
  WriteText(dir.File("spec.yaml"),
            "%YAML:1.0\nname: hand\nscenes: [indoor]\nseeds: [1, 2]\nsensor_sets: "
            "[\"camera,sonar\", camera, sonar]\nestimators: ekf\n");
  const StudySpec spec = LoadStudySpec(dir.File("spec.yaml"));
  const std::string header =
      "estimator,evaluated,mae_x,mae_y,mae_z,rmse_x,rmse_y,rmse_z,nees,crlb_ratio_x,crlb_ratio_y,"
      "crlb_ratio_z,time_s,clock_samples,clock_mae_x,clock_mae_y,clock_mae_z\n";
  for (const StudyCell& c : StudyCells(spec)) {
    const bool fused = c.sensors == "camera,sonar", sonar = c.sensors == "sonar";
    const bool first = c.source.seed == 1;
    // As emitted, fused loses x to sonar-only (0.25 against 0.2).
    const double emitted = fused ? 0.1 : 0.2, emitted_x = fused ? 0.25 : sonar ? 0.2 : 0.9;
    const double clock_x = fused ? (first ? 0.2 : 0.4) : sonar ? (first ? 0.3 : 0.2) : 0.9;
    char buf[512];
    std::snprintf(
        buf, sizeof buf, "%sekf,100,%.2f,%.2f,%.2f,0.2,0.1,0.1,3,1,1,1,0.01,900,%.2f,%.2f,%.2f\n",
        header.c_str(), emitted_x, emitted, emitted, clock_x, fused ? 0.1 : 0.5, fused ? 0.1 : 0.5);
    fs::create_directories(CellOutDir(c, dir.path()));
    WriteText(CellOutDir(c, dir.path()) + "/errors.csv", buf);
    // The trajectories: the person stands at x = 2; sonar-only's one estimate (t = 1) is 0.3
    // off, fused's estimate held then 0.1 (first run) and 0.2 (second), its later one 1 m off.
    const std::string traj = "t,x,y,z,var_x,var_y,var_z\n";
    if (sonar) WriteText(CellOutDir(c, dir.path()) + "/ekf.csv", traj + "1,2.3,0,0,1,1,1\n");
    if (fused)
      WriteText(CellOutDir(c, dir.path()) + "/ekf.csv", traj + "0.5,2.5,0,0,1,1,1\n1," +
                                                            (first ? "2.1" : "1.8") +
                                                            ",0,0,1,1,1\n1.5,3,0,0,1,1,1\n");
    fs::create_directories(CellRunDir(c, dir.path()));
    std::vector<TruthSample> truth(3);
    for (int i = 0; i < 3; ++i) {
      truth[i].t = i;
      truth[i].position = Eigen::Vector3d(2, 0, 0);
    }
    truth[2].position = Eigen::Vector3d(2.6, 0, 0.3);  // after sonar-only's estimate
    WriteTruthCsv(truth, CellRunDir(c, dir.path()) + "/truth.csv");
  }
  const StudyAggregate a = AggregateStudy(spec, dir.path());
  EXPECT_EQ(a.complete, 6);
  const std::string table = ReadText(dir.File("table1.md"));
  EXPECT_NE(table.find("* indoor, ekf: as emitted, fused does **not** beat on x (sonar; at "
                       "sonar-only's own instants fused 0.150 against 0.300); on the truth's "
                       "clock, fused does **not** beat on x (sonar: 0.300 "
                       "against 0.250, fused lower in 1 of 2 runs);"),
            std::string::npos)
      << table;
  // Holding the truth's first position: x errors 0, 0, 0.6; z 0, 0, 0.3.
  EXPECT_NE(table.find("* indoor, no sensor (the truth's first position held throughout), on the "
                       "truth's clock: 0.200 / 0.000 / 0.100 m"),
            std::string::npos)
      << table;
  const std::string json = ReadText(dir.File("study.json"));
  EXPECT_NE(json.find("\"truth_clock_mean_abs_error_m\""), std::string::npos) << json;
}

std::string SmallSpec(const std::string& extra) {
  return "%YAML:1.0\nname: small\nscenes: [indoor]\nseeds: [1, 2]\nduration_s: 15\nrendered: "
         "0\nsensor_sets: [\"camera,sonar\", sonar]\nestimators: \"ekf,fixed_lag,batch\"\n" +
         extra;
}

// The spec's options file reaches the simulator too: a following robot steers on an EKF that
// should use the options the tracks use.
TEST(StudySpec, TheSpecsConfigSteersTheSimulatedRobotAsWellAsTheTracks) {
  TempDir dir;
  WriteText(dir.File("options.yaml"), "%YAML:1.0\nestimator:\n  vertical_q_ratio: 0.1\n");
  WriteText(dir.File("spec.yaml"), SmallSpec("config: options.yaml\n"));
  const StudySpec s = LoadStudySpec(dir.File("spec.yaml"));
  const std::vector<StudyCell> cells = StudyCells(s);
  ASSERT_FALSE(cells.empty());
  const std::string flag = "--config=" + dir.File("options.yaml");
  for (const std::vector<std::string>& args :
       {SimulateArgs(s, cells[0], dir.File("out")), TrackArgs(s, cells[0], dir.File("out"))})
    EXPECT_EQ(std::count(args.begin(), args.end(), flag), 1) << args[0];
  WriteText(dir.File("varied.yaml"), SmallSpec("vary:\n  vertical_q_ratio: [0.04]\n"));
  const StudySpec varied = LoadStudySpec(dir.File("varied.yaml"));
  const std::vector<std::string> track = TrackArgs(varied, StudyCells(varied)[0], dir.File("out"));
  EXPECT_EQ(std::count(track.begin(), track.end(), "--vertical_q_ratio=0.04"), 1);
  WriteText(dir.File("plain.yaml"), SmallSpec(""));
  const StudySpec plain = LoadStudySpec(dir.File("plain.yaml"));
  for (const std::string& a : SimulateArgs(plain, StudyCells(plain)[0], dir.File("out")))
    EXPECT_EQ(a.find("--config"), std::string::npos) << a;
}

TEST(StudyCli, SmallStudyEndToEndResumesAndAgreesWithThePlanThroughParallelAndSlurm) {
  TempDir dir;
  WriteText(dir.File("spec.yaml"), SmallSpec("vary:\n  lag_s: [0.5, 1]\n"));
  const std::string spec = "--spec=" + dir.File("spec.yaml");
  testing::ShellResult r = RunShell(Cli("study " + spec + " --out=" + dir.File("a") + " --jobs=2"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("8 cells, 0 complete already, 8 to run in 2 job(s)"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("study: 8 / 8 cells done"), std::string::npos) << r.output;
  const std::string table = ReadText(dir.File("a/table1.md"));
  EXPECT_NE(table.find("8 of 8 cells complete"), std::string::npos) << table;
  EXPECT_NE(table.find("## fixed_lag (lag_s = 0.5)\n\n| axis | SI(C+U) | SI(U) |"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("| seeds | 2 | 2 |"), std::string::npos) << table;
  for (const char* f :
       {"ekf_vs_smoothers.md", "study.json", "boxplots.png", "lag_vs_error.png", "trajectory.png"})
    EXPECT_TRUE(fs::exists(dir.File("a") + "/" + f)) << f;
  // The two runs were simulated once each, for four cells apiece.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.File("a/runs")), fs::directory_iterator()),
            4);  // two runs and their lock files

  // Resume: nothing is run again.
  const std::string one = dir.File("a/cells/indoor-seed01-follow-15s-mo.sonar.lag_s=1/errors.csv");
  const auto written = fs::last_write_time(one);
  r = RunShell(Cli("study " + spec + " --out=" + dir.File("a") + " --jobs=2"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("8 complete already, 0 to run"), std::string::npos) << r.output;
  EXPECT_EQ(fs::last_write_time(one), written);
  EXPECT_EQ(ReadText(dir.File("a/table1.md")), table);

  // The plan: one line per cell, run through GNU parallel, then aggregated: the same tables.
  r = RunShell(Cli("study " + spec + " --out=" + dir.File("b") + " --plan") + " > " +
               dir.File("plan.txt"));
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string plan = ReadText(dir.File("plan.txt"));
  EXPECT_EQ(std::count(plan.begin(), plan.end(), '\n'), 8) << plan;
  const testing::ShellResult have_parallel = RunShell("command -v parallel");
  ASSERT_EQ(have_parallel.status, 0)
      << "GNU parallel is not installed (scripts/install-deps.sh installs it)";
  r = RunShell("parallel --will-cite -j2 < " + dir.File("plan.txt"));
  ASSERT_EQ(r.status, 0) << r.output;
  r = RunShell(Cli("study " + spec + " --out=" + dir.File("b") + " --aggregate"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(ReadText(dir.File("b/table1.md")), table);
  EXPECT_EQ(ReadText(dir.File("b/ekf_vs_smoothers.md")),
            ReadText(dir.File("a/ekf_vs_smoothers.md")));

  // The Slurm array script, each task by hand: line N of the plan.
  r = RunShell(Cli("study " + spec + " --out=" + dir.File("c") + " --plan") + " > " +
               dir.File("plan-c.txt"));
  ASSERT_EQ(r.status, 0) << r.output;
  for (int task = 1; task <= 8; ++task) {
    r = RunShell("SLURM_ARRAY_TASK_ID=" + std::to_string(task) + " sh " + CAMSONAR_SOURCE_DIR +
                 "/scripts/study-slurm.sh " + dir.File("plan-c.txt"));
    ASSERT_EQ(r.status, 0) << r.output;
  }
  r = RunShell("SLURM_ARRAY_TASK_ID=9 sh " + std::string(CAMSONAR_SOURCE_DIR) +
               "/scripts/study-slurm.sh " + dir.File("plan-c.txt"));
  EXPECT_EQ(r.status, 2) << r.output;
  r = RunShell(Cli("study " + spec + " --out=" + dir.File("c") + " --aggregate"));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(ReadText(dir.File("c/table1.md")), table);
}

TEST(StudyCli, AFailingCellIsReportedAndTheOthersFinish) {
  TempDir dir;
  testing::ShellResult r = RunShell(
      Cli("simulate --measurements_only --duration_s=10 --seed=3 --out=" + dir.File("good")));
  ASSERT_EQ(r.status, 0) << r.output;
  fs::create_directories(dir.File("broken"));
  WriteText(dir.File("broken/run.yaml"), "%YAML:1.0\nnot_a_run: 1\n");
  WriteText(dir.File("spec.yaml"),
            "%YAML:1.0\nruns: [good, broken]\nsensor_sets: [\"camera,sonar\"]\nestimators: ekf\n");
  r = RunShell(Cli("study --spec=" + dir.File("spec.yaml") + " --out=" + dir.File("out")));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("study: cell run-broken.camera+sonar failed (exit 2): "),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("--cell=run-broken.camera+sonar"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 of 2 cells failed: run-broken.camera+sonar"), std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(dir.File("out/cells/run-good.camera+sonar/errors.csv")));
  const std::string table = ReadText(dir.File("out/table1.md"));
  EXPECT_NE(table.find("1 of 2 cells complete"), std::string::npos) << table;
  EXPECT_NE(table.find("Missing cells (not in the figures): run-broken.camera+sonar"),
            std::string::npos)
      << table;
  // A study directory is only ever one we made.
  fs::create_directories(dir.File("theirs"));
  WriteText(dir.File("theirs/notes.txt"), "keep me\n");
  r = RunShell(Cli("study --spec=" + dir.File("spec.yaml") + " --out=" + dir.File("theirs")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(ReadText(dir.File("theirs/notes.txt")), "keep me\n");
}

}  // namespace
}  // namespace camsonar
