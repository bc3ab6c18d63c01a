// camsonar: 3-D person tracking around a mobile robot from a monocular camera and an ultrasonic
// array. This file only parses flags and dispatches; the work lives in the libraries.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "apps/contact_sheet.h"
#include "apps/sonar_commands.h"
#include "apps/track_command.h"
#include "apps/tracker_eval.h"
#include "io/input_error.h"
#include "io/run.h"
#include "io/run_summary.h"
#include "sim/simulate.h"

DEFINE_string(run, "", "Run directory (see docs/run-format.md).");
DEFINE_string(out, "",
              "Output directory (or file, for contact-sheet). Written under a temporary "
              "name and renamed when complete; an existing one is replaced.");
DEFINE_string(scene, "indoor",
              "Scene: indoor, outdoor (data/scenes/NAME.yaml) or a YAML file path.");
DEFINE_double(duration_s, 60.0, "Simulated duration in seconds.");
DEFINE_uint64(seed, 1, "Random seed; the same seed gives byte-identical CSV files.");
DEFINE_string(robot, "static",
              "Robot motion: static, or follow (the paper's proportional controller).");
DEFINE_bool(
    measurements_only, false,
    "Skip rendering: write measurements.csv straight from the models with known Gaussian noise.");
DEFINE_string(
    truth_motion, "scene",
    "With --measurements_only: scene (the walking person), random_walk or constant_velocity "
    "(drawn from that model with the scene's noise level).");
DEFINE_bool(sweep, false, "Write a sonar calibration sweep (sweep.csv) instead of a run.");
DEFINE_double(sweep_step, 0.25, "Sweep grid step in metres.");
DEFINE_int32(sweep_repeats, 2, "Readings per sweep grid point.");
DEFINE_int32(frames, 12, "Number of frames on a contact sheet.");
DEFINE_string(sweep_dir, "",
              "Sweep directory written by camsonar simulate --sweep (run.yaml, sweep.csv).");
DEFINE_string(measurements, "", "A measurement log (docs/run-format.md), instead of --run.");
DEFINE_string(truth, "", "truth.csv to evaluate against, with --measurements.");
DEFINE_string(config, "",
              "run.yaml giving the sensors, with --measurements (default: beside the log).");
DEFINE_string(estimators, "ekf,rts,fixed_lag,batch",
              "Estimators to run: any of ekf, rts, fixed_lag, batch.");
DEFINE_string(sensors, "camera,sonar",
              "Sensors to fuse: camera, sonar, or both (the paper's C, U, C+U).");
DEFINE_string(motion, "random_walk", "Motion model: random_walk or constant_velocity.");
DEFINE_double(q, -1,
              "Process noise per axis: m^2/s (random walk) or m^2/s^3 (constant velocity); <= 0 "
              "for the default.");
DEFINE_double(lag_s, 2.0, "Window of the fixed-lag smoother, seconds.");
DEFINE_string(sigma_3d, "propagated",
              "track on runs with frames: the prior's scale uncertainty, propagated (P through "
              "s_3D(x)) or paper "
              "(sqrt(P(3,3))).");
DEFINE_string(loss, "none",
              "Robust loss on the smoothers' measurement residuals: none, huber or cauchy.");
DEFINE_double(gate, 0.9999, "Chi-square gate probability for each measurement (0 disables).");
DEFINE_string(sequence, "",
              "A run with truth.csv, or an OTB sequence (img/0001.jpg..., groundtruth_rect.txt).");
DEFINE_string(tracker_options, "",
              "YAML file of tracker options (vision/kcf_tracker.h); empty: defaults.");
DEFINE_string(prior, "truth",
              "eval-tracker on our runs: the tracker's prior: truth (blurred by --prior_sigma_px), "
              "estimator (the sonar localiser and the paper's EKF, as track runs them) or none.");
DEFINE_double(prior_sigma_px, 10,
              "eval-tracker on our runs: give the tracker a prior from the truth with this spread "
              "(0: none).");
