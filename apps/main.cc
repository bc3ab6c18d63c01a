// camsonar: 3-D person tracking around a mobile robot from a monocular camera and an ultrasonic
// array. This file only parses flags and dispatches; the work lives in the libraries.
#include <gflags/gflags.h>
#include <glog/logging.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "apps/calibrate_command.h"
#include "apps/closed_loop.h"
#include "apps/sonar_commands.h"
#include "apps/study_command.h"
#include "apps/track_command.h"
#include "apps/tracker_eval.h"
#include "bags/export_bag.h"
#include "bags/import_bag.h"
#include "eval/contact_sheet.h"
#include "io/frame_reader.h"
#include "io/input_error.h"
#include "io/input_file.h"
#include "io/output_guard.h"
#include "io/run.h"
#include "io/run_summary.h"
#include "sim/simulate.h"

DEFINE_string(run, "", "Run directory (see docs/run-format.md).");
DEFINE_string(out, "",
              "Output directory (or file, for contact-sheet and train-sonar). Written under a "
              "temporary name and renamed when complete. An existing one is replaced only if "
              "camsonar wrote it (a directory holding .camsonar-output); an --out that is or "
              "holds an input is refused.");
DEFINE_string(scene, "indoor",
              "Scene: indoor, outdoor, indoor-hard, outdoor-hard (data/scenes/NAME.yaml) or a YAML "
              "file path.");
DEFINE_double(duration_s, 60.0, "Simulated duration in seconds.");
DEFINE_uint64(seed, 1, "Random seed; the same seed gives byte-identical CSV files.");
DEFINE_string(robot, "static",
              "Robot motion: static, or follow (the paper's proportional controller).");
DEFINE_string(
    steer, "estimate",
    "simulate --robot=follow: what the robot steers on: estimate (its own, from the front "
    "ends and the EKF run live on what is simulated, as the paper's robot does; --config "
    "and --sonar_model apply; lost, it turns to face the estimate and then searches, "
    "docs/scenes.md) or truth (the true position). Rendered runs only: "
    "--measurements_only always steers on the truth.");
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
DEFINE_string(run_yaml, "",
              "run.yaml giving the sensors, with --measurements (default: beside the log).");
DEFINE_string(config, "",
              "Options file (docs/configuration.md): a section per component (front_end, tracker, "
              "sonar_localiser, estimator, fixed_lag, solve, steering); flags set on the command "
              "line override it. The effective options are printed at start and written into "
              "metrics.json.");
DEFINE_string(estimators, "ekf,rts,fixed_lag,batch",
              "Estimators to run: any of ekf, rts, fixed_lag, batch.");
DEFINE_string(sensors, "camera,sonar",
              "Sensors to fuse: camera, sonar, or both (the paper's C, U, C+U).");
DEFINE_string(motion, camsonar::MotionName(camsonar::EstimatorOptions().motion.model),
              "Motion model: random_walk or constant_velocity.");
DEFINE_double(q, 0,
              "Process noise per axis: m^2/s (random walk) or m^2/s^3 (constant velocity); 0: the "
              "motion model's default (0.25 or 1).");
DEFINE_double(
    vertical_q_ratio, 0,
    "The estimators' height (z) process noise as a fraction of q: a person's pod changes height "
    "far less than it moves across the floor; 0: the options file's, else 1 (the paper's, the "
    "same on every axis). The steering filter's is its own (options file: "
    "steering.vertical_q_ratio, 0.04).");
DEFINE_double(lag_s, camsonar::EstimatorRunOptions().lag_s,
              "Window of the fixed-lag smoother, seconds.");
DEFINE_string(sigma_3d, camsonar::ScaleSigmaName(camsonar::FrontEndOptions().sigma_3d),
              "track on runs with frames: the prior's scale uncertainty, propagated (P through "
              "s_3D(x)) or paper "
              "(sqrt(P(3,3))).");
DEFINE_bool(feet_on_floor, camsonar::FrontEndOptions().feet_on_floor,
            "track on runs with frames and a floor: refuse a tracked box whose bottom edge is "
            "not on the floor below the predicted position (docs/vision.md).");
DEFINE_double(standing_registration_s, camsonar::FrontEndOptions().standing_registration_s,
              "track on runs with frames, a floor and the sonar: take the tracked box's "
              "vertical offset from a standing wearer's box (the median over this many seconds) "
              "off every box; 0: off (docs/vision.md).");
DEFINE_bool(posture_scale, camsonar::FrontEndOptions().posture_scale,
            "track on runs with frames and a floor (run.yaml sonar.height_above_floor_m): the "
            "prior's scale from the height the pod's height implies (a seated wearer is a "
            "shorter box) instead of the person's standing height (docs/vision.md).");
DEFINE_string(loss, camsonar::RobustLossName(camsonar::TrajectorySolveOptions().loss),
              "Robust loss on the smoothers' measurement residuals: none, huber or cauchy.");
DEFINE_double(gate, camsonar::EstimatorOptions().gate_probability,
              "Chi-square gate probability for each measurement (0 disables).");
DEFINE_string(sequence, "",
              "A run with truth.csv, or an OTB sequence (img/0001.jpg..., groundtruth_rect.txt).");
DEFINE_string(tracker_options, "",
              "YAML file of tracker options (vision/kcf_tracker.h); empty: defaults.");
DEFINE_string(prior, camsonar::EvalPriorName(camsonar::TrackerEvalOptions().prior),
              "eval-tracker on our runs: the tracker's prior: truth (blurred by --prior_sigma_px), "
              "estimator (the sonar localiser and the paper's EKF, as track runs them) or none.");
DEFINE_double(prior_sigma_px, camsonar::TrackerEvalOptions().prior_sigma_px,
              "eval-tracker on our runs: give the tracker a prior from the truth with this spread "
              "(0: none).");
