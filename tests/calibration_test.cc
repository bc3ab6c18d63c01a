// Calibration: recovery of injected extrinsics, offset and noise levels on short exact-model runs
// (tolerances from the reported bound), the observability warnings, the calibration file, and
// the CLI against bad input.
#include "estimator/calibration.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "io/calibration_file.h"
#include "io/csv.h"
#include "io/input_error.h"
#include "io/run.h"
#include "models/box_model.h"
#include "sim/scene.h"
#include "sim/simulate.h"
#include "tests/test_util.h"

namespace camsonar {
namespace {

namespace fs = std::filesystem;
using testing::ReadText;
using testing::RunShell;
using testing::TempDir;
using testing::WriteText;

std::string Cli(const std::string& args) { return std::string(CAMSONAR_BINARY) + " " + args; }

// A measurements-only random-walk run with errors injected into run.yaml.
// `sonar_origin_m`: the receivers written that far off too.
std::string SimulatePerturbed(const TempDir& dir, uint64_t seed, double duration_s = 60,
                              double sonar_origin_m = 0) {
  SimulateOptions o;
  o.mode = SimulationMode::kMeasurementsOnly;
  o.truth_motion = TruthMotion::kRandomWalk;
  o.duration_s = duration_s;
  o.seed = seed;
  o.perturb_extrinsics_deg = 3;
  o.perturb_extrinsics_m = 0.1;
  o.time_offset_s = 0.06;
  o.noise_scale_camera = 1.8;
  o.noise_scale_sonar = 0.6;
  o.perturb_sonar_origin_m = sonar_origin_m;
  const std::string out = dir.File("run" + std::to_string(seed));
  Simulate(LoadScene(std::string(CAMSONAR_DATA_DIR) + "/scenes/indoor.yaml"), o, out);
  return out;
}

CalibrationVector TrueValues(const std::string& run_dir, const RunConfig& config) {
  const CalibrationFile t = ReadCalibrationFile(run_dir + "/calibration_truth.yaml");
  return CalibrationVectorOf(config, t.R_cam_robot, t.t_cam_robot, t.time_offset_s, t.q,
                             t.camera_scale, t.sonar_scale,
                             t.has_receivers ? &t.receivers : nullptr);
}

// A perturbed run with its true values: as a calibration file, a parameter vector, and its
// config with the true extrinsics.
struct PerturbedRun {
  explicit PerturbedRun(uint64_t seed)
      : run_dir(SimulatePerturbed(dir, seed)),
        run(LoadRun(run_dir)),
        t(ReadCalibrationFile(run_dir + "/calibration_truth.yaml")),
        truth(TrueValues(run_dir, run.config)),
        true_config(run.config) {
    true_config.camera.R_cam_robot = t.R_cam_robot;
    true_config.camera.t_cam_robot = t.t_cam_robot;
  }
  TempDir dir;
  std::string run_dir;
  camsonar::Run run;
  CalibrationFile t;
  CalibrationVector truth;
  RunConfig true_config;
};

// Every estimated parameter within 4 of its Cramer-Rao standard deviations of the truth, and
// the reported deviation within a factor 1.5 of the bound.
void ExpectWithinBounds(const CalibrationResult& r, const CalibrationVector& truth) {
  for (int i = 0; i < kNumCalibrationParameters; ++i) {
    if (!r.estimated[i] || r.held[i]) continue;
    ASSERT_TRUE(std::isfinite(r.bound(i))) << CalibrationParameterName(i);
    EXPECT_LE(std::abs(r.value(i) - truth(i)), 4 * r.bound(i))
        << CalibrationParameterName(i) << ": " << r.value(i) << " against " << truth(i)
        << ", bound " << r.bound(i);
    EXPECT_GT(r.std_dev(i), r.bound(i) / 1.5) << CalibrationParameterName(i);
    EXPECT_LT(r.std_dev(i), r.bound(i) * 1.5) << CalibrationParameterName(i);
  }
}

TEST(Calibration, RecoversInjectedErrorsAgainstTheTruth) {
  TempDir dir;
  const std::string run_dir = SimulatePerturbed(dir, 4);
  const camsonar::Run run = LoadRun(run_dir);
  const CalibrationVector truth = TrueValues(run_dir, run.config);
  CalibrationOptions o;
  o.use_truth = true;
  const CalibrationResult r = Calibrate(run.measurements, run.config, run.truth, o, &truth);
  for (int i = 0; i < kNumCalibrationParameters; ++i) {
    // The receiver line's origin only where asked.
    EXPECT_EQ(r.estimated[i], i < kSonarOriginX) << CalibrationParameterName(i);
    EXPECT_FALSE(r.held[i]) << CalibrationParameterName(i);
  }
  EXPECT_TRUE(r.warnings.empty());
  ExpectWithinBounds(r, truth);
  // The injected errors were far larger than what is left.
  EXPECT_GT(truth.segment<3>(kRotX).norm(), 20 * (r.value - truth).segment<3>(kRotX).norm());
  EXPECT_GT(std::abs(truth(kTimeOffset)), 20 * std::abs(r.value(kTimeOffset) - truth(kTimeOffset)));
  EXPECT_GT(r.log_likelihood, r.log_likelihood_before);
}

// The receiver line's origin, asked for (--params=sonar_origin): with the truth it is recovered
// within its bounds with every other parameter; without the truth a shift of the sonar's frame
// is one of the trajectory and of the camera's translation together, and it is held.
TEST(Calibration, RecoversTheReceiverLineWithTheTruthAndHoldsItWithout) {
  TempDir dir;
  const std::string run_dir = SimulatePerturbed(dir, 9, 60, 0.1);
  const camsonar::Run run = LoadRun(run_dir);
  const CalibrationFile t = ReadCalibrationFile(run_dir + "/calibration_truth.yaml");
  ASSERT_TRUE(t.has_receivers);
  SonarArray true_sonar = run.config.sonar;
  true_sonar.receivers = t.receivers;
  const Eigen::Vector3d true_origin = true_sonar.Origin();
  EXPECT_NEAR((true_origin - run.config.sonar.Origin()).norm(), 0.1, 1e-9);
  const CalibrationVector truth = TrueValues(run_dir, run.config);
  CalibrationOptions o;
  o.sonar_origin = true;
  o.use_truth = true;
  const CalibrationResult r = Calibrate(run.measurements, run.config, run.truth, o, &truth);
  for (int i = kSonarOriginX; i <= kSonarOriginZ; ++i) {
    EXPECT_TRUE(r.estimated[i] && !r.held[i]) << CalibrationParameterName(i);
  }
  ExpectWithinBounds(r, truth);
  SonarArray found = run.config.sonar;
  found.receivers = r.receivers;
  EXPECT_LT((found.Origin() - true_origin).norm(), 0.01);
  o.use_truth = false;
  const CalibrationResult w = Calibrate(run.measurements, run.config, {}, o, &truth);
  int held = 0;
  for (int i = kSonarOriginX; i <= kSonarOriginZ; ++i) held += w.held[i];
  EXPECT_GE(held, 1);
  bool warned = false;
  for (const std::string& s : w.warnings) warned = warned || s.find("sonar_origin_") == 0;
  EXPECT_TRUE(warned);
}

// A random walk (q = 0.25 per axis) kept 2-8 m ahead, within +-19 degrees and with the pod
// within a band of heights 0.7 m below to 0.5 m above the receiver line, by turning a step back
// (its length kept, so q is still the walk's), measured with the true camera and the stated
// noise and offset as SimulatePerturbed's run would be. `persistence`: the camera's noise an
// AR(1) with that coefficient from frame to frame (its variance unchanged), like a tracker's.
// `camera_point`: the camera sees that point instead of the pod (robot frame, from the pod).
// `sonar_phase_s`: the sonar readings' time after each fifth frame.
std::vector<Measurement> WalkInABand(const RunConfig& true_config, double duration_s,
                                     double time_offset_s, double camera_scale, double sonar_scale,
                                     uint32_t seed, double persistence = 0,
                                     std::vector<TruthSample>* truth = nullptr,
                                     const Eigen::Vector3d& camera_point = Eigen::Vector3d::Zero(),
                                     double sonar_phase_s = 0.013) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  // Camera frames at 25 Hz, sonar readings at 5 Hz between them (true times).
  std::vector<std::pair<double, Sensor>> events;
  for (int k = 0; k * 0.04 < duration_s; ++k) events.emplace_back(k * 0.04, Sensor::kCamera);
  for (int k = 0; k * 0.2 + sonar_phase_s < duration_s; ++k)
    events.emplace_back(k * 0.2 + sonar_phase_s, Sensor::kSonar);
  std::sort(events.begin(), events.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Measurement> out;
  Eigen::Vector3d p = true_config.initial_position;
  p.z() = std::clamp(p.z(), -0.7, 0.5);
  const double q = 0.25;
  double t_prev = 0;
  Eigen::Vector2d camera_noise(normal(rng), normal(rng));
  for (const auto& [t, sensor] : events) {
    const double dt = t - t_prev;
    t_prev = t;
    const double dx = std::sqrt(q * dt) * normal(rng), dy = std::sqrt(q * dt) * normal(rng),
                 dz = std::sqrt(q * dt) * normal(rng);
    p.x() += (p.x() + dx < 2 || p.x() + dx > 8) ? -dx : dx;
    p.y() += std::abs(p.y() + dy) > 0.35 * p.x() ? -dy : dy;
    p.z() += (p.z() + dz < -0.7 || p.z() + dz > 0.5) ? -dz : dz;
    if (truth) {
      TruthSample sample;
      sample.t = t;
      sample.position = p;
      truth->push_back(sample);
    }
    const double n0 = normal(rng), n1 = normal(rng);
    Measurement m;
    m.sensor = sensor;
    if (sensor == Sensor::kCamera) {
      Eigen::Vector2d uv;
      if (!ProjectToPixel(true_config.camera, Eigen::Vector3d(p + camera_point), &uv)) continue;
      m.t = m.arrival_t = t + time_offset_s;
      camera_noise = persistence * camera_noise +
                     std::sqrt(1 - persistence * persistence) * Eigen::Vector2d(n0, n1);
      m.z = uv + 3.0 * std::sqrt(camera_scale) * camera_noise;
      m.covariance = 9 * Eigen::Matrix2d::Identity();
    } else {
      m.t = m.arrival_t = t;
      m.z = SonarMeasurementModel<double>(p - true_config.sonar.Origin()) +
            0.05 * std::sqrt(sonar_scale) * Eigen::Vector2d(n0, n1);
      m.covariance = 0.0025 * Eigen::Matrix2d::Identity();
    }
    out.push_back(m);
  }
  return out;
}

TEST(Calibration, SelfCalibratesWithoutTruthAndHoldsWhatTheRunCannotSay) {
  const PerturbedRun p(5);
  const std::vector<Measurement> log =
      WalkInABand(p.true_config, 60, p.t.time_offset_s, p.t.camera_scale, p.t.sonar_scale, 5);
  const CalibrationResult r = Calibrate(log, p.run.config, {}, CalibrationOptions(), &p.truth);
  ExpectWithinBounds(r, p.truth);
  // The pod's height stays within a band and the sonar says almost nothing of it, so the
  // camera's pitch (about its x axis) trades with the height: held at run.yaml's value, with a
  // warning. (On SimulatePerturbed's own walk, whose pod goes up and down the whole image, the
  // pitch is borderline: posterior sd 0.49 of the prior's on seed 5.)
  EXPECT_TRUE(r.held[kRotX]);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("rotation_x: not determined by this run"), std::string::npos)
      << r.warnings[0];
  EXPECT_EQ(r.value(kRotX), 0);
}

// The reported deviations stay honest where the model is wrong (the sandwich), where the
// information alone would be over-confident; with the model right the two agree.
TEST(Calibration, DeviationsGrowWhereTheModelIsWrong) {
  const PerturbedRun p(7);
  CalibrationOptions o;  // the extrinsics only: no offset, the logged covariances as they say
  o.time_offset = o.q = o.camera_scale = o.sonar_scale = false;
  auto ratios = [&](const CalibrationResult& r, double lo, double hi) {
    for (int i = kRotX; i <= kTransZ; ++i) {
      if (!r.estimated[i] || r.held[i]) continue;
      const double ratio = r.std_dev(i) / r.white_std_dev(i);
      EXPECT_GE(ratio, lo) << CalibrationParameterName(i);
      EXPECT_LE(ratio, hi) << CalibrationParameterName(i);
      EXPECT_LE(std::abs(r.value(i) - p.truth(i)), 4 * r.std_dev(i)) << CalibrationParameterName(i);
    }
  };
  {  // The model right: independent errors with the logged covariance.
    const auto log = WalkInABand(p.true_config, 60, 0.0, 1.0, 1.0, 7);
    ratios(Calibrate(log, p.run.config, {}, o, &p.truth), 1.0, 1.25);
  }
  {  // The camera's clock 60 ms ahead, not estimated: the information is over-confident.
    const auto log = WalkInABand(p.true_config, 60, 0.06, 1.0, 1.0, 7);
    ratios(Calibrate(log, p.run.config, {}, o, &p.truth), 1.3, 10);
  }
  {  // Against the truth, camera errors that persist from frame to frame as a tracker's do
     // (AR(1), coefficient 0.95, the logged variance): far fewer independent ones than frames.
    std::vector<TruthSample> walk;
    const auto log = WalkInABand(p.true_config, 60, 0.0, 1.0, 1.0, 7, 0.95, &walk);
    CalibrationOptions with_truth = o;
    with_truth.use_truth = true;
    const CalibrationResult r = Calibrate(log, p.run.config, walk, with_truth, &p.truth);
    EXPECT_GT(r.hac_lags, 10);
    ratios(r, 2.0, 20);
  }
}

// Camera and sonar stamps that coincide at the offset's value, as a simulator's or a driver's
// on one clock grid do: each coincident pair is fused in one order on one side of that value
// and in the other on the other side, and the likelihood has a kink there. The offset's
// information is that of the smooth likelihood either side, about that of a run whose stamps
// do not coincide, not one that reads the re-ordering as a slope (on the rendered indoor 5 the
// calibration stopped at such a kink with a deviation of 0.09 ms, against 4.9 ms with the
// filter's decisions held).
TEST(Calibration, TheOffsetsBoundIgnoresStampsThatCoincide) {
  const PerturbedRun p(8);
  CalibrationOptions o;
  o.extrinsics = o.q = o.camera_scale = o.sonar_scale = false;
  auto bound = [&](double sonar_phase_s) {
    const std::vector<Measurement> log =
        WalkInABand(p.true_config, 60, p.t.time_offset_s, 1.0, 1.0, 8, 0, nullptr,
                    Eigen::Vector3d::Zero(), sonar_phase_s);
    const CalibrationResult r = Calibrate(log, p.true_config, {}, o, &p.truth);
    EXPECT_TRUE(r.estimated[kTimeOffset] && !r.held[kTimeOffset]);
    EXPECT_LE(std::abs(r.value(kTimeOffset) - p.truth(kTimeOffset)), 4 * r.std_dev(kTimeOffset));
    return r.bound(kTimeOffset);
  };
  // The two differ for real (measured: 1.03 ms coincident, 1.40 ms apart; a sonar reading fused
  // at a frame's own time says more about the offset); reading the re-ordering as a slope gave
  // 0.002 ms.
  const double apart = bound(0.013), coincident = bound(0.0);
  EXPECT_GT(coincident, apart / 2);
  EXPECT_LT(coincident, apart * 2);
}

// A tracker started on the box run.yaml's (wrong) extrinsics project follows the body point at
// that box's centre, not the pod: its measurements are the true camera's of a point a fixed
// offset across the true camera's axis from the pod. With the initial box's anchor the
// rotation, the depth and the offset are recovered within their bounds, and the translation
// across the axis is the one that point implies, so that the calibration describes what the
// tracker saw and, started again with it, the tracker starts on the same point.
TEST(Calibration, TheInitialBoxAnchorsATrackersLockPoint) {
  const PerturbedRun p(8);
  const Eigen::Vector3d p0 = p.run.config.initial_position;
  // The point at the initial position's depth in the true camera that appears at the centre of
  // the initial box run.yaml's extrinsics give (no distortion in this camera).
  const auto box = BoxFromPodPosition(p.run.config.camera, p0, p.run.config.person_height_m);
  ASSERT_TRUE(box);
  const CameraModel& cam = p.run.config.camera;
  const Eigen::Vector3d c_true = RobotToCamera(p.true_config.camera, p0);
  const Eigen::Vector3d lock_cam(c_true.z() * (box->u - cam.cx) / cam.fx,
                                 c_true.z() * (box->v - cam.cy) / cam.fy, c_true.z());
  const Eigen::Vector3d lock = p.t.R_cam_robot.transpose() * (lock_cam - c_true);
  ASSERT_GT(lock.norm(), 0.1) << "the injected error should move the lock point";
  // The extrinsics and the offset (the noise levels as logged: their recovery is tested above).
  const std::vector<Measurement> log =
      WalkInABand(p.true_config, 60, p.t.time_offset_s, 1.0, 1.0, 8, 0, nullptr, lock);
  CalibrationOptions o;
  o.q = o.camera_scale = o.sonar_scale = false;
  o.anchor_initial_box = true;
  const CalibrationResult r = Calibrate(log, p.run.config, {}, o, &p.truth);
  EXPECT_TRUE(r.anchored[kTransX] && r.anchored[kTransY]);
  EXPECT_FALSE(r.estimated[kTransX] || r.estimated[kTransY]);
  ExpectWithinBounds(r, p.truth);
  // The corrected camera sees the initial position at the initial box's centre.
  CameraModel corrected = cam;
  corrected.R_cam_robot = r.R_cam_robot;
  corrected.t_cam_robot = r.t_cam_robot;
  Eigen::Vector2d uv;
  ASSERT_TRUE(ProjectToPixel(corrected, p0, &uv));
  EXPECT_LT((uv - Eigen::Vector2d(box->u, box->v)).norm(), 1e-6);
  // The translation the anchor implies at the true rotation and depth is the true one moved by
  // the lock point's offset, and the estimate lies within its derived deviations of it (those
  // include a held rotation's prior: on this walk the pitch is held and the translation down
  // is as uncertain as it leaves it; across, the deviation is centimetres).
  ASSERT_TRUE(r.t_cam_robot_anchored_truth.allFinite());
  EXPECT_LT(r.std_dev(kTransX), 0.05);
  EXPECT_LT((r.t_cam_robot_anchored_truth - p.t.t_cam_robot - (lock_cam - c_true)).norm(), 1e-9);
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(std::isfinite(r.std_dev(kTransX + i)));
    EXPECT_LE(std::abs(r.t_cam_robot(i) - r.t_cam_robot_anchored_truth(i)),
              4 * r.std_dev(kTransX + i))
        << i;
  }
}