DEFINE_int32(max_frames, 0, "Evaluate at most this many frames (0: all).");
DEFINE_string(video, "",
              "eval-tracker: a plain video to track without ground truth (with --init).");
DEFINE_string(init, "",
              "eval-tracker --video: the person's box in the first frame, x,y,w,h (pixels).");
DEFINE_bool(peers, true, "eval-tracker: also run OpenCV's KCF, CSRT and MOSSE on the same frames.");
DEFINE_string(sonar_model, "", "Sonar GPR model file (default: data/sonar/default_model.yaml).");

namespace {

struct Command {
  const char* summary;
  const char* usage;
  std::vector<const char*> flags;
  int (*run)();
};

std::string DataDir() {
  if (const char* env = std::getenv("CAMSONAR_DATA")) return env;
  return CAMSONAR_DATA_DIR;
}

std::string ScenePath(const std::string& scene) {
  if (scene.find('/') != std::string::npos || scene.find(".yaml") != std::string::npos)
    return scene;
  return DataDir() + "/scenes/" + scene + ".yaml";
}

void RequireFlag(const std::string& value, const char* name) {
  if (value.empty()) throw std::invalid_argument(std::string("--") + name + " is required");
}

camsonar::SimulateOptions SimulateOptionsFromFlags(const std::string& command_line) {
  camsonar::SimulateOptions o;
  o.duration_s = FLAGS_duration_s;
  o.seed = FLAGS_seed;
  if (FLAGS_robot != "static" && FLAGS_robot != "follow") {
    throw std::invalid_argument("--robot must be static or follow, not '" + FLAGS_robot + "'");
  }
  o.follow_robot = FLAGS_robot == "follow";
  if (FLAGS_measurements_only && FLAGS_sweep) {
    throw std::invalid_argument("--measurements_only and --sweep exclude each other");
  }
  o.mode = FLAGS_sweep               ? camsonar::SimulationMode::kSweep
           : FLAGS_measurements_only ? camsonar::SimulationMode::kMeasurementsOnly
                                     : camsonar::SimulationMode::kRendered;
  if (FLAGS_truth_motion == "scene") {
    o.truth_motion = camsonar::TruthMotion::kScene;
  } else if (FLAGS_truth_motion == "random_walk") {
    o.truth_motion = camsonar::TruthMotion::kRandomWalk;
  } else if (FLAGS_truth_motion == "constant_velocity") {
    o.truth_motion = camsonar::TruthMotion::kConstantVelocity;
  } else {
    throw std::invalid_argument("--truth_motion must be scene, random_walk or constant_velocity");
  }
  if (o.truth_motion != camsonar::TruthMotion::kScene && !FLAGS_measurements_only) {
    throw std::invalid_argument("--truth_motion needs --measurements_only");
  }
  if (!(FLAGS_sweep_step > 0.01)) throw std::invalid_argument("--sweep_step must exceed 0.01 m");
  if (FLAGS_sweep_repeats < 1) throw std::invalid_argument("--sweep_repeats must be at least 1");
  o.sweep_step = FLAGS_sweep_step;
  o.sweep_repeats = FLAGS_sweep_repeats;
  o.command_line = command_line;
  o.progress = [](double done, double total) {
    std::fprintf(stderr, "  simulated %.0f / %.0f s\n", done, total);
  };
  return o;
}

std::string g_command_line;

int CmdSimulate() {
  RequireFlag(FLAGS_out, "out");
  const camsonar::Scene scene = camsonar::LoadScene(ScenePath(FLAGS_scene));
  const camsonar::SimulateOptions o = SimulateOptionsFromFlags(g_command_line);
  const camsonar::SimulationSummary s = camsonar::Simulate(scene, o, FLAGS_out);
  std::printf(
      "wrote %s: %d frames, %d sonar readings, %d measurements, %d sweep samples in %.1f s\n",
      FLAGS_out.c_str(), s.frames, s.sonar_readings, s.measurements, s.sweep_samples, s.seconds);
  return 0;
}

int CmdInfo() {
  RequireFlag(FLAGS_run, "run");
  const camsonar::Run run = camsonar::LoadRun(FLAGS_run);
  std::fputs(camsonar::FormatRunSummary(run, camsonar::SummariseRun(run)).c_str(), stdout);
  return 0;
}

int CmdContactSheet() {
  RequireFlag(FLAGS_run, "run");
  RequireFlag(FLAGS_out, "out");
  if (FLAGS_frames < 1 || FLAGS_frames > 64) throw std::invalid_argument("--frames must be 1..64");
  camsonar::WriteContactSheet(camsonar::LoadRun(FLAGS_run), FLAGS_frames, FLAGS_out);
  std::printf("wrote %s\n", FLAGS_out.c_str());
  return 0;
}

std::string SonarModelPath() {
  return FLAGS_sonar_model.empty() ? DataDir() + "/sonar/default_model.yaml" : FLAGS_sonar_model;
}

int CmdTrainSonar() {
  RequireFlag(FLAGS_sweep_dir, "sweep");
  RequireFlag(FLAGS_out, "out");
  camsonar::TrainSonar(FLAGS_sweep_dir, FLAGS_out);
  return 0;
}

int CmdEvalSonar() {
  RequireFlag(FLAGS_run, "run");
  RequireFlag(FLAGS_out, "out");
  const camsonar::SonarEvalSummary s = camsonar::EvalSonar(FLAGS_run, SonarModelPath(), FLAGS_out);
  std::fputs(s.table.c_str(), stdout);
  std::printf("wrote %s/metrics.json and the measurement logs\n", FLAGS_out.c_str());
  return 0;
}

std::set<std::string> SplitList(const std::string& s, const std::set<std::string>& allowed,
                                const char* flag) {
  std::set<std::string> out;
  std::string item;
  std::stringstream in(s);
  while (std::getline(in, item, ',')) {
    if (!allowed.count(item))
      throw std::invalid_argument(std::string("--") + flag + ": unknown '" + item + "'");
    out.insert(item);
  }
  if (out.empty()) throw std::invalid_argument(std::string("--") + flag + " is empty");
  return out;
}

camsonar::TrackOptions TrackOptionsFromFlags() {
  camsonar::TrackOptions o;
  o.run_dir = FLAGS_run;
  o.measurements = FLAGS_measurements;
  o.truth = FLAGS_truth;
  o.config = FLAGS_config;
  o.out_dir = FLAGS_out;
  o.sonar_model = SonarModelPath();
  o.tracker_options = FLAGS_tracker_options;
  o.estimators = SplitList(FLAGS_estimators, {"ekf", "rts", "fixed_lag", "batch"}, "estimators");
  const auto sensors = SplitList(FLAGS_sensors, {"camera", "sonar"}, "sensors");
  o.camera = sensors.count("camera");
  o.sonar = sensors.count("sonar");
  if (FLAGS_motion == "random_walk") {
    o.motion = camsonar::MotionModel::kRandomWalk;
  } else if (FLAGS_motion == "constant_velocity") {
    o.motion = camsonar::MotionModel::kConstantVelocity;
  } else {
    throw std::invalid_argument("--motion must be random_walk or constant_velocity");
  }
  o.q = FLAGS_q;
  if (!(FLAGS_lag_s > 0)) throw std::invalid_argument("--lag_s must be positive");
  o.lag_s = FLAGS_lag_s;
  if (!(FLAGS_gate >= 0 && FLAGS_gate < 1)) throw std::invalid_argument("--gate must be in [0, 1)");
  o.gate_probability = FLAGS_gate;
  o.loss = FLAGS_loss;
  o.sigma_3d = FLAGS_sigma_3d;
  if (FLAGS_run.empty() == FLAGS_measurements.empty())
    throw std::invalid_argument("give exactly one of --run and --measurements");
  return o;
}

int CmdTrack() {
  RequireFlag(FLAGS_out, "out");
  const camsonar::TrackResult r = camsonar::Track(TrackOptionsFromFlags());
  std::fputs(r.table.c_str(), stdout);
  std::printf(
      "wrote %s: <estimator>.csv/.tum, metrics.json, positions.png, errors.png, measurements.csv"
      "%s\n",
      FLAGS_out.c_str(),
      std::filesystem::exists(FLAGS_out + "/tracker.csv") ? ", tracker.csv (front end per frame)"
                                                          : "");
  return 0;
}

int CmdEvalTracker() {
  RequireFlag(FLAGS_out, "out");
  if (!FLAGS_video.empty()) {
    double x, y, w, h;
    char extra;
    if (std::sscanf(FLAGS_init.c_str(), "%lf,%lf,%lf,%lf%c", &x, &y, &w, &h, &extra) != 4) {
      throw std::invalid_argument("--init must be x,y,w,h (pixels), e.g. --init=300,120,60,150");
    }
    std::fputs(
        camsonar::TrackVideo(FLAGS_video, cv::Rect2d(x, y, w, h), FLAGS_tracker_options, FLAGS_out)
            .c_str(),
        stdout);
    std::printf("wrote %s/overlay.avi and %s/frames.csv\n", FLAGS_out.c_str(), FLAGS_out.c_str());
    return 0;
  }
  RequireFlag(FLAGS_sequence, "sequence");
  camsonar::TrackerEvalOptions o;
  o.sequence = FLAGS_sequence;
  o.out_dir = FLAGS_out;
  o.tracker_options = FLAGS_tracker_options;
  o.prior = FLAGS_prior;
  o.prior_sigma_px = FLAGS_prior_sigma_px;
  o.sonar_model = SonarModelPath();
  o.max_frames = FLAGS_max_frames;
  o.peers = FLAGS_peers;
  std::fputs(camsonar::EvalTracker(o).c_str(), stdout);
  std::printf("wrote %s/metrics.json\n", FLAGS_out.c_str());
  return 0;
}

int CmdDemo() {
  std::string dir = FLAGS_run;
  if (dir.empty()) {
    dir = "out/default-run";
    std::printf(
        "no --run given: simulating the default run (scene %s, seed %lu, %.0f s, rendered) into "
        "%s\n",
        FLAGS_scene.c_str(), static_cast<unsigned long>(FLAGS_seed), FLAGS_duration_s, dir.c_str());
    std::fflush(stdout);
    const camsonar::Scene scene = camsonar::LoadScene(ScenePath(FLAGS_scene));
    camsonar::Simulate(scene, SimulateOptionsFromFlags(g_command_line), dir);
  }
  camsonar::TrackOptions o;
  o.run_dir = dir;
  o.out_dir = FLAGS_out.empty() ? "out/default-track" : FLAGS_out;
  o.sonar_model = SonarModelPath();
  o.tracker_options = FLAGS_tracker_options;
  o.lag_s = FLAGS_lag_s;
  std::printf("tracking %s: vision tracker and sonar localiser, then every estimator\n",
              dir.c_str());
  std::fflush(stdout);
  const camsonar::TrackResult r = camsonar::Track(o);
  std::fputs(r.table.c_str(), stdout);
  std::printf("trajectories, metrics.json and plots in %s\n", o.out_dir.c_str());
  return 0;
}

const std::map<std::string, Command>& Commands() {
  static const std::map<std::string, Command> commands = {
      {"simulate",
       {"simulate a run, a measurement log or a sonar calibration sweep",
        "camsonar simulate --scene=indoor|outdoor|FILE --duration_s=N --seed=N --out=DIR\n"
        "                  [--robot=static|follow] [--measurements_only [--truth_motion=...]]\n"
        "                  [--sweep [--sweep_step=M --sweep_repeats=N]]\n"
        "Writes run.yaml, frames.avi, frames.csv, sonar.csv and truth.csv (docs/run-format.md);\n"
        "with --measurements_only run.yaml, measurements.csv and truth.csv; with --sweep run.yaml\n"
        "and sweep.csv. Scenes are described in docs/scenes.md.",
        {"scene", "duration_s", "seed", "out", "robot", "measurements_only", "truth_motion",
         "sweep", "sweep_step", "sweep_repeats"},
        CmdSimulate}},
      {"info",
       {"validate a run and print a summary",
        "camsonar info --run=DIR\n"
        "Validates every file of the run as all commands do (exit status 2 and the file and line\n"
        "on the first error), then prints duration, rates, gaps, missing echoes and truth.",
        {"run"},
        CmdInfo}},
      {"contact-sheet",
       {"save a PNG of frames showing occlusions and clear views",
        "camsonar contact-sheet --run=DIR --out=FILE.png [--frames=12]",
        {"run", "out", "frames"},
        CmdContactSheet}},
      {"train-sonar",
       {"train the per-receiver GPR sonar models from a calibration sweep",
        "camsonar train-sonar --sweep_dir=DIR --out=FILE.yaml\n"
        "DIR is what camsonar simulate --sweep writes (run.yaml, sweep.csv), or a real sweep in "
        "the\n"
        "same format. The model file holds hyperparameters and training data (docs/sonar.md).",
        {"sweep_dir", "out"},
        CmdTrainSonar}},
      {"eval-sonar",
       {"run the GPR localiser and trilateration on a run with truth; write metrics.json",
        "camsonar eval-sonar --run=DIR --out=DIR [--sonar_model=FILE]\n"
        "Writes metrics.json (per-axis error, RMSE, NEES, dropped outliers, localisations per\n"
        "second) and measurements_gpr.csv / measurements_trilateration.csv (measurement logs).",
        {"run", "out", "sonar_model"},
        CmdEvalSonar}},
      {"track",
       {"fuse one measurement log with every estimator; trajectories, metrics and plots",
        "camsonar track --run=DIR --out=DIR [--estimators=ekf,rts,fixed_lag,batch]\n"
        "               [--sensors=camera,sonar] [--motion=random_walk|constant_velocity] "
        "[--lag_s=2]\n"
        "camsonar track --measurements=FILE [--truth=FILE] [--config=run.yaml] --out=DIR ...\n"
        "Writes <estimator>.csv (t, x, y, z, var_x, var_y, var_z) and .tum, metrics.json "
        "(per-axis\n"
        "mean absolute error, RMSE, NEES, ratio to the Cramer-Rao bound, gated and late counts,\n"
        "time), positions.png and errors.png (+-2 sigma), and the measurement log it fused.",
        {"run", "measurements", "truth", "config", "out", "estimators", "sensors", "motion", "q",
         "lag_s", "gate", "loss", "sigma_3d", "sonar_model"},
        CmdTrack}},
      {"eval-tracker",
       {"our tracker beside OpenCV's KCF, CSRT and MOSSE on the same frames; metrics.json",
        "camsonar eval-tracker --sequence=DIR --out=DIR [--tracker_options=FILE] "
        "[--prior=truth|estimator|none] [--prior_sigma_px=10]\n"
        "DIR is one of our runs (truth.csv) or an OTB sequence (img/0001.jpg..., "
        "groundtruth_rect.txt:\n"
        "x,y,w,h per line, commas, tabs or spaces; NaN,NaN,NaN,NaN for a frame without the "
        "target;\n"
        "frames taken 1/30 s apart). Frames are clear (>90% of the person visible), partly "
        "hidden,\n"
        "occluded (<5% visible, box at least half inside the image) or out of view. Metrics "
        "per tracker:\n"
        "precision_20px and success_auc (clear and partly hidden frames), fps (update calls "
        "only),\n"
        "lost_frames, the lost flag's recall on occluded frames and its rate on clear and "
        "out-of-view\n"
        "ones, and re-acquisition: time from the end of each full occlusion (glimpses under "
        "0.5 s and\n"
        "half visibility joined) to IoU >= 0.5, counted within 0.5 s for all occlusions and for "
        "those\n"
        "up to 2 s. Also writes camsonar_frames.csv, camsonar_occlusions.csv, "
        "pce_histogram.png.\n"
        "With --video=FILE --init=x,y,w,h: a plain video, tracked, written as overlay.avi.",
        {"sequence", "out", "tracker_options", "prior", "prior_sigma_px", "sonar_model",
         "max_frames", "peers", "video", "init"},
        CmdEvalTracker}},
      {"demo",
       {"the main job: simulate the default run when none is given, track it with every estimator",
        "camsonar demo [--run=DIR] [--out=DIR] [--scene=indoor --seed=1 --duration_s=60]\n"
        "Prints each estimator's per-axis error beside the paper's Table 1; writes what track "
        "writes.",
        {"run", "out", "scene", "seed", "duration_s", "robot", "lag_s", "tracker_options"},
        CmdDemo}},
  };
  return commands;
}

void PrintTopHelp() {
  std::printf(
      "camsonar: 3-D tracking of a person around a mobile robot from a monocular camera and an\n"
      "ultrasonic array (Wang et al., \"Real-time 3D Human Tracking for Mobile Robots with\n"
      "Multisensors\").\n\nusage: camsonar COMMAND [--flags]   (camsonar COMMAND --help for its "
      "flags)\n\n"
      "commands:\n");
  for (const auto& [name, c] : Commands()) std::printf("  %-14s %s\n", name.c_str(), c.summary);
  std::printf(
      "\nexit status: 0 success, 2 bad input or flags (the message names the file and line).\n");
}

void PrintCommandHelp(const std::string& name, const Command& c) {
  std::printf("camsonar %s: %s\n\nusage: %s\n\nflags:\n", name.c_str(), c.summary, c.usage);
  for (const char* flag : c.flags) {
    gflags::CommandLineFlagInfo info;
    if (!gflags::GetCommandLineFlagInfo(flag, &info)) continue;
    std::printf("  --%s (%s, default '%s')\n      %s\n", info.name.c_str(), info.type.c_str(),
                info.default_value.c_str(), info.description.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  FLAGS_logtostderr = true;
  google::InitGoogleLogging(argv[0]);
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" ||
      std::string(argv[1]) == "help") {
    PrintTopHelp();
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  const auto it = Commands().find(name);
  if (it == Commands().end()) {
    std::fprintf(stderr, "camsonar: unknown command '%s' (camsonar --help lists them)\n",
                 name.c_str());
    return 2;
  }
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h" || a == "-help") {
      PrintCommandHelp(name, it->second);
      return 0;
    }
    g_command_line += (g_command_line.empty() ? "camsonar " + name + " " : " ") + a;
  }
  if (g_command_line.empty()) g_command_line = "camsonar " + name;
  // gflags sees the command's flags only; unknown flags are an error.
  std::vector<char*> args = {argv[0]};
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  int n = static_cast<int>(args.size());
  char** a = args.data();
  gflags::SetUsageMessage("camsonar COMMAND --help");
  gflags::ParseCommandLineNonHelpFlags(&n, &a, true);
  if (n > 1) {
    std::fprintf(stderr, "camsonar %s: unexpected argument '%s'\n", name.c_str(), a[1]);
    return 2;
  }
  try {
    return it->second.run();
  } catch (const camsonar::InputError& e) {
    std::fprintf(stderr, "camsonar %s: error: %s\n", name.c_str(), e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "camsonar %s: error: %s\n", name.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "camsonar %s: error: %s\n", name.c_str(), e.what());
    return 1;
  }
}