DEFINE_int32(max_frames, 0, "Evaluate at most this many frames (0: all).");
DEFINE_string(video, "",
              "eval-tracker: a video: with --mot_gt, its MOTChallenge tracks are evaluated; with "
              "--init, tracked without ground truth.");
DEFINE_string(init, "",
              "eval-tracker --video: the person's box in the first frame, x,y,w,h (pixels).");
DEFINE_string(mot_gt, "",
              "eval-tracker --video=FILE: MOTChallenge ground truth (gt.txt: frame, id, left, top, "
              "width, height, consider, ...; 1-based) of the video's people.");
DEFINE_int64(id, -1, "eval-tracker --mot_gt: the track to evaluate.");
DEFINE_string(ids, "",
              "eval-tracker --mot_gt: 'all' for every track of at least --min_frames boxes.");
DEFINE_int32(min_frames, camsonar::TrackerEvalOptions().min_frames,
             "eval-tracker --ids=all: the fewest boxes a track must have.");
DEFINE_string(sequences, "",
              "eval-tracker: a folder of sequences (OTB folders or our runs), each evaluated, with "
              "a summary table.");
DEFINE_bool(peers, true, "eval-tracker: also run OpenCV's KCF, CSRT and MOSSE on the same frames.");
DEFINE_string(bag, "",
              "import-bag: a ROS 1 bag; give --bag again for each part of a split recording.");
DEFINE_string(topics, "", "import-bag: topics.yaml, which topics make the run (docs/rosbag.md).");
DEFINE_bool(list, false, "import-bag: list the bags' topics, types, counts and span, and stop.");
DEFINE_double(start, 0, "import-bag: skip the recording's first S seconds.");
DEFINE_string(stamps, "",
              "import-bag: frame times from the images' header stamps (header) or the bag's record "
              "times (receive); overrides topics.yaml's image.stamp.");
DEFINE_double(end, 1e12, "import-bag: stop S seconds after the recording's first message.");
DEFINE_string(track, "", "export-bag: a track output directory (camsonar track --out).");
DEFINE_string(frame_id, "base_link", "export-bag: frame_id of the exported messages.");
DEFINE_bool(stream, true,
            "track: a measurement log tracked by ekf and fixed_lag only streams in bounded "
            "memory (hour-long logs); false reads it all into memory first.");
DEFINE_string(
    calibration, "",
    "calibration.yaml (camsonar calibrate) applied over run.yaml: extrinsics, the camera's "
    "time offset, noise levels.");
DEFINE_string(params, "extrinsics,time_offset,noise",
              "calibrate: what to estimate, any of extrinsics, time_offset, noise (= q, "
              "camera_scale, sonar_scale), and sonar_origin (the receiver line's position; "
              "not by default: without the truth a shift of the sonar's frame is a shift of "
              "the trajectory).");
DEFINE_string(anchor, "auto",
              "calibrate: initial_box makes the corrected camera see person.initial_position at "
              "the centre of the initial box run.yaml's extrinsics give (the tracker followed the "
              "point there, so the camera's translation across its axis is not measurable and "
              "follows from the rest); none estimates it; auto is initial_box where the tracker "
              "ran on the run's frames (docs/calibration.md).");
DEFINE_double(perturb_extrinsics_deg, 0,
              "simulate: write run.yaml's camera rotation turned this far about a random axis "
              "(the data keep the true one, in calibration_truth.yaml).");
DEFINE_double(perturb_extrinsics_m, 0,
              "simulate: write run.yaml's t_cam_robot moved this far in a random direction.");
DEFINE_double(perturb_sonar_origin_m, 0,
              "simulate: write run.yaml's sonar receivers moved this far in a random direction "
              "(the data keep the true ones, in calibration_truth.yaml).");
DEFINE_double(time_offset_s, 0,
              "simulate: camera stamps on a clock this far ahead of the sonar's.");
DEFINE_double(noise_scale_camera, 1,
              "simulate --measurements_only: camera noise drawn with this factor on the logged "
              "covariance.");
DEFINE_double(noise_scale_sonar, 1,
              "simulate --measurements_only: sonar noise drawn with this factor on the logged "
              "covariance.");
DEFINE_string(spec, "", "study: the study spec (YAML, docs/study.md).");
DEFINE_int32(jobs, 1, "study: cells run at once, each in its own process.");
DEFINE_bool(
    plan, false,
    "study: print one shell command per cell (for GNU parallel or a Slurm array) and stop.");
DEFINE_bool(aggregate, false,
            "study: build the tables and plots from the cell outputs that exist, run nothing.");
DEFINE_string(cell, "", "study: run the one cell of this name (what the plan's lines do).");
DEFINE_string(sonar_model, "", "Sonar GPR model file (default: data/sonar/default_model.yaml).");

namespace {

struct Command {
  const char* summary;
  const char* usage;
  std::vector<const char*> flags;
  int (*run)();
};

// The shipped scenes and sonar model: $CAMSONAR_DATA, else share/camsonar/data beside the
// executable's bin/, else the source tree this binary was built from, else the install
// prefix's share/camsonar/data.
std::string DataDir() {
  if (const char* env = std::getenv("CAMSONAR_DATA")) return env;
  // An installed (or relocated) tree: share/camsonar/data beside the executable's bin/.
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path beside = exe.parent_path().parent_path() / "share/camsonar/data";
    if (std::filesystem::is_directory(beside / "scenes", ec)) return beside.string();
  }
  if (std::filesystem::is_directory(CAMSONAR_DATA_DIR)) return CAMSONAR_DATA_DIR;
  return CAMSONAR_INSTALLED_DATA_DIR;
}

std::string ScenePath(const std::string& scene) {
  if (scene.find('/') != std::string::npos || scene.find(".yaml") != std::string::npos)
    return scene;
  return DataDir() + "/scenes/" + scene + ".yaml";
}