TEST(Calibration, WarnsOnARunWithoutLateralMotionAndOnACameraOnlyRunForTheOffset) {
  TempDir dir;
  const std::string run_dir = SimulatePerturbed(dir, 6, 30);
  const camsonar::Run run = LoadRun(run_dir);
  // The person standing still at one place: the measurements of a single position.
  std::vector<Measurement> still;
  const Eigen::Vector3d p(3.0, 0.2, 0.05);
  const CameraModel& cam = run.config.camera;
  for (int k = 0; k < 300; ++k) {
    Measurement m;
    m.t = m.arrival_t = 0.1 * k;
    if (k % 5 == 0) {
      m.sensor = Sensor::kSonar;
      m.z = SonarMeasurementModel<double>(p - run.config.sonar.Origin());
      m.covariance = 0.01 * Eigen::Matrix2d::Identity();
    } else {
      m.sensor = Sensor::kCamera;
      Eigen::Vector2d uv;
      ASSERT_TRUE(ProjectToPixel(cam, p, &uv));
      m.z = uv;
      m.covariance = 4 * Eigen::Matrix2d::Identity();
    }
    still.push_back(m);
  }
  RunConfig config = run.config;
  config.initial_position = p;
  CalibrationOptions only_extrinsics;
  only_extrinsics.time_offset = only_extrinsics.q = only_extrinsics.camera_scale =
      only_extrinsics.sonar_scale = false;
  const CalibrationResult r = Calibrate(still, config, {}, only_extrinsics);
  int held = 0;
  for (int i = kRotX; i <= kTransZ; ++i) held += r.held[i];
  EXPECT_GE(held, 3) << "one position cannot fix six extrinsic parameters";
  EXPECT_GE(r.warnings.size(), 3u);
  // Camera only: no second clock.
  std::vector<Measurement> camera_only;
  for (const Measurement& m : run.measurements)
    if (m.sensor == Sensor::kCamera) camera_only.push_back(m);
  CalibrationOptions offset_only;
  offset_only.extrinsics = offset_only.q = offset_only.camera_scale = offset_only.sonar_scale =
      false;
  const CalibrationResult c = Calibrate(camera_only, run.config, {}, offset_only);
  EXPECT_FALSE(c.estimated[kTimeOffset]);
  ASSERT_FALSE(c.warnings.empty());
  EXPECT_NE(c.warnings[0].find("time_offset: the run has only camera measurements"),
            std::string::npos)
      << c.warnings[0];
  // Too short to calibrate.
  std::vector<Measurement> few(still.begin(), still.begin() + 10);
  EXPECT_THROW(Calibrate(few, config, {}, only_extrinsics), std::invalid_argument);
}