void RequireFlag(const std::string& value, const char* name) {
  if (value.empty()) throw std::invalid_argument(std::string("--") + name + " is required");
}

// True when the flag was given on the command line (its value then overrides --config).
bool Given(const char* flag) { return !gflags::GetCommandLineFlagInfoOrDie(flag).is_default; }

camsonar::SimulateOptions SimulateOptionsFromFlags(const std::string& command_line) {
  camsonar::SimulateOptions o;
  o.duration_s = FLAGS_duration_s;
  o.seed = FLAGS_seed;
  if (FLAGS_robot != "static" && FLAGS_robot != "follow") {
    throw std::invalid_argument("--robot must be static or follow, not " +
                                camsonar::Excerpt(FLAGS_robot));
  }
  o.follow_robot = FLAGS_robot == "follow";
  if (FLAGS_steer != "estimate" && FLAGS_steer != "truth") {
    throw std::invalid_argument("--steer must be estimate or truth, not " +
                                camsonar::Excerpt(FLAGS_steer));
  }
  if (FLAGS_measurements_only && FLAGS_sweep) {
    throw std::invalid_argument("--measurements_only and --sweep exclude each other");
  }
  o.mode = FLAGS_sweep               ? camsonar::SimulationMode::kSweep
           : FLAGS_measurements_only ? camsonar::SimulationMode::kMeasurementsOnly
                                     : camsonar::SimulationMode::kRendered;
  const std::map<std::string, camsonar::TruthMotion> motions = {
      {"scene", camsonar::TruthMotion::kScene},
      {"random_walk", camsonar::TruthMotion::kRandomWalk},
      {"constant_velocity", camsonar::TruthMotion::kConstantVelocity}};
  if (!motions.count(FLAGS_truth_motion))
    throw std::invalid_argument("--truth_motion must be scene, random_walk or constant_velocity");
  o.truth_motion = motions.at(FLAGS_truth_motion);
  if (o.truth_motion != camsonar::TruthMotion::kScene && !FLAGS_measurements_only) {
    throw std::invalid_argument("--truth_motion needs --measurements_only");
  }
  if (!(FLAGS_sweep_step > 0.01)) throw std::invalid_argument("--sweep_step must exceed 0.01 m");
  if (FLAGS_sweep_repeats < 1) throw std::invalid_argument("--sweep_repeats must be at least 1");
  o.perturb_extrinsics_deg = FLAGS_perturb_extrinsics_deg;
  o.perturb_extrinsics_m = FLAGS_perturb_extrinsics_m;
  o.perturb_sonar_origin_m = FLAGS_perturb_sonar_origin_m;
  o.time_offset_s = FLAGS_time_offset_s;
  o.noise_scale_camera = FLAGS_noise_scale_camera;
  o.noise_scale_sonar = FLAGS_noise_scale_sonar;
  o.sweep_step = FLAGS_sweep_step;
  o.sweep_repeats = FLAGS_sweep_repeats;
  o.command_line = command_line;
  o.progress = [](double done, double total) {
    std::fprintf(stderr, "  simulated %.0f / %.0f s\n", done, total);
  };
  return o;
}

std::string g_command_line;
std::vector<std::string> g_bags;  // every --bag given (gflags keeps only the last)

std::string SonarModelPath();
camsonar::PipelineOptions PipelineOptionsFromFlags();

int CmdSimulate() {
  RequireFlag(FLAGS_out, "out");
  const camsonar::Scene scene = camsonar::LoadScene(ScenePath(FLAGS_scene));
  camsonar::SimulateOptions o = SimulateOptionsFromFlags(g_command_line);
  std::unique_ptr<camsonar::EstimateSteering> steering;
  if (o.follow_robot && FLAGS_steer == "estimate" &&
      o.mode == camsonar::SimulationMode::kRendered) {
    steering =
        std::make_unique<camsonar::EstimateSteering>(PipelineOptionsFromFlags(), SonarModelPath());
    o.steering = steering.get();
  }
  const camsonar::SimulationSummary s = camsonar::Simulate(scene, o, FLAGS_out);
  if (steering) {
    const camsonar::FrontEndStats& st = steering->stats();
    std::fprintf(stderr,
                 "  closed loop: the robot steered on its estimate (%ld camera measurements of "
                 "%ld frames, %ld sonar fixes of %ld readings; not driving, estimate lost, on "
                 "%ld samples)\n",
                 st.camera_measurements, st.frames, st.sonar.fixes, st.sonar.readings,
                 steering->stopped_samples());
  }
  std::printf(
      "wrote %s: %d frames, %d sonar readings, %d measurements, %d sweep samples in %.1f s\n",
      FLAGS_out.c_str(), s.frames, s.sonar_readings, s.measurements, s.sweep_samples, s.seconds);
  return 0;
}

int CmdInfo() {
  RequireFlag(FLAGS_run, "run");
  const camsonar::Run run = camsonar::LoadRun(FLAGS_run);
  std::fputs(camsonar::FormatRunSummary(run, camsonar::SummariseRun(run)).c_str(), stdout);
  if (!run.frames.empty()) {
    // Every frame decoded: a truncated or corrupt video fails here, not half-way through track.
    camsonar::FrameReader reader(run);
    const size_t n = run.frames.size();
    for (size_t i = 0; i < n; ++i) {
      reader.Read(i);
      if (n >= 1000 && (i + 1) % (n / 10) == 0)
        std::fprintf(stderr, "info: decoded %zu of %zu frames\n", i + 1, n);
    }
    std::printf("frames: all %zu decoded\n", n);
  }
  return 0;
}

int CmdImportBag() {
  if (g_bags.empty()) throw std::invalid_argument("give --bag=FILE (again for each part)");
  if (FLAGS_list) {
    std::fputs(camsonar::ListBags(g_bags).c_str(), stdout);
    return 0;
  }
  RequireFlag(FLAGS_topics, "topics");
  RequireFlag(FLAGS_out, "out");
  if (!(FLAGS_start >= 0) || !(FLAGS_end > FLAGS_start))
    throw std::invalid_argument("--start and --end: need 0 <= start < end");
  camsonar::ImportBagOptions o;
  o.bags = g_bags;
  o.topics_path = FLAGS_topics;
  o.topics = camsonar::ReadBagTopics(FLAGS_topics);
  if (!FLAGS_stamps.empty()) {
    if (FLAGS_stamps != "header" && FLAGS_stamps != "receive")
      throw std::invalid_argument("--stamps must be header or receive");
    o.topics.image_receive_time = FLAGS_stamps == "receive";
  }
  std::vector<std::string> inputs = g_bags;
  inputs.push_back(FLAGS_topics);
  if (!o.topics.run_yaml.empty()) inputs.push_back(o.topics.run_yaml);
  camsonar::OutputDir out(FLAGS_out, inputs);
  o.out_dir = out.path();
  o.start_s = FLAGS_start;
  o.end_s = FLAGS_end;
  o.command_line = g_command_line;
  double last = -1;
  o.progress = [&](double f) {
    if (f - last < 0.1) return;
    last = f;
    std::fprintf(stderr, "  import-bag: %3.0f%%\n", 100 * std::min(f, 1.0));
  };
  const camsonar::ImportBagSummary s = camsonar::ImportBags(o);
  out.Commit();
  std::printf(
      "wrote %s: %ld frames, %ld sonar readings, %ld truth samples over %.1f s; run time 0 "
      "= bag time %.6f s\n",
      FLAGS_out.c_str(), s.frames, s.sonar_readings, s.truth_samples, s.duration_s, s.time_zero_s);
  for (const std::string& n : s.notes) std::printf("note: %s\n", n.c_str());
  return 0;
}