TEST(CalibrationFile, RoundTripAndApply) {
  TempDir dir;
  CalibrationFile c;
  c.has_extrinsics = true;
  c.R_cam_robot = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  c.t_cam_robot = Eigen::Vector3d(0.01, -0.2, 0.3);
  c.has_time_offset = true;
  c.time_offset_s = 0.042;
  c.q = 0.3;
  c.has_scales = true;
  c.camera_scale = 1.5;
  c.sonar_scale = 0.7;
  c.has_receivers = true;
  for (int i = 0; i < kNumReceivers; ++i)
    c.receivers[i] = Eigen::Vector3d(0.05, -0.3 + 0.2 * i, 0.8);
  WriteCalibrationFile(c, dir.File("c.yaml"));
  const CalibrationFile d = ReadCalibrationFile(dir.File("c.yaml"));
  EXPECT_TRUE(d.has_extrinsics && d.has_time_offset && d.has_scales);
  EXPECT_LT((d.R_cam_robot - c.R_cam_robot).norm(), 1e-12);
  EXPECT_LT((d.t_cam_robot - c.t_cam_robot).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(d.time_offset_s, 0.042);
  EXPECT_DOUBLE_EQ(d.q, 0.3);
  EXPECT_DOUBLE_EQ(d.camera_scale, 1.5);
  EXPECT_DOUBLE_EQ(d.sonar_scale, 0.7);
  ASSERT_TRUE(d.has_receivers);
  for (int i = 0; i < kNumReceivers; ++i)
    EXPECT_LT((d.receivers[i] - c.receivers[i]).norm(), 1e-12);
  RunConfig config;
  std::vector<Measurement> log(2);
  log[0].sensor = Sensor::kSonar;
  log[0].t = log[0].arrival_t = 1.0;
  log[0].covariance = Eigen::Matrix2d::Identity();
  log[1].sensor = Sensor::kCamera;
  log[1].t = log[1].arrival_t = 1.02;  // taken at sonar time 0.978: before the sonar's
  log[1].covariance = Eigen::Matrix2d::Identity();
  ApplyCalibration(d, &config, &log);
  EXPECT_LT((config.camera.R_cam_robot - c.R_cam_robot).norm(), 1e-12);
  EXPECT_LT((config.sonar.Origin() - Eigen::Vector3d(0.05, 0, 0.8)).norm(), 1e-12);
  EXPECT_EQ(log[0].sensor, Sensor::kCamera);
  EXPECT_NEAR(log[0].t, 0.978, 1e-12);
  EXPECT_DOUBLE_EQ(log[0].covariance(0, 0), 1.5);
  EXPECT_DOUBLE_EQ(log[1].covariance(0, 0), 0.7);
  // Bad files: file and field named.
  const std::string head = "%YAML:1.0\nformat: camsonar-calibration\n";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {head + "camera:\n  R_cam_robot: [1, 0, 0, 0, 1, 0, 0, 0.5, 1]\n  t_cam_robot: [0, 0, 0]\n",
       "is not a rotation"},
      {head + "camera:\n  R_cam_robot: [1, 0, 0, 0, 1, 0, 0, 0, -1]\n  t_cam_robot: [0, 0, 0]\n",
       "is not a rotation"},
      {head + "time_ofset_s: 0.1\n", "'time_ofset_s': unknown field"},
      {head + "noise:\n  camera_scal: 2\n", "'noise.camera_scal': unknown field"},
      {head + "noise:\n  camera_scale: -2\n", "out of range"},
      {"%YAML:1.0\ntime_offset_s: 0.1\n", "field 'format'"},
      {head + "sonar:\n  receivers: [0, -0.3, 0.8, 0, -0.1, 0.8, 0, 0.1, 0.9, 0, 0.3, 0.8]\n",
       "one line parallel to the robot's y axis"},
      {head + "sonar:\n  receivers: [0, -0.3, 0.8, 0, -0.1, 0.8]\n", "a list of 12 numbers"},
      {head + "sonar:\n  receiver: [0, 0, 0]\n", "'sonar.receiver': unknown field"},
  };
  for (size_t i = 0; i < bad.size(); ++i) {
    const std::string p = dir.File("bad" + std::to_string(i) + ".yaml");
    WriteText(p, bad[i].first);
    try {
      ReadCalibrationFile(p);
      ADD_FAILURE() << "accepted: " << bad[i].first;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(bad[i].second), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
    }
  }
}