int CmdExportBag() {
  RequireFlag(FLAGS_track, "track");
  RequireFlag(FLAGS_out, "out");
  camsonar::ExportBagOptions o;
  o.track_dir = FLAGS_track;
  if (!FLAGS_run.empty())
    o.time_zero_s = camsonar::ReadRunConfig(FLAGS_run + "/run.yaml").time_zero_s;
  o.frame_id = FLAGS_frame_id;
  o.out_file = camsonar::FreshPathBeside(FLAGS_out, ".bag");
  try {
    const camsonar::ExportBagSummary s = camsonar::ExportTrackAsBag(o);
    std::filesystem::rename(o.out_file, FLAGS_out);
    std::printf("wrote %s: %ld messages on", FLAGS_out.c_str(), s.messages);
    for (const std::string& t : s.topics) std::printf(" %s", t.c_str());
    std::printf("\n");
  } catch (...) {
    std::filesystem::remove(o.out_file);
    throw;
  }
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

// The comma-separated items of a flag, each one of `allowed` unless that is empty.
std::set<std::string> SplitList(const std::string& s, const std::set<std::string>& allowed,
                                const char* flag) {
  std::set<std::string> out;
  std::string item;
  std::stringstream in(s);
  while (std::getline(in, item, ',')) {
    if (!allowed.empty() && !allowed.count(item))
      throw std::invalid_argument(std::string("--") + flag + ": unknown " +
                                  camsonar::Excerpt(item));
    out.insert(item);
  }
  if (out.empty()) throw std::invalid_argument(std::string("--") + flag + " is empty");
  return out;
}

// --config, then every flag given on the command line on top of it.
camsonar::PipelineOptions PipelineOptionsFromFlags() {
  camsonar::PipelineOptions p = FLAGS_config.empty() ? camsonar::PipelineOptions()
                                                     : camsonar::LoadPipelineOptions(FLAGS_config);
  if (!FLAGS_tracker_options.empty())
    p.front_end.tracker = camsonar::TrackerOptions::Load(FLAGS_tracker_options);
  camsonar::EstimatorOptions& eo = p.estimators.estimator;
  if (Given("motion")) {
    eo.motion.model = camsonar::ParseName(camsonar::MotionModelNames(), FLAGS_motion, "--motion");
    eo.motion.q = camsonar::DefaultProcessNoise(eo.motion.model);
  }
  if (Given("q") && FLAGS_q != 0) {
    if (!(FLAGS_q > 0)) throw std::invalid_argument("--q must be positive (0: the default)");
    eo.motion.q = FLAGS_q;
  }
  if (Given("vertical_q_ratio") && FLAGS_vertical_q_ratio != 0) {
    if (!(FLAGS_vertical_q_ratio >= camsonar::kMinVerticalQRatio &&
          FLAGS_vertical_q_ratio <= camsonar::kMaxVerticalQRatio)) {
      char what[96];
      std::snprintf(what, sizeof what, "--vertical_q_ratio must be in [%g, %g] (0: the default)",
                    camsonar::kMinVerticalQRatio, camsonar::kMaxVerticalQRatio);
      throw std::invalid_argument(what);
    }
    eo.motion.vertical_q_ratio = FLAGS_vertical_q_ratio;
  }
  if (Given("lag_s")) {
    if (!(FLAGS_lag_s > 0)) throw std::invalid_argument("--lag_s must be positive");
    p.estimators.lag_s = FLAGS_lag_s;
  }
  if (Given("gate")) {
    if (!(FLAGS_gate >= 0 && FLAGS_gate < 1))
      throw std::invalid_argument("--gate must be in [0, 1)");
    eo.gate_probability = FLAGS_gate;
  }
  if (Given("loss")) {
    p.estimators.batch_solve.loss = p.estimators.fixed_lag_solve.loss =
        camsonar::ParseName(camsonar::RobustLossNames(), FLAGS_loss, "--loss");
  }
  if (Given("sigma_3d"))
    p.front_end.sigma_3d =
        camsonar::ParseName(camsonar::ScaleSigmaNames(), FLAGS_sigma_3d, "--sigma_3d");
  if (Given("posture_scale")) p.front_end.posture_scale = FLAGS_posture_scale;
  if (Given("feet_on_floor")) p.front_end.feet_on_floor = FLAGS_feet_on_floor;
  if (Given("standing_registration_s")) {
    constexpr double kMax = camsonar::FrontEndOptions::kMaxStandingRegistrationS;
    if (!(FLAGS_standing_registration_s >= 0 && FLAGS_standing_registration_s <= kMax))
      throw std::invalid_argument("--standing_registration_s must be in [0, " +
                                  std::to_string(static_cast<int>(kMax)) + "]");
    p.front_end.standing_registration_s = FLAGS_standing_registration_s;
  }
  if (Given("sensors")) {
    const auto sensors = SplitList(FLAGS_sensors, {"camera", "sonar"}, "sensors");
    p.front_end.camera = sensors.count("camera");
    p.front_end.sonar = sensors.count("sonar");
  }
  if (Given("estimators")) {
    p.estimators.which.clear();
    for (const std::string& e : SplitList(FLAGS_estimators, {}, "estimators"))
      p.estimators.which.insert(
          camsonar::ParseName(camsonar::EstimatorKindNames(), e, "--estimators"));
  }
  return p;
}

int CmdTrack() {
  RequireFlag(FLAGS_out, "out");
  if (FLAGS_run.empty() == FLAGS_measurements.empty())
    throw std::invalid_argument("give exactly one of --run and --measurements");
  camsonar::TrackOptions o;
  o.run_dir = FLAGS_run;
  o.measurements = FLAGS_measurements;
  o.truth = FLAGS_truth;
  o.run_yaml = FLAGS_run_yaml;
  o.out_dir = FLAGS_out;
  o.sonar_model = SonarModelPath();
  o.pipeline = PipelineOptionsFromFlags();
  o.stream = FLAGS_stream;
  o.calibration = FLAGS_calibration;
  const camsonar::TrackResult r = camsonar::Track(o);
  std::fputs(r.table.c_str(), stdout);
  std::printf(
      "wrote %s: <estimator>.csv/.tum, metrics.json, positions.png, errors.png, measurements.csv"
      "%s\n",
      FLAGS_out.c_str(),
      std::filesystem::exists(FLAGS_out + "/tracker.csv") ? ", tracker.csv (front end per frame)"
                                                          : "");
  return 0;
}

int CmdTrackVideo() {
  double x, y, w, h;
  char extra;
  if (std::sscanf(FLAGS_init.c_str(), "%lf,%lf,%lf,%lf%c", &x, &y, &w, &h, &extra) != 4) {
    throw std::invalid_argument("--init must be x,y,w,h (pixels), e.g. --init=300,120,60,150");
  }
  const camsonar::PipelineOptions p = PipelineOptionsFromFlags();
  std::fputs(
      camsonar::TrackVideo(FLAGS_video, cv::Rect2d(x, y, w, h), p.front_end.tracker, FLAGS_out)
          .c_str(),
      stdout);
  std::printf("wrote %s/overlay.avi and %s/frames.csv\n", FLAGS_out.c_str(), FLAGS_out.c_str());
  return 0;
}

int CmdEvalTracker() {
  RequireFlag(FLAGS_out, "out");
  if (!FLAGS_video.empty() && FLAGS_mot_gt.empty()) return CmdTrackVideo();
  camsonar::TrackerEvalOptions o;
  o.sequence = FLAGS_sequence;
  o.sequences = FLAGS_sequences;
  o.video = FLAGS_video;
  o.mot_gt = FLAGS_mot_gt;
  if (Given("id")) o.ids.push_back(FLAGS_id);
  if (!FLAGS_ids.empty() && FLAGS_ids != "all") throw std::invalid_argument("--ids takes 'all'");
  o.all_ids = FLAGS_ids == "all";
  if (FLAGS_min_frames < 2) throw std::invalid_argument("--min_frames must be at least 2");
  o.min_frames = FLAGS_min_frames;
  if ((o.sequence.empty() ? 0 : 1) + (o.sequences.empty() ? 0 : 1) + (o.mot_gt.empty() ? 0 : 1) !=
      1)
    throw std::invalid_argument("give one of --sequence, --sequences and --video with --mot_gt");
  o.out_dir = FLAGS_out;
  o.prior = camsonar::ParseName(camsonar::EvalPriorNames(), FLAGS_prior, "--prior");
  o.prior_sigma_px = FLAGS_prior_sigma_px;
  o.sonar_model = SonarModelPath();
  o.max_frames = FLAGS_max_frames;
  o.peers = FLAGS_peers;
  o.pipeline = PipelineOptionsFromFlags();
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
  o.pipeline = PipelineOptionsFromFlags();
  std::printf("tracking %s: vision tracker and sonar localiser, then every estimator\n",
              dir.c_str());
  std::fflush(stdout);
  const camsonar::TrackResult r = camsonar::Track(o);
  std::fputs(r.table.c_str(), stdout);
  std::printf("trajectories, metrics.json and plots in %s\n", o.out_dir.c_str());
  return 0;
}

int CmdCalibrate() {
  camsonar::CalibrateCommandOptions o;
  o.input.run_dir = FLAGS_run;
  o.input.measurements = FLAGS_measurements;
  o.input.run_yaml = FLAGS_run_yaml;
  o.input.sonar_model = SonarModelPath();
  o.input.pipeline = PipelineOptionsFromFlags();
  o.input.calibration = FLAGS_calibration;
  o.params = FLAGS_params;
  o.truth = Given("truth") ? FLAGS_truth : "ignore";
  o.anchor = FLAGS_anchor;
  o.out_dir = FLAGS_out;
  std::fputs(camsonar::RunCalibrate(o).c_str(), stdout);
  std::printf("wrote %s/calibration.yaml, metrics.json, report.png\n", FLAGS_out.c_str());
  return 0;
}

int CmdStudy() {
  camsonar::StudyCommandOptions o;
  o.spec = FLAGS_spec;
  o.out_dir = FLAGS_out;
  std::error_code ec;
  o.executable = std::filesystem::read_symlink("/proc/self/exe", ec).string();
  if (ec) throw std::runtime_error("cannot find this executable (/proc/self/exe)");
  o.jobs = FLAGS_jobs;
  o.plan = FLAGS_plan;
  o.aggregate = FLAGS_aggregate;
  o.cell = FLAGS_cell;
  return camsonar::RunStudy(o);
}

const std::map<std::string, Command> kCommands = {
    {"simulate",
     {"simulate a run, a measurement log or a sonar calibration sweep",
      "camsonar simulate --scene=indoor|outdoor|indoor-hard|outdoor-hard|FILE --duration_s=N "
      "--seed=N --out=DIR\n"
      "                  [--robot=static|follow [--steer=estimate|truth]]\n"
      "                  [--measurements_only [--truth_motion=...]]\n"
      "                  [--sweep [--sweep_step=M --sweep_repeats=N]]\n"
      "Writes run.yaml, frames.avi, frames.csv, sonar.csv and truth.csv (docs/run-format.md);\n"
      "with --measurements_only run.yaml, measurements.csv and truth.csv; with --sweep run.yaml\n"
      "and sweep.csv. Scenes are described in docs/scenes.md. For calibration studies,\n"
      "--perturb_extrinsics_deg/_m, --perturb_sonar_origin_m, --time_offset_s and\n"
      "--noise_scale_camera/_sonar write run.yaml (and the camera stamps) with those errors\n"
      "while drawing the data with the true\n"
      "values, which go to calibration_truth.yaml. A following robot steers on its own\n"
      "estimate (the front ends and the EKF run live on what is simulated; --config,\n"
      "--tracker_options and --sonar_model set them), or with --steer=truth on the true position.",
      {"scene",
       "duration_s",
       "seed",
       "out",
       "robot",
       "steer",
       "measurements_only",
       "truth_motion",
       "sweep",
       "sweep_step",
       "sweep_repeats",
       "perturb_extrinsics_deg",
       "perturb_extrinsics_m",
       "perturb_sonar_origin_m",
       "time_offset_s",
       "noise_scale_camera",
       "noise_scale_sonar",
       "config",
       "tracker_options",
       "sonar_model",
       "motion",
       "q",
       "gate"},
      CmdSimulate}},
    {"info",
     {"validate a run and print a summary",
      "camsonar info --run=DIR\n"
      "Validates every file of the run as all commands do (exit status 2 and the file and line\n"
      "on the first error), prints duration, rates, gaps, missing echoes and truth, then\n"
      "decodes every frame (a truncated or corrupt video fails here, exit status 2).",
      {"run"},
      CmdInfo}},
    {"import-bag",
     {"import ROS 1 bags (one recording, possibly split) as a run",
      "camsonar import-bag --bag=FILE [--bag=FILE2 ...] --topics=topics.yaml --out=DIR\n"
      "                    [--start=S] [--end=S] [--stamps=header|receive]\n"
      "camsonar import-bag --bag=FILE --list   topics, types, counts and span, like rosbag info\n"
      "topics.yaml names the image topic (Image or CompressedImage), CameraInfo, the tf frames of\n"
      "the robot and the camera, the sonar (one Float64MultiArray of 4 times of flight, or four\n"
      "Range topics), optional truth (PointStamped, PoseStamped or a tf frame), and a run.yaml\n"
      "for what a bag does not hold; docs/rosbag.md, example data/rosbag/topics.yaml. Writes\n"
      "run.yaml, frames (PNG images or an MJPG video), frames.csv, sonar.csv, truth.csv.",
      {"bag", "topics", "out", "list", "start", "end", "stamps"},
      CmdImportBag}},
    {"export-bag",
     {"write a track's estimates (and tracker boxes) as a ROS 1 bag for rviz and rqt_plot",
      "camsonar export-bag --track=DIR --out=FILE.bag [--run=RUN] [--frame_id=base_link]\n"
      "/camsonar/<estimator> (PointStamped), /camsonar/<estimator>/with_covariance\n"
      "(PoseWithCovarianceStamped), /camsonar/tracker/box (RegionOfInterest), /camsonar/tracker\n"
      "(Float64MultiArray u, v, w, h, pce, lost); stamps on the recording's clock when --run\n"
      "names the imported run (its time_zero_s).",
      {"track", "out", "run", "frame_id"},
      CmdExportBag}},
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
      "camsonar track --measurements=FILE [--truth=FILE] [--run_yaml=run.yaml] --out=DIR ...\n"
      "Writes <estimator>.csv (t, x, y, z, var_x, var_y, var_z) and .tum, metrics.json "
      "(per-axis\n"
      "mean absolute error, RMSE, NEES, ratio to the Cramer-Rao bound, gated and late counts,\n"
      "time; the mean absolute error also on the truth's clock: every truth sample against the\n"
      "estimate held at its time), errors.csv (the same, one row per estimator), positions.png\n"
      "and errors.png (+-2 sigma), and the measurement log it fused.\n"
      "A measurement log tracked by ekf and fixed_lag alone streams (memory independent of its\n"
      "length, progress on the terminal; --stream=false holds it in memory); rts and batch need\n"
      "the whole run in memory.",
      {"run",
       "measurements",
       "truth",
       "run_yaml",
       "config",
       "out",
       "estimators",
       "sensors",
       "motion",
       "q",
       "vertical_q_ratio",
       "tracker_options",
       "lag_s",
       "gate",
       "loss",
       "sigma_3d",
       "posture_scale",
       "feet_on_floor",
       "standing_registration_s",
       "sonar_model",
       "stream",
       "calibration"},
      CmdTrack}},
    {"calibrate",
     {"estimate the camera's extrinsics, the camera-sonar time offset and the noise levels",
      "camsonar calibrate --run=DIR --out=DIR [--params=extrinsics,time_offset,noise\n"
      "                   [,sonar_origin]]\n"
      "                   [--truth=use|ignore] [--anchor=auto|initial_box|none]\n"
      "                   [--calibration=FILE] [--config=FILE]\n"
      "camsonar calibrate --measurements=FILE [--run_yaml=run.yaml] --out=DIR ...\n"
      "The extrinsics jointly with the trajectory in the batch problem (self-calibration; with\n"
      "--truth=use against truth.csv), the offset and noise levels by the likelihood of the\n"
      "EKF's innovations; every parameter with its standard deviation (and, on simulated runs\n"
      "with calibration_truth.yaml, its Cramer-Rao bound and error). A parameter the run cannot\n"
      "determine is warned about and held at run.yaml's value. Where the tracker runs on the\n"
      "run's frames, the camera's translation across its axis follows from the initial box\n"
      "(--anchor: the tracker follows the point that box centred). Writes calibration.yaml (for\n"
      "track --calibration=FILE), metrics.json and report.png; docs/calibration.md. The sonar\n"
      "receiver line's position (sonar_origin) only where asked: without the truth it trades\n"
      "with the trajectory and the camera's translation.",
      {"run", "measurements", "run_yaml", "out", "params", "truth", "anchor", "calibration",
       "config", "motion", "q", "vertical_q_ratio", "tracker_options", "sonar_model"},
      CmdCalibrate}},
    {"eval-tracker",
     {"our tracker beside OpenCV's KCF, CSRT and MOSSE on the same frames; metrics.json",
      "camsonar eval-tracker --sequence=DIR --out=DIR [--tracker_options=FILE] "
      "[--prior=truth|estimator|none] [--prior_sigma_px=10]\n"
      "camsonar eval-tracker --sequences=DIR --out=DIR   every sequence folder in DIR, and a "
      "summary\n"
      "camsonar eval-tracker --video=FILE --mot_gt=gt.txt --id=N|--ids=all [--min_frames=50] "
      "--out=DIR\n"
      "   MOTChallenge ground truth (1-based; consider = 0 frames count as occluded); with "
      "several\n"
      "   sequences, OUT/NAME/ per sequence and OUT/summary.csv, summary.json (means per "
      "tracker).\n"
      "Every tracker is scored by the box it reports on each frame (a failed OpenCV update "
      "keeps\n"
      "its last box; ours reports its prediction while lost), from the same rounded first box.\n"
      "DIR is one of our runs (truth.csv) or an OTB sequence (img/0001.jpg..., "
      "groundtruth_rect.txt,\n"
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
      {"sequence", "sequences", "video", "mot_gt", "id", "ids", "min_frames", "init", "out",
       "config", "tracker_options", "prior", "prior_sigma_px", "sonar_model", "max_frames",
       "peers"},
      CmdEvalTracker}},
    {"study",
     {"a grid of runs x sensor sets x options, each simulated and tracked; Table 1 and EKF vs "
      "smoothers",
      "camsonar study --spec=study.yaml --out=DIR [--jobs=N]   run the cells not yet complete\n"
      "camsonar study --spec=study.yaml --out=DIR --plan       one shell command per cell\n"
      "camsonar study --spec=study.yaml --out=DIR --aggregate  tables from the cells present\n"
      "camsonar study --spec=study.yaml --out=DIR --cell=ID    one cell (what a plan line runs)\n"
      "A cell is `camsonar simulate` (once per scene and seed, shared by the cells that need\n"
      "it) and `camsonar track` into DIR/cells/ID; a complete cell is not run again. Writes\n"
      "DIR/table1.md (the paper's Table 1 layout, mean +- sd over seeds, the paper's figures\n"
      "beside; each error as emitted and on the truth's clock, and the paper's pattern on\n"
      "both), DIR/ekf_vs_smoothers.md (paired differences, bootstrap intervals, sign tests),\n"
      "DIR/study.json, boxplots.png, lag_vs_error.png (when lag_s is varied), trajectory.png.\n"
      "Fan out: camsonar study ... --plan | parallel -j8, or a Slurm array\n"
      "(scripts/study-slurm.sh), then --aggregate. Spec format: docs/study.md; example\n"
      "data/studies/table1.yaml. Exit status 1 when a cell failed (each reported with its\n"
      "command and log), 2 on a bad spec or flag.",
      {"spec", "out", "jobs", "plan", "aggregate", "cell"},
      CmdStudy}},
    {"demo",
     {"the main job: simulate the default run when none is given, track it with every estimator",
      "camsonar demo [--run=DIR] [--out=DIR] [--scene=indoor --seed=1 --duration_s=60]\n"
      "Prints each estimator's per-axis error beside the paper's Table 1; writes what track "
      "writes.",
      {"run", "out", "scene", "seed", "duration_s", "robot", "lag_s", "config", "tracker_options",
       "sonar_model"},
      CmdDemo}},
};

void PrintTopHelp() {
  std::printf(
      "camsonar: 3-D tracking of a person around a mobile robot from a monocular camera and an\n"
      "ultrasonic array (Wang et al., \"Real-time 3D Human Tracking for Mobile Robots with\n"
      "Multisensors\").\n\nusage: camsonar COMMAND [--flags]   (camsonar COMMAND --help for its "
      "flags)\n\n"
      "commands:\n");
  for (const auto& [name, c] : kCommands) std::printf("  %-14s %s\n", name.c_str(), c.summary);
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

// The commands that take `flag`, for telling a user where a flag belongs.
std::string CommandsTaking(const std::string& flag) {
  std::string out;
  for (const auto& [name, c] : kCommands)
    for (const char* f : c.flags)
      if (flag == f) out += (out.empty() ? "" : ", ") + name;
  return out;
}

// Sets the command's flags from argv[2...] through gflags' own parser of values, so that a bad
// value, an unknown flag or another command's flag is a message and exit 2 (gflags would exit 1).
// Accepts --name=value, --name value, --bool_flag and --nobool_flag (one or two dashes).
bool ParseFlags(const std::string& command, const Command& c, int argc, char** argv) {
  const std::set<std::string> own(c.flags.begin(), c.flags.end());
  auto fail = [&](const std::string& what) {
    std::fprintf(stderr, "camsonar %s: %s (camsonar %s --help lists its flags)\n", command.c_str(),
                 what.c_str(), command.c_str());
    return false;
  };
  for (int i = 2; i < argc; ++i) {
    std::string a = argv[i];
    if (a.size() < 2 || a[0] != '-') return fail("unexpected argument " + camsonar::Excerpt(a));
    a = a.substr(a[1] == '-' ? 2 : 1);
    const size_t eq = a.find('=');
    std::string name = a.substr(0, eq);
    std::string value = eq == std::string::npos ? "" : a.substr(eq + 1);
    gflags::CommandLineFlagInfo info;
    if (!own.count(name) && eq == std::string::npos && name.rfind("no", 0) == 0 &&
        own.count(name.substr(2)) && gflags::GetCommandLineFlagInfo(name.c_str() + 2, &info) &&
        info.type == "bool") {
      name = name.substr(2);
      value = "false";
    } else if (!own.count(name)) {
      const std::string where = CommandsTaking(name);
      return fail("--" + (where.empty() ? camsonar::Excerpt(name, 40) : name) +
                  (where.empty() ? " is not a flag of camsonar"
                                 : " is not a flag of this command (it is one of " + where + ")"));
    } else if (eq == std::string::npos) {
      gflags::GetCommandLineFlagInfo(name.c_str(), &info);
      if (info.type == "bool") {
        value = "true";
      } else if (i + 1 < argc) {
        value = argv[++i];
      } else {
        return fail("--" + name + " needs a value");
      }
    }
    if (gflags::SetCommandLineOption(name.c_str(), value.c_str()).empty())
      return fail("--" + name + ": " + camsonar::Excerpt(value) + " is not a valid value");
  }
  return true;
}

// Before any work: the output must not replace an input, nor anything camsonar did not write
// (io/output_guard.h). Every path flag the command was given counts as an input.
void CheckOutput(const std::string& command, const Command& c) {
  static const std::set<std::string> kPathFlags = {
      "run",       "sweep_dir",  "measurements",    "truth",
      "run_yaml",  "config",     "tracker_options", "sequence",
      "sequences", "video",      "mot_gt",          "sonar_model",
      "scene",     "bag",        "topics",          "track",
      "spec",      "calibration"};
  bool takes_out = false;
  std::vector<std::string> inputs;
  for (const char* f : c.flags) {
    if (std::string(f) == "out") takes_out = true;
    if (!kPathFlags.count(f)) continue;
    std::string value;
    if (!gflags::GetCommandLineOption(f, &value) || value.empty()) continue;
    inputs.push_back(std::string(f) == "scene" ? ScenePath(value) : value);
  }
  if (!takes_out) return;
  const std::string out = !FLAGS_out.empty()  ? FLAGS_out
                          : command == "demo" ? "out/default-track"
                                              : "";
  if (out.empty()) return;  // the command says --out is required
  if (command == "import-bag") {
    for (const std::string& b : g_bags) inputs.push_back(b);
  }
  if (command == "export-bag") {
    camsonar::CheckOutputTarget(out, inputs, camsonar::OutputKind::kFile, camsonar::IsCamsonarBag);
  } else if (command == "train-sonar") {
    camsonar::CheckOutputTarget(out, inputs, camsonar::OutputKind::kFile, [](const std::string& p) {
      return camsonar::FileStartsWithin(p, "camsonar-sonar-gpr");
    });
  } else {
    camsonar::CheckOutputTarget(out, inputs,
                                command == "contact-sheet" ? camsonar::OutputKind::kFile
                                                           : camsonar::OutputKind::kDirectory);
  }
}

}  // namespace