// The EKF's mean absolute error summed over axes, from a track output's errors.csv.
double EkfError(const std::string& dir) {
  const std::vector<std::string> h = {
      "estimator", "evaluated",     "mae_x",       "mae_y",        "mae_z",        "rmse_x",
      "rmse_y",    "rmse_z",        "nees",        "crlb_ratio_x", "crlb_ratio_y", "crlb_ratio_z",
      "time_s",    "clock_samples", "clock_mae_x", "clock_mae_y",  "clock_mae_z"};
  for (const CsvRow& row : ReadCsv(dir + "/errors.csv", h))
    if (row.fields[0] == "ekf")
      return ParseCsvNumber(dir, row, 2, h) + ParseCsvNumber(dir, row, 3, h) +
             ParseCsvNumber(dir, row, 4, h);
  return std::nan("");
}

TEST(CalibrateCli, CalibrationLowersTracksErrorAndBadInputExitsTwo) {
  TempDir dir;
  const std::string run = SimulatePerturbed(dir, 7);
  testing::ShellResult r = RunShell(Cli("calibrate --run=" + run + " --out=" + dir.File("cal")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("time_offset"), std::string::npos) << r.output;
  for (const char* f : {"calibration.yaml", "metrics.json", "report.png"})
    EXPECT_TRUE(fs::exists(dir.File("cal") + "/" + f)) << f;
  const std::string metrics = ReadText(dir.File("cal/metrics.json"));
  EXPECT_NE(metrics.find("\"crlb\""), std::string::npos);
  EXPECT_NE(metrics.find("\"rotation_deg\""), std::string::npos);
  r = RunShell(Cli("track --run=" + run + " --estimators=ekf --out=" + dir.File("t0")));
  ASSERT_EQ(r.status, 0) << r.output;
  r = RunShell(Cli("track --run=" + run + " --estimators=ekf --calibration=" +
                   dir.File("cal/calibration.yaml") + " --out=" + dir.File("t1")));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_LT(EkfError(dir.File("t1")), EkfError(dir.File("t0")));

  // Bad input: exit 2, the reason named, nothing written.
  WriteText(dir.File("bad.yaml"),
            "%YAML:1.0\nformat: camsonar-calibration\ncamera:\n  R_cam_robot: [1, 0, 0, 0, 1, 0, "
            "0, 0.5, 1]\n  t_cam_robot: [0, 0, 0]\n");
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"calibrate --run=" + run + " --params=extrinsics,focal --out=" + dir.File("x"),
       "'focal' is not a parameter"},
      {"calibrate --run=" + run + " --truth=maybe --out=" + dir.File("x"), "use or ignore"},
      {"calibrate --run=" + run + " --anchor=feet --out=" + dir.File("x"),
       "auto, initial_box or none"},
      {"calibrate --run=" + run + " --calibration=" + dir.File("bad.yaml") +
           " --out=" + dir.File("x"),
       "is not a rotation"},
      {"track --run=" + run + " --calibration=" + dir.File("bad.yaml") + " --out=" + dir.File("x"),
       "is not a rotation"},
      {"calibrate --out=" + dir.File("x"), "exactly one of --run and --measurements"},
  };
  for (const auto& [args, message] : bad) {
    r = RunShell(Cli(args));
    EXPECT_EQ(r.status, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << "\n" << r.output;
    EXPECT_FALSE(fs::exists(dir.File("x"))) << args;
  }
  // A run too short to calibrate.
  r = RunShell(Cli("simulate --measurements_only --duration_s=2 --out=" + dir.File("short")));
  ASSERT_EQ(r.status, 0) << r.output;
  r = RunShell(Cli("calibrate --run=" + dir.File("short") + " --out=" + dir.File("x")));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("too short to calibrate"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir.File("x")));
}

}  // namespace
}  // namespace camsonar