int main(int argc, char** argv) {
  // OpenCV picks its SIMD code (AVX2, AVX-512, ...) by the CPU it runs on, and those paths round
  // differently: the same run simulated or tracked on another machine gave other bytes, and the
  // closed loop (the robot drives on its estimate) turned last bits into other runs. Its
  // baseline code is the same on every x86-64 machine (docs/scenes.md, "Determinism").
  cv::setUseOptimized(false);
  FLAGS_logtostderr = true;
  google::InitGoogleLogging(argv[0]);
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" ||
      std::string(argv[1]) == "help") {
    PrintTopHelp();
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  const auto it = kCommands.find(name);
  if (it == kCommands.end()) {
    std::fprintf(stderr, "camsonar: unknown command %s (camsonar --help lists them)\n",
                 camsonar::Excerpt(name).c_str());
    return 2;
  }
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h" || a == "-help") {
      PrintCommandHelp(name, it->second);
      return 0;
    }
    g_command_line += (g_command_line.empty() ? "camsonar " + name + " " : " ") + a;
    if (a.rfind("--bag=", 0) == 0) g_bags.push_back(a.substr(6));
    if ((a == "--bag" || a == "-bag") && i + 1 < argc) g_bags.push_back(argv[i + 1]);
  }
  if (g_command_line.empty()) g_command_line = "camsonar " + name;
  if (!ParseFlags(name, it->second, argc, argv)) return 2;
  try {
    CheckOutput(name, it->second);
    return it->second.run();
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the file system refuses (a symbolic-link loop, no permission): bad input.
    std::fprintf(stderr, "camsonar %s: error: %s: %s\n", name.c_str(), e.path1().c_str(),
                 e.code().message().c_str());
    return 2;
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
