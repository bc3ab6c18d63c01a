#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <sstream>

#include "io/input_error.h"
#include "io/run.h"
#include "sim/render.h"
#include "sim/simulate.h"
#include "sim/sonar_sim.h"
#include "sim/world.h"
#include "tests/test_util.h"

namespace camsonar {
namespace {

using testing::ReadText;
using testing::TempDir;
using testing::WriteText;

Scene SceneNamed(const std::string& name) {
  return LoadScene(std::string(CAMSONAR_DATA_DIR) + "/scenes/" + name + ".yaml");
}

TEST(Simulator, SameSeedGivesByteIdenticalCsv) {
  const Scene scene = SceneNamed("indoor");
  TempDir dir;
  SimulateOptions o;
  o.duration_s = 3;
  o.seed = 7;
  Simulate(scene, o, dir.File("a"));
  Simulate(scene, o, dir.File("b"));
  for (const char* f : {"frames.csv", "sonar.csv", "truth.csv", "run.yaml"}) {
    EXPECT_EQ(ReadText(dir.File("a/") + f), ReadText(dir.File("b/") + f)) << f;
    EXPECT_FALSE(ReadText(dir.File("a/") + f).empty()) << f;
  }
  o.seed = 8;
  Simulate(scene, o, dir.File("c"));
  EXPECT_NE(ReadText(dir.File("a/truth.csv")), ReadText(dir.File("c/truth.csv")));
  EXPECT_NE(ReadText(dir.File("a/sonar.csv")), ReadText(dir.File("c/sonar.csv")));

  o.mode = SimulationMode::kMeasurementsOnly;
  o.truth_motion = TruthMotion::kRandomWalk;
  o.duration_s = 20;
  Simulate(scene, o, dir.File("m1"));
  Simulate(scene, o, dir.File("m2"));
  EXPECT_EQ(ReadText(dir.File("m1/measurements.csv")), ReadText(dir.File("m2/measurements.csv")));
  EXPECT_EQ(ReadText(dir.File("m1/truth.csv")), ReadText(dir.File("m2/truth.csv")));
}

// A stand-in for the robot's estimate: records what the loop shows it and answers with a fixed
// target (or none).
class ScriptedSteering : public ClosedLoopSteering {
 public:
  explicit ScriptedSteering(std::optional<Target> target) : target_(target) {}
  void Start(const RunConfig& c) override { started_ = c.camera.width > 0; }
  void OnFrame(double t, const cv::Mat& frame) override {
    EXPECT_GE(t, last_t_);
    EXPECT_FALSE(frame.empty());
    last_t_ = t;
    ++frames_;
  }
  void OnSonar(const SonarReading& r) override {
    EXPECT_GE(r.t, last_t_);
    last_t_ = r.t;
    ++readings_;
  }
  std::optional<Target> TargetAt(double) override { return target_; }
  std::optional<Target> target_;
  bool started_ = false;
  int frames_ = 0, readings_ = 0;
  double last_t_ = -1;
};

std::vector<std::vector<double>> TruthColumns(const std::string& path) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(ReadText(path));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    for (int k = 0; k < 4 && std::getline(ss, cell, ','); ++k) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

// 2.5 s of a static robot's run without video: the closed-loop tests' baseline and options.
SimulateOptions ShortLoopRunOptions() {
  SimulateOptions o;
  o.duration_s = 2.5;
  o.seed = 4;
  o.write_video = false;
  return o;
}

TEST(Simulator, TheFollowingRobotSteersOnWhatItsEstimateSays) {
  Scene scene = SceneNamed("indoor");
  scene.clutter_props = 2;
  scene.search_rate_rps = 0;  // a lost robot stands (the search is the test below)
  TempDir dir;
  SimulateOptions o = ShortLoopRunOptions();
  Simulate(scene, o, dir.File("static"));
  // An estimate that never comes: the following robot stays where it is, and the person's walk
  // (relative to the robot) is the static robot's.
  o.follow_robot = true;
  ScriptedSteering none(std::nullopt);
  o.steering = &none;
  const SimulationSummary s = Simulate(scene, o, dir.File("stopped"));
  EXPECT_TRUE(none.started_);
  EXPECT_EQ(none.frames_, s.frames);
  EXPECT_EQ(none.readings_, s.sonar_readings);
  EXPECT_EQ(TruthColumns(dir.File("static/truth.csv")),
            TruthColumns(dir.File("stopped/truth.csv")));
  // One that says the person is 6 m straight ahead: the robot drives forward at the
  // controller's speed, and the person, walking as before in the world (until a new waypoint,
  // drawn around the moved robot), comes nearer.
  ScriptedSteering ahead(ClosedLoopSteering::Target{Eigen::Vector3d(6, 0, 0), true});
  o.steering = &ahead;
  Simulate(scene, o, dir.File("ahead"));
  const auto a = TruthColumns(dir.File("stopped/truth.csv")),
             b = TruthColumns(dir.File("ahead/truth.csv"));
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 10u);
  const double v = std::min(scene.follow_k_linear * 3.0, scene.follow_max_linear_mps);
  for (size_t i = 0; i < a.size(); i += a.size() / 10) {
    const double t = a[i][0];
    if (t < 0.5) continue;
    // While nothing pushes the person (the robot stays 1.5 m off), the range falls by v t.
    if (b[i][1] > scene.range_min_m + 0.2) {
      EXPECT_NEAR(a[i][1] - b[i][1], v * t, 0.05 + 0.02 * t) << t;
    }
    EXPECT_NEAR(a[i][2], b[i][2], 0.05 + 0.02 * t) << t;  // no turning
  }
  // Not confident of a target off to the left: the robot turns toward it without driving, so
  // the person (ahead, at first) swings right in its frame while the range holds.
  ScriptedSteering unsure(ClosedLoopSteering::Target{Eigen::Vector3d(2, 2, 0), false});
  o.steering = &unsure;
  Simulate(scene, o, dir.File("unsure"));
  const auto c = TruthColumns(dir.File("unsure/truth.csv"));
  ASSERT_EQ(c.size(), a.size());
  const size_t late = c.size() * 3 / 4;
  EXPECT_NEAR(std::hypot(c[late][1], c[late][2]), std::hypot(a[late][1], a[late][2]), 0.05);
  EXPECT_LT(c[late][2], a[late][2] - 0.5);
  // The true position, steered on by the plan (no steering given), is another run again.
  o.steering = nullptr;
  Simulate(scene, o, dir.File("truth"));
  EXPECT_NE(ReadText(dir.File("truth/truth.csv")), ReadText(dir.File("stopped/truth.csv")));
}

TEST(EstimateFollower, FollowsTurnsToADoubtfulTargetAndSearchesWhenLost) {
  Scene scene = SceneNamed("indoor");
  scene.search_after_s = 2.0;
  scene.search_rate_rps = 0.6;
  EstimateFollower follower(scene);
  using Target = ClosedLoopSteering::Target;
  const Target right{Eigen::Vector3d(4, -1, 0), true}, doubt_left{Eigen::Vector3d(3, 2, 0), false};
  auto expect = [](const RobotCommand& got, const RobotCommand& want, double t) {
    EXPECT_DOUBLE_EQ(got.v, want.v) << t;
    EXPECT_DOUBLE_EQ(got.w, want.w) << t;
  };
  expect(follower.Command(0.0, right), FollowCommand(scene, right.position), 0.0);
  // Doubtful: turn to face it without driving, until the search begins 2 s after the loss;
  // then turn toward where the person was last seen (right), not toward the doubtful estimate.
  const RobotCommand face{0, FollowCommand(scene, doubt_left.position).w};
  EXPECT_GT(face.w, 0);
  expect(follower.Command(1.0, doubt_left), face, 1.0);
  expect(follower.Command(2.9, doubt_left), face, 2.9);
  expect(follower.Command(3.1, doubt_left), RobotCommand{0, -0.6}, 3.1);
  expect(follower.Command(9.0, std::nullopt), RobotCommand{0, -0.6}, 9.0);
  // Found again: following, and a new loss waits its 2 s again, searching on the new side.
  const Target left{Eigen::Vector3d(4, 0.5, 0), true};
  expect(follower.Command(10.0, left), FollowCommand(scene, left.position), 10.0);
  expect(follower.Command(10.5, std::nullopt), RobotCommand{}, 10.5);
  expect(follower.Command(12.6, std::nullopt), RobotCommand{0, 0.6}, 12.6);
  // Without a search rate a lost robot stands.
  scene.search_rate_rps = 0;
  EstimateFollower stands(scene);
  expect(stands.Command(0.0, right), FollowCommand(scene, right.position), 0.0);
  expect(stands.Command(30.0, std::nullopt), RobotCommand{}, 30.0);
}

// In the loop: an estimate that never comes leaves the robot standing for search_after_s, then
// turning in place, so the person (walking as before in the world) swings round in its frame.
TEST(Simulator, ALostRobotTurnsInPlaceToSearch) {
  Scene scene = SceneNamed("indoor");
  scene.clutter_props = 2;
  scene.search_after_s = 1.0;
  scene.search_rate_rps = 0.5;
  TempDir dir;
  SimulateOptions o = ShortLoopRunOptions();
  Simulate(scene, o, dir.File("static"));
  o.follow_robot = true;
  ScriptedSteering none(std::nullopt);
  o.steering = &none;
  Simulate(scene, o, dir.File("search"));
  const auto a = TruthColumns(dir.File("static/truth.csv")),
             b = TruthColumns(dir.File("search/truth.csv"));
  ASSERT_EQ(a.size(), b.size());
  int checked = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double t = a[i][0];
    EXPECT_NEAR(std::hypot(a[i][1], a[i][2]), std::hypot(b[i][1], b[i][2]), 1e-3) << t;
    // Turned at 0.5 rad/s to the left (the side searched first) from 1 s on, the person's
    // bearing falls by as much; a command acts after the next sample (up to a frame, 0.04 s)
    // and the loop's look-ahead, so up to 0.1 s late.
    const double turned = std::atan2(a[i][2], a[i][1]) - std::atan2(b[i][2], b[i][1]);
    EXPECT_LE(turned, 0.5 * std::max(0.0, t - 1.0) + 1e-3) << t;
    EXPECT_GE(turned, 0.5 * std::max(0.0, t - 1.1) - 1e-3) << t;
    checked += t > 2.0;
  }
  EXPECT_GT(checked, 10);
}

TEST(Simulator, BothScenesWriteRunsTheReaderRoundTrips) {
  for (const char* name : {"indoor", "outdoor"}) {
    const Scene scene = SceneNamed(name);
    TempDir dir;
    SimulateOptions o;
    o.duration_s = 4;
    o.seed = 3;
    o.follow_robot = std::string(name) == "outdoor";
    const SimulationSummary s = Simulate(scene, o, dir.File("run"));
    const camsonar::Run run =
        LoadRun(dir.File("run"));  // validates the video's frame count and size too
    EXPECT_EQ(static_cast<int>(run.frames.size()), s.frames);
    EXPECT_NEAR(s.frames, 4 * 25, 1);
    EXPECT_NEAR(s.sonar_readings, 4 * 5, 1);
    EXPECT_TRUE(run.has_truth);
    EXPECT_EQ(run.truth.size(), run.frames.size() + run.sonar.size());
    cv::VideoCapture cap(dir.File("run/frames.avi"));
    cv::Mat frame;
    ASSERT_TRUE(cap.read(frame));
    EXPECT_EQ(frame.cols, 640);
    EXPECT_EQ(frame.rows, 480);
    // Rewriting what was read gives the same files.
    WriteSonarCsv(run.sonar, dir.File("sonar2.csv"));
    WriteTruthCsv(run.truth, dir.File("truth2.csv"));
    WriteFramesCsv(run.frames, dir.File("frames2.csv"));
    EXPECT_EQ(ReadText(dir.File("sonar2.csv")), ReadText(dir.File("run/sonar.csv")));
    EXPECT_EQ(ReadText(dir.File("truth2.csv")), ReadText(dir.File("run/truth.csv")));
    EXPECT_EQ(ReadText(dir.File("frames2.csv")), ReadText(dir.File("run/frames.csv")));
  }
}

// The luminance quantisation table of the first JPEG in `bytes` (its DQT segment's 64 values).
std::string FirstLuminanceTable(const std::string& bytes) {
  const size_t dqt = bytes.find("\xFF\xDB");
  if (dqt == std::string::npos || dqt + 5 + 64 > bytes.size()) return "";
  return bytes.substr(dqt + 5, 64);
}

// The scene's jpeg_quality is the quality frames.avi is encoded at: its frames carry libjpeg's
// quantisation tables for that quality (OpenCV 4.6's own MJPEG writer, used before, wrote its
// quality-95 tables whatever it was asked).
TEST(Simulator, FramesAreEncodedAtTheScenesJpegQuality) {
  Scene scene = SceneNamed("indoor");
  std::map<int, uintmax_t> sizes;
  for (const int quality : {30, 90}) {
    SCOPED_TRACE(quality);
    scene.jpeg_quality = quality;
    TempDir dir;
    SimulateOptions o;
    o.duration_s = 0.3;
    o.seed = 2;
    Simulate(scene, o, dir.File("run"));
    std::vector<uchar> reference;
    ASSERT_TRUE(cv::imencode(".jpg", cv::Mat(16, 16, CV_8UC3, cv::Scalar(90, 120, 150)), reference,
                             {cv::IMWRITE_JPEG_QUALITY, quality}));
    const std::string table = FirstLuminanceTable(ReadText(dir.File("run/frames.avi")));
    ASSERT_EQ(table.size(), 64u);
    EXPECT_EQ(table, FirstLuminanceTable(std::string(reference.begin(), reference.end())));
    sizes[quality] = std::filesystem::file_size(dir.File("run/frames.avi"));
  }
  EXPECT_LT(sizes[30], sizes[90]);
}

TEST(Simulator, PersonWalksWithinTheSpecifiedEnvelope) {
  const Scene scene = SceneNamed("indoor");
  for (bool follow : {false, true}) {
    const World world(scene, 180, 11, follow);
    double zmin = 1e9, zmax = -1e9, max_robot_travel = 0;
    for (double t = 0; t < 180; t += 0.1) {
      const Eigen::Vector3d p = world.PodInRobot(t);
      const double range = std::hypot(p.x(), p.y());
      EXPECT_GE(range, scene.range_min_m - 1e-6) << t;
      EXPECT_LE(range, scene.range_max_m + 1e-6) << t;
      const PersonState s = world.Person(t);
      EXPECT_GE(s.speed, scene.speed_min_mps - 1e-9);
      EXPECT_LE(s.speed, scene.speed_max_mps + 1e-9);
      zmin = std::min(zmin, p.z());
      zmax = std::max(zmax, p.z());
      const Pose2 r = world.Robot(t);
      max_robot_travel = std::max(max_robot_travel, std::hypot(r.x, r.y));
    }
    EXPECT_GT(zmax - zmin, 0.25) << "the pod's height must vary (crouching, raising)";
    if (follow) {
      EXPECT_GT(max_robot_travel, 1.0);
    } else {
      EXPECT_EQ(max_robot_travel, 0.0);
    }
  }
}

TEST(Simulator, RenderedRunHasOcclusionsDistractorsAndLeavingTheView) {
  const Scene scene = SceneNamed("indoor");
  TempDir dir;
  SimulateOptions o;
  o.duration_s = 60;
  o.seed = 1;
  o.write_video = false;  // truth needs the rendering, not the encoding
  Simulate(scene, o, dir.File("run"));
  const auto truth = ReadTruthCsv(dir.File("run/truth.csv"));
  int hidden = 0, partial = 0, out_of_view = 0, clear = 0;
  for (const TruthSample& s : truth) {
    const bool in_view =
        std::isfinite(s.box.u) && s.box.u >= 0 && s.box.u < 640 && s.box.v >= 0 && s.box.v < 480;
    if (!in_view) {
      ++out_of_view;
    } else if (s.visible < 0.05) {
      ++hidden;
    } else if (s.visible < 0.7) {
      ++partial;
    } else {
      ++clear;
    }
  }
  EXPECT_GT(hidden, 25);  // at least one full occlusion of 1 s
  EXPECT_GT(partial, 25);
  EXPECT_GT(out_of_view, 5);
  EXPECT_GT(clear, static_cast<int>(truth.size()) / 3);
  const World world(scene, 60, 1, false);
  int like_target = 0;
  for (const Figure& f : world.figures()) like_target += f.dressed_like_target;
  EXPECT_GT(world.figures().size(), 4u);
  EXPECT_GT(like_target, 0);
  EXPECT_GT(world.occlusion_events().size(), 1u);
}

TEST(Simulator, MeasurementsOnlyNoiseAndMotionAreAsStated) {
  const Scene scene = SceneNamed("indoor");
  TempDir dir;
  SimulateOptions o;
  o.mode = SimulationMode::kMeasurementsOnly;
  o.truth_motion = TruthMotion::kRandomWalk;
  o.duration_s = 600;
  o.seed = 5;
  Simulate(scene, o, dir.File("m"));
  const camsonar::Run run = LoadRun(dir.File("m"));
  ASSERT_TRUE(run.has_measurements);
  // Random-walk increments: sum of squares over sum of dt estimates q, to within 4 of its
  // standard deviations, q sqrt(2 / (3 n)). A walk mirrored at the view's edges failed this
  // (every step across an edge shortened: -3.5%); turned back, a step keeps its length.
  double ss = 0, st = 0;
  int n = 0;
  for (size_t k = 1; k < run.truth.size(); ++k) {
    ss += (run.truth[k].position - run.truth[k - 1].position).squaredNorm() / 3.0;
    st += run.truth[k].t - run.truth[k - 1].t;
    ++n;
  }
  ASSERT_GT(n, 10000);
  EXPECT_NEAR(ss / st, scene.random_walk_q, 4 * std::sqrt(2.0 / (3 * n)) * scene.random_walk_q);
  // Measurement residuals against the truth at the same time have the stated spread.
  std::map<double, Eigen::Vector3d> truth_at;
  for (const auto& s : run.truth) truth_at[s.t] = s.position;
  double cam_ss = 0, sonar_ss = 0;
  int cam_n = 0, sonar_n = 0;
  for (const Measurement& m : run.measurements) {
    const Eigen::Vector3d& x = truth_at.at(m.t);
    if (m.sensor == Sensor::kCamera) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(ProjectToPixel(run.config.camera, x, &uv));
      cam_ss += (m.z - uv).squaredNorm() / 2;
      ++cam_n;
      EXPECT_DOUBLE_EQ(m.covariance(0, 0), 9.0);
    } else {
      const Eigen::Vector2d h = SonarMeasurementModel<double>(x - run.config.sonar.Origin());
      sonar_ss += (m.z - h).squaredNorm() / 2;
      ++sonar_n;
    }
  }
  ASSERT_GT(cam_n, 1000);
  ASSERT_GT(sonar_n, 1000);
  EXPECT_NEAR(std::sqrt(cam_ss / cam_n), 3.0, 0.1);
  EXPECT_NEAR(std::sqrt(sonar_ss / sonar_n), 0.05, 0.002);
}

TEST(Simulator, ConstantVelocityTruthHasStatedAccelerationNoise) {
  Scene scene = SceneNamed("indoor");
  TempDir dir;
  SimulateOptions o;
  o.mode = SimulationMode::kMeasurementsOnly;
  o.truth_motion = TruthMotion::kConstantVelocity;
  scene.constant_velocity_q = 0.01;
  o.duration_s = 600;
  o.seed = 2;
  Simulate(scene, o, dir.File("m"));
  const auto truth = ReadTruthCsv(dir.File("m/truth.csv"));
  // Velocity over 1 s changes by N(0, q * 1 s) per axis (to first order). A reflection at the
  // view's edge flips a velocity, so the spread is taken robustly along x, where the view is
  // deepest (6 m): the median of the squared changes is 0.455 q (chi-square, one degree of
  // freedom).
  std::vector<double> sq;
  auto vel = [&](size_t i) {
    return (truth[i + 3].position - truth[i].position) / (truth[i + 3].t - truth[i].t);
  };
  for (size_t k = 0; k + 40 < truth.size(); k += 30) {
    const double dt = truth[k + 30].t - truth[k].t;
    const Eigen::Vector3d dv = vel(k + 30) - vel(k);
    sq.push_back(dv.x() * dv.x() / dt);
  }
  std::nth_element(sq.begin(), sq.begin() + sq.size() / 2, sq.end());
  EXPECT_NEAR(sq[sq.size() / 2] / 0.455, scene.constant_velocity_q,
              0.3 * scene.constant_velocity_q);
}

TEST(SonarSimulation, GeometryDelayDropoutAndMultipath) {
  Scene scene = SceneNamed("indoor");
  scene.trigger_jitter_s = scene.tof_noise_s = 0;
  scene.dropout_prob = scene.multipath_prob = 0;
  scene.angle_delay_m_per_rad2 = 0;
  scene.threshold_detection = false;  // arrivals timed exactly
  const RunConfig c = RunConfigForScene(scene, Eigen::Vector3d(3, 0, 0));
  Rng rng(1, 1);
  const Eigen::Vector3d pod(3.0, 0.5, 0.1);
  SonarReading r = SimulateSonarReading(scene, c.sonar, 0, pod, M_PI, rng);
  const auto emitters = EmitterPositions(c.sonar, pod, M_PI);
  for (int i = 0; i < kNumReceivers; ++i) {
    double first = 1e9;
    for (const auto& e : emitters) first = std::min(first, (e - c.sonar.receivers[i]).norm());
    EXPECT_NEAR(r.tof_s[i], first / c.sonar.speed_of_sound_mps, 1e-12);
  }
  scene.angle_delay_m_per_rad2 = 0.2;
  SonarReading d = SimulateSonarReading(scene, c.sonar, 0, pod, M_PI, rng);
  for (int i = 0; i < kNumReceivers; ++i) {
    const Eigen::Vector3d rel = pod - c.sonar.receivers[i];
    const double angle = std::atan2(rel.y(), rel.x());
    EXPECT_NEAR((d.tof_s[i] - r.tof_s[i]) * c.sonar.speed_of_sound_mps, 0.2 * angle * angle, 1e-9);
  }
  // Outside the beam: no echo.
  const SonarReading side =
      SimulateSonarReading(scene, c.sonar, 0, Eigen::Vector3d(0.5, 3.0, 0), M_PI, rng);
  for (double tof : side.tof_s) EXPECT_TRUE(std::isnan(tof));
  // Multipath echoes only ever arrive late.
  scene.multipath_prob = 1.0;
  const SonarReading late = SimulateSonarReading(scene, c.sonar, 0, pod, M_PI, rng);
  for (int i = 0; i < kNumReceivers; ++i) {
    EXPECT_GE((late.tof_s[i] - d.tof_s[i]) * c.sonar.speed_of_sound_mps,
              scene.multipath_extra_m[0] - 1e-9);
  }
}

// A quiet scene: no noise, no random dropouts or multipath, no angle delay, arrivals timed
// exactly; what changes an arrival is geometry alone.
Scene QuietScene() {
  Scene scene = SceneNamed("indoor");
  scene.trigger_jitter_s = scene.tof_noise_s = 0;
  scene.dropout_prob = scene.multipath_prob = 0;
  scene.angle_delay_m_per_rad2 = 0;
  scene.threshold_detection = false;
  return scene;
}

// The detector on a burst so far above the noise that the noise cannot move it: the first
// carrier peak past the envelope's closed-form crossing, 1 - exp(-t / tau) = threshold / A.
TEST(SonarDetection, AnArrivalIsTimedAtTheFirstCarrierPeakPastTheThreshold) {
  Scene scene;
  scene.threshold_detection = true;
  const double a = 1e7;
  const double period = 1 / scene.carrier_hz;
  for (double fraction : {0.01, 0.3, 0.5, 0.9}) {
    scene.threshold_db = 20 * std::log10(fraction * a);
    Rng noise(1, 1);
    const double t = ThresholdDetect(scene, {{0.01, a}}, noise);
    const double crossing = -scene.ring_up_s * std::log(1 - fraction);
    const double peak = std::max(0.0, std::ceil(crossing / period - 0.25));
    EXPECT_NEAR(t, 0.01 + (peak + 0.25) * period, 1e-12) << fraction;
    EXPECT_GE(t - 0.01, crossing) << fraction;
    EXPECT_LT(t - 0.01, crossing + period) << fraction;
  }
  // Two equal bursts at the same time add in power: sqrt(2) A crosses 0.9 A earlier.
  scene.threshold_db = 20 * std::log10(0.9 * a);
  Rng n1(1, 1), n2(1, 1);
  EXPECT_LT(ThresholdDetect(scene, {{0.01, a}, {0.01, a}}, n1),
            ThresholdDetect(scene, {{0.01, a}}, n2));
  // A burst that never reaches the threshold is not heard; the draws made are the same
  // whatever the outcome (listen_cycles of them), so the next reading's are unchanged.
  scene.threshold_db = 20 * std::log10(1.5 * a);
  Rng heard(2, 2), unheard(2, 2), nothing(2, 2), reference(2, 2);
  Scene low = scene;
  low.threshold_db = 20 * std::log10(0.5 * a);
  EXPECT_FALSE(std::isnan(ThresholdDetect(low, {{0.01, a}}, heard)));
  EXPECT_TRUE(std::isnan(ThresholdDetect(scene, {{0.01, a}}, unheard)));
  EXPECT_TRUE(std::isnan(ThresholdDetect(scene, {}, nothing)));
  for (int k = 0; k < scene.listen_cycles; ++k) reference.Normal();
  const double next = reference.Uniform();
  EXPECT_EQ(heard.Uniform(), next);
  EXPECT_EQ(unheard.Uniform(), next);
  EXPECT_EQ(nothing.Uniform(), next);
}

// Near the threshold the noise decides on which peak it fires: whole carrier cycles of jitter,
// more the weaker the arrival, and never before the burst arrives.
TEST(SonarDetection, AWeakArrivalIsLateAndJittersByWholeCycles) {
  Scene scene;
  scene.threshold_detection = true;
  scene.threshold_db = 14;
  const double period = 1 / scene.carrier_hz, threshold = std::pow(10.0, 14.0 / 20);
  Rng noise(3, 3);
  double previous_mean = 0, previous_spread = 0;
  for (double ratio : {8.0, 2.0, 1.25}) {
    double sum = 0, sq = 0;
    int n = 0;
    for (int k = 0; k < 2000; ++k) {
      const double t = ThresholdDetect(scene, {{0.0, ratio * threshold}}, noise);
      if (std::isnan(t)) continue;
      const double cycles = t / period - 0.25;
      ASSERT_NEAR(cycles, std::round(cycles), 1e-6);
      ASSERT_GE(cycles, 0);
      sum += t, sq += t * t, ++n;
    }
    ASSERT_GT(n, 1000) << ratio;
    const double mean = sum / n, spread = std::sqrt(std::max(0.0, sq / n - mean * mean));
    EXPECT_GT(mean, previous_mean) << ratio;
    EXPECT_GT(spread, previous_spread) << ratio;
    // The mean lies near the noise-free crossing.
    EXPECT_NEAR(mean, -scene.ring_up_s * std::log(1 - 1 / ratio), 0.5 * scene.ring_up_s) << ratio;
    previous_mean = mean, previous_spread = spread;
  }
  EXPECT_GT(previous_spread, 2 * period);  // 1.25x the threshold: many cycles of jitter
}

TEST(SonarDetection, AmplitudeFallsWithDistanceAbsorptionDirectivityAndBounces) {
  Scene scene;
  scene.threshold_detection = true;
  const Eigen::Vector3d towards = Eigen::Vector3d::UnitX();
  Arrival on_axis{1.0, 0, -2, -towards, towards};  // the emitter faces the receiver
  auto db = [&](const Arrival& a, const Eigen::Vector3d& facing) {
    return 20 * std::log10(ArrivalAmplitude(scene, a, facing));
  };
  EXPECT_NEAR(db(on_axis, -towards), scene.snr_db_at_1m - scene.absorption_db_per_m, 1e-9);
  Arrival far = on_axis;
  far.path_m = 4;
  EXPECT_NEAR(db(on_axis, -towards) - db(far, -towards),
              20 * std::log10(4.0) + 3 * scene.absorption_db_per_m, 1e-9);
  // At the -6 dB angle off either transducer's axis, 6 dB less each.
  const double half = scene.beam_6db_half_angle_deg * M_PI / 180;
  const Eigen::Vector3d turned(-std::cos(half), std::sin(half), 0);
  EXPECT_NEAR(db(on_axis, -towards) - db(on_axis, turned), 6, 1e-9);
  Arrival side = on_axis;
  side.incoming = Eigen::Vector3d(std::cos(half), 0, std::sin(half));  // from above the axis
  EXPECT_NEAR(db(on_axis, -towards) - db(side, -towards), 6, 1e-9);
  EXPECT_NEAR(db(on_axis, -towards) - db(on_axis, Eigen::Vector3d::Zero()), 0, 1e-9);
  Arrival echo = on_axis;
  echo.reflector = -1;
  EXPECT_NEAR(db(on_axis, -towards) - db(echo, -towards), scene.reflection_loss_db, 1e-9);
}

// The whole reading: never before the geometric arrival; later, and less often heard, when
// the wearer turns so that no emitter faces the robot, and farther away; deterministic.
TEST(SonarDetection, ReadingsAreLateWhenNoEmitterFacesTheRobotAndFar) {
  Scene scene = QuietScene();
  scene.threshold_detection = true;
  const RunConfig c = RunConfigForScene(scene, Eigen::Vector3d(3, 0, 0));
  const double sound = c.sonar.speed_of_sound_mps;
  auto mean_delay = [&](const Eigen::Vector3d& pod, double heading, int* heard) {
    Rng rng(5, 5);
    const auto emitters = EmitterPositions(c.sonar, pod, heading);
    double sum = 0;
    *heard = 0;
    for (int k = 0; k < 300; ++k) {
      const SonarReading r = SimulateSonarReading(scene, c.sonar, 0, pod, heading, rng);
      for (int i = 0; i < kNumReceivers; ++i) {
        if (std::isnan(r.tof_s[i])) continue;
        double first = 1e9;
        for (const auto& e : emitters) first = std::min(first, (e - c.sonar.receivers[i]).norm());
        EXPECT_GE(r.tof_s[i] * sound, first - 1e-9);
        sum += r.tof_s[i] * sound - first, ++*heard;
      }
    }
    return sum / std::max(1, *heard);
  };
  int n_facing, n_turned, n_far;
  // Heading pi: emitter 0 faces the robot; pi + pi/3: two emitters 60 degrees off it.
  const double facing = mean_delay(Eigen::Vector3d(5, 0, 0), M_PI, &n_facing);
  const double turned = mean_delay(Eigen::Vector3d(5, 0, 0), M_PI + M_PI / 3, &n_turned);
  const double far = mean_delay(Eigen::Vector3d(9, 0, 0), M_PI, &n_far);
  EXPECT_GT(turned, facing + 0.03);
  EXPECT_GT(far, facing);
  EXPECT_EQ(n_facing, 1200);
  EXPECT_LE(n_turned, n_facing);
  // Beyond the detector's range nothing is heard.
  int n_beyond;
  mean_delay(Eigen::Vector3d(20, 0, 0), M_PI, &n_beyond);
  EXPECT_EQ(n_beyond, 0);
  // The same draws give the same bytes.
  Rng a(7, 7), b(7, 7);
  const SonarReading ra = SimulateSonarReading(scene, c.sonar, 0, {4, 0.5, 0}, 2.0, a);
  const SonarReading rb = SimulateSonarReading(scene, c.sonar, 0, {4, 0.5, 0}, 2.0, b);
  for (int i = 0; i < kNumReceivers; ++i) EXPECT_EQ(std::memcmp(&ra.tof_s[i], &rb.tof_s[i], 8), 0);
}

// The shortest emitter-to-receiver path through the mirror image of each emitter.
double ShortestImagePath(const std::array<Eigen::Vector3d, kNumEmitters>& emitters,
                         const Eigen::Vector3d& receiver,
                         const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& mirror) {
  double best = 1e9;
  for (const Eigen::Vector3d& e : emitters) best = std::min(best, (mirror(e) - receiver).norm());
  return best;
}

TEST(SonarLineOfSight, APodBehindAVanHasNoDirectArrivalAtTheBlockedReceivers) {
  const Scene scene = QuietScene();
  const RunConfig c = RunConfigForScene(scene, Eigen::Vector3d(4, 0, 0));
  const Eigen::Vector3d pod(4.0, 0.3, 0.0);
  const auto emitters = EmitterPositions(c.sonar, pod, 0.3);
  const double ground = GroundZ(scene);
  // The van's side, 2 m out, in the way of the receivers at y = 0.1 and 0.3 only, from the
  // ground to 1.35 m above the receiver line.
  AcousticWorld world;
  world.floor_z = ground;
  world.panels.push_back({Eigen::Vector2d(2.0, 0.14), Eigen::Vector2d(2.0, 3.0), ground, 1.35});
  Rng rng(1, 1);
  const SonarReading r = SimulateSonarReading(scene, c.sonar, 0, pod, 0.3, rng, {&world});
  for (int i = 0; i < 2; ++i) {  // open: the direct path, as in free field
    double first = 1e9;
    for (const auto& e : emitters) first = std::min(first, (e - c.sonar.receivers[i]).norm());
    EXPECT_NEAR(r.tof_s[i] * c.sonar.speed_of_sound_mps, first, 1e-9) << i;
  }
  for (int i = 2; i < 4; ++i) EXPECT_TRUE(std::isnan(r.tof_s[i])) << i << " " << r.tof_s[i];
  // With 0.3 m of ground clearance under the van, the floor's echo passes beneath it: the
  // blocked receivers hear the pod late, by the floor's geometry.
  world.panels[0].bottom = ground + 0.3;
  world.floor_echo = true;
  const SonarReading late = SimulateSonarReading(scene, c.sonar, 0, pod, 0.3, rng, {&world});
  for (int i = 2; i < 4; ++i) {
    const double expected = ShortestImagePath(emitters, c.sonar.receivers[i], [&](auto e) {
      return Eigen::Vector3d(e.x(), e.y(), 2 * ground - e.z());
    });
    EXPECT_NEAR(late.tof_s[i] * c.sonar.speed_of_sound_mps, expected, 1e-9) << i;
    EXPECT_GT(expected - (pod - c.sonar.receivers[i]).norm(), 0.2);
  }
  // A person standing in the way blocks as the van does.
  AcousticWorld crowd;
  crowd.bodies.push_back({Eigen::Vector2d(2.0, 0.2), 0.2, ground, ground + 1.8});
  const SonarReading hidden = SimulateSonarReading(scene, c.sonar, 0, pod, 0.3, rng, {&crowd});
  EXPECT_TRUE(std::isnan(hidden.tof_s[2]) && std::isnan(hidden.tof_s[3]));
  // And nothing in the way changes nothing.
  const AcousticWorld empty;
  const SonarReading open = SimulateSonarReading(scene, c.sonar, 0, pod, 0.3, rng, {&empty});
  const SonarReading free_field = SimulateSonarReading(scene, c.sonar, 0, pod, 0.3, rng);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(open.tof_s[i], free_field.tof_s[i]);
}

TEST(SonarLineOfSight, AWallEchoArrivesWithTheDelayItsGeometryImplies) {
  Scene scene = QuietScene();
  scene.angle_delay_m_per_rad2 = 0.12;  // applies at the echo's own angle of arrival
  const RunConfig c = RunConfigForScene(scene, Eigen::Vector3d(4, 0, 0));
  const Eigen::Vector3d pod(4.0, 0.0, 0.1);
  const auto emitters = EmitterPositions(c.sonar, pod, 2.0);
  const double ground = GroundZ(scene), wall_y = 1.5;
  AcousticWorld world;
  world.floor_z = ground;
  // A corridor wall at y = 1.5 and, in the direct path, a screen that reflects nothing.
  world.panels.push_back(
      {Eigen::Vector2d(0.5, wall_y), Eigen::Vector2d(9.0, wall_y), ground, ground + 2.6, true});
  world.panels.push_back(
      {Eigen::Vector2d(2.0, -0.6), Eigen::Vector2d(2.0, 0.6), ground, ground + 2.0, false});
  Rng rng(1, 1);
  const SonarReading r = SimulateSonarReading(scene, c.sonar, 0, pod, 2.0, rng, {&world});
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d& rec = c.sonar.receivers[i];
    const double path = ShortestImagePath(
        emitters, rec, [&](auto e) { return Eigen::Vector3d(e.x(), 2 * wall_y - e.y(), e.z()); });
    // The last leg comes from the reflection point on the wall, halfway along in x for a pod
    // and receiver at about the same distance from it.
    const Arrival a = *FirstArrival(world, pod, emitters, rec, M_PI / 3);
    EXPECT_EQ(a.reflector, 0);
    EXPECT_NEAR(a.path_m, path, 1e-9);
    EXPECT_NEAR(r.tof_s[i] * c.sonar.speed_of_sound_mps,
                path + scene.angle_delay_m_per_rad2 * a.angle_rad * a.angle_rad, 1e-9)
        << i;
    EXPECT_GT(a.angle_rad, 0.5);  // from the wall's side, not straight ahead
  }
  // Beyond the wall's end the mirror point misses it: no echo, no arrival.
  world.panels[0].b = Eigen::Vector2d(1.0, wall_y);
  const SonarReading none = SimulateSonarReading(scene, c.sonar, 0, pod, 2.0, rng, {&world});
  for (double tof : none.tof_s) EXPECT_TRUE(std::isnan(tof));
}

TEST(SonarLineOfSight, RenderedRunsLoseEchoesBehindOccludersAndInterferenceArrivesEarly) {
  // The indoor walk with its trolleys and passers-by: some receivers are blocked, and only
  // while something stands between the pod and them.
  Scene scene = QuietScene();
  const World world(scene, 60, 3, false);
  const RunConfig c = RunConfigForScene(scene, world.PodInRobot(0));
  Rng rng(3, 3), extra(3, 4);
  int blocked = 0, readings = 0;
  for (double t = 0.1; t < 60; t += 0.2) {
    const AcousticWorld w = world.AcousticsAt(t);
    const Eigen::Vector3d pod = world.PodInRobot(t);
    const double heading = world.HeadingInRobot(t);
    const SonarReading open = SimulateSonarReading(scene, c.sonar, t, pod, heading, rng);
    const SonarReading real = SimulateSonarReading(scene, c.sonar, t, pod, heading, rng, {&w});
    const auto emitters = EmitterPositions(c.sonar, pod, heading);
    for (int i = 0; i < 4; ++i) {
      if (std::isnan(open.tof_s[i])) continue;
      ++readings;
      const Eigen::Vector3d& rec = c.sonar.receivers[i];
      bool any_open = false;
      const Eigen::Vector3d* nearest = &emitters[0];
      for (const auto& e : emitters) {
        any_open |= PathOpen(w, e, rec);
        if ((e - rec).norm() < (*nearest - rec).norm()) nearest = &e;
      }
      if (PathOpen(w, *nearest, rec)) {
        EXPECT_DOUBLE_EQ(real.tof_s[i], open.tof_s[i]);
      } else if (any_open) {  // another emitter's path, at most its 12 cm further
        EXPECT_GT(real.tof_s[i], open.tof_s[i]);
        EXPECT_LT((real.tof_s[i] - open.tof_s[i]) * c.sonar.speed_of_sound_mps, 0.121);
      } else {
        ++blocked;
        EXPECT_TRUE(std::isnan(real.tof_s[i]) || real.tof_s[i] > open.tof_s[i]);
      }
    }
  }
  EXPECT_GT(blocked, 5);
  EXPECT_LT(blocked, readings / 4);
  // Interference: a foreign pulse is heard first, never later than the pod's own.
  scene.interference_prob = 0.5;
  int early = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d pod(6.0, 0.0, 0.0);
    const SonarReading clean = SimulateSonarReading(scene, c.sonar, 0, pod, 0, rng);
    Rng copy = rng;
    const SonarReading noisy =
        SimulateSonarReading(scene, c.sonar, 0, pod, 0, copy, {nullptr, &extra});
    rng = copy;
    for (int i = 0; i < 4; ++i) {
      EXPECT_LE(noisy.tof_s[i], clean.tof_s[i] + 1e-15);
      early += noisy.tof_s[i] < clean.tof_s[i];
    }
  }
  EXPECT_GT(early, 200);  // about half of 800 echoes, less those after the pod's own pulse
}

// Another pod's pulse: heard where it reaches a receiver, inside its beam, before the target's
// own, with the delay its path implies; the four receivers hear it at their own distances.
TEST(SonarInterference, AnotherPodsPulseArrivesWithItsGeometry) {
  Scene scene = QuietScene();
  scene.trigger_jitter_s = scene.tof_noise_s = 0;
  scene.dropout_prob = scene.multipath_prob = 0;
  scene.angle_delay_m_per_rad2 = 0;
  const RunConfig c = RunConfigForScene(scene, Eigen::Vector3d(3, 0, 0));
  const double sound = c.sonar.speed_of_sound_mps;
  const Eigen::Vector3d pod(6.0, 0.0, 0.0), other(2.0, 0.3, 0.0);
  Rng rng(1, 1);
  const SonarReading own = SimulateSonarReading(scene, c.sonar, 0, pod, M_PI, rng);
  AcousticWorld w;
  w.foreign.push_back({other, -0.002});  // emitted 2 ms before the reading's trigger
  Rng same(1, 1);
  const SonarReading heard = SimulateSonarReading(scene, c.sonar, 0, pod, M_PI, same, {&w});
  for (int i = 0; i < kNumReceivers; ++i) {
    const double arrival = -0.002 + (other - c.sonar.receivers[i]).norm() / sound;
    ASSERT_LT(arrival, own.tof_s[i]);
    EXPECT_NEAR(heard.tof_s[i], arrival, 1e-12) << i;
  }
  // Later than the target's own pulse, behind the array or before the trigger: not heard.
  for (const ForeignPulse& late :
       {ForeignPulse{other, 0.02}, ForeignPulse{{-2.0, 0.0, 0.0}, 0}, ForeignPulse{other, -0.05}}) {
    w.foreign = {late};
    Rng again(1, 1);
    const SonarReading r = SimulateSonarReading(scene, c.sonar, 0, pod, M_PI, again, {&w});
    for (int i = 0; i < kNumReceivers; ++i) EXPECT_DOUBLE_EQ(r.tof_s[i], own.tof_s[i]);
  }
  // A walk among passers-by who all wear pods at about the sonar's rate: their pulses arrive in
  // some readings (first at some receivers), never after the target's own; with none, the
  // acoustics are those of a scene without the field.
  scene.distractors_per_min = 20;
  scene.interferer_pods = 1.0;
  const World crowd(scene, 60, 4, false);
  Scene quiet = scene;
  quiet.interferer_pods = 0;
  const World alone(quiet, 60, 4, false);
  int interfered = 0, pulses = 0;
  for (double t = 0.1; t < 60; t += 0.2) {
    const AcousticWorld a = crowd.AcousticsAt(t), b = alone.AcousticsAt(t);
    EXPECT_TRUE(b.foreign.empty());
    ASSERT_EQ(a.bodies.size(), b.bodies.size());
    pulses += static_cast<int>(a.foreign.size());
    const Eigen::Vector3d p = crowd.PodInRobot(t);
    ASSERT_EQ(p, alone.PodInRobot(t));
    Rng r1(2, static_cast<uint64_t>(t * 10)), r2 = r1;
    const SonarReading with = SimulateSonarReading(scene, c.sonar, t, p, 0, r1, {&a});
    const SonarReading without = SimulateSonarReading(quiet, c.sonar, t, p, 0, r2, {&b});
    bool any = false;
    for (int i = 0; i < kNumReceivers; ++i) {
      if (std::isnan(with.tof_s[i])) continue;
      if (!std::isnan(without.tof_s[i])) {
        EXPECT_LE(with.tof_s[i], without.tof_s[i]);
      }
      any |= std::isnan(without.tof_s[i]) || with.tof_s[i] < without.tof_s[i];
    }
    interfered += any;
  }
  EXPECT_GT(pulses, 50);
  EXPECT_GT(interfered, 3);
  EXPECT_LT(interfered, 150);  // 103 of 300 measured: in episodes, not every reading
}

TEST(SonarSimulation, SweepCoversTheGridAndRoundTrips) {
  const Scene scene = SceneNamed("indoor");
  TempDir dir;
  SimulateOptions o;
  o.mode = SimulationMode::kSweep;
  o.sweep_step = 0.5;
  o.sweep_repeats = 2;
  const SimulationSummary s = Simulate(scene, o, dir.File("sweep"));
  // x 0.6..8.0 step 0.5: 15 values; y -6..6: 25 values; 2 repeats.
  EXPECT_EQ(s.sweep_samples, 15 * 25 * 2);
  const auto sweep = ReadSweepCsv(dir.File("sweep/sweep.csv"));
  ASSERT_EQ(static_cast<int>(sweep.size()), s.sweep_samples);
  int echoes = 0;
  for (const auto& x : sweep)
    for (double tof : x.reading.tof_s) echoes += !std::isnan(tof);
  EXPECT_GT(echoes, static_cast<int>(sweep.size()) * 2);
  EXPECT_NO_THROW(ReadRunConfig(dir.File("sweep/run.yaml")));
  WriteText(dir.File("bad.csv"), "t,x_u,y_u,tof_1,tof_2,tof_3,tof_4\n0,1,0,0.003,0.003,0.003,7\n");
  EXPECT_THROW(ReadSweepCsv(dir.File("bad.csv")), InputError);
}

TEST(SceneFile, BadScenesAreRejectedWithTheFieldNamed) {
  TempDir dir;
  WriteText(dir.File("a.yaml"), "%YAML:1.0\n---\noutdoor: 0\n");
  EXPECT_THROW(LoadScene(dir.File("a.yaml")), InputError);
  WriteText(dir.File("b.yaml"), "%YAML:1.0\n---\nname: x\nperson:\n  height_m: tall\n");
  try {
    LoadScene(dir.File("b.yaml"));
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("person.height_m"), std::string::npos) << e.what();
  }
  WriteText(dir.File("c.yaml"),
            "%YAML:1.0\n---\nname: x\nsonar:\n  receivers_y: [0.3, 0.1, -0.1, -0.3]\n");
  EXPECT_THROW(LoadScene(dir.File("c.yaml")), InputError);
  EXPECT_THROW(LoadScene(dir.File("missing.yaml")), InputError);
  WriteText(dir.File("d.yaml"), "%YAML:1.0\n---\nname: minimal\n");
  EXPECT_EQ(LoadScene(dir.File("d.yaml")).name, "minimal");  // everything else has defaults
}

// The camera as a sensor: in a dimmer scene auto-exposure restores the brightness and the noise
// grows (read noise amplified by the gain, shot noise by its square root).
TEST(CameraSensor, DimLightComesOutAsBrightButNoisier) {
  Scene scene = SceneNamed("indoor");
  scene.clutter_props = 0;
  scene.distractors_per_min = scene.occlusions_per_min = 0;
  scene.light_variation = scene.light_events_per_min = 0;
  scene.blur_exposure_s = 0;
  scene.sensor_model = true;
  scene.read_noise = 2;
  scene.shot_noise = 4;
  auto measure = [&](double base_light, double* mean, double* noise) {
    scene.base_light = base_light;
    const World world(scene, 5, 2, false);
    const RunConfig c = RunConfigForScene(scene, world.PodInRobot(0));
    Renderer renderer(scene, world, c.camera, 2);
    std::vector<cv::Mat> frames(4);
    PixelBox box;
    double visible;
    for (cv::Mat& f : frames) renderer.Render(1.0, &f, &box, &visible);  // the same instant
    *mean = cv::mean(frames[0])[0];
    *noise = 0;  // the noise's sd from the most different pair (their patterns differ)
    for (size_t a = 0; a < frames.size(); ++a)
      for (size_t b = a + 1; b < frames.size(); ++b) {
        cv::Mat d;
        cv::subtract(frames[a], frames[b], d, cv::noArray(), CV_32F);
        cv::Scalar m, sd;
        cv::meanStdDev(d.reshape(1), m, sd);
        *noise = std::max(*noise, sd[0] / std::sqrt(2.0));
      }
  };
  double bright_mean, bright_noise, dim_mean, dim_noise;
  measure(1.0, &bright_mean, &bright_noise);
  measure(0.25, &dim_mean, &dim_noise);
  EXPECT_NEAR(dim_mean, bright_mean, 0.03 * bright_mean);
  // At gain 1 the noise is sqrt(2^2 + 4^2 x/255) for a pixel of x grey levels, 2-4.5; at gain 4
  // the sensor sees x/4: 4 sqrt(2^2 + 4^2 x/(4 255)), 8-11.3 (less where pixels saturate).
  EXPECT_GT(bright_noise, 1.5);
  EXPECT_LT(bright_noise, 4.5);
  EXPECT_GT(dim_noise, 1.8 * bright_noise);
  EXPECT_GT(dim_noise, 7.0);
  EXPECT_LT(dim_noise, 11.3);
}

// What the hard scenes' walkers and passers-by do: stop, sit for a while, run; walk along the
// line of sight and in groups; and the camera shakes.
TEST(Simulator, WalkersStopSitRunAndPassersByWalkEveryWay) {
  Scene scene = SceneNamed("indoor");
  scene.crouch_per_min = scene.raise_per_min = 0;
  scene.stops_per_min = 2;
  scene.sit_per_min = 1;
  scene.runs_per_min = 2;
  scene.run_speed_mps = 2.8;
  scene.distractor_along = 1;
  scene.distractor_group_prob = 1;
  scene.distractors_per_min = 10;
  const World world(scene, 120, 5, false);
  double still = 0, fast = 0, sat = 0;
  const double standing_z = 0.5 * scene.person_height_m - scene.sonar_height_m;
  for (double t = 0; t < 120; t += 0.1) {
    const PersonState p = world.Person(t);
    still += p.speed < 0.05 ? 0.1 : 0;
    fast += p.speed > 2.5 ? 0.1 : 0;
    sat += p.pod_world.z() < standing_z - 0.4 ? 0.1 : 0;
    if (p.pod_world.z() < standing_z - 0.4) {
      EXPECT_LT(p.speed, 0.3) << t;  // seated: not walking
    }
  }
  EXPECT_GT(still, 10);  // seconds standing or sitting
  EXPECT_GT(fast, 3);    // seconds running
  EXPECT_GT(sat, 5);     // seconds seated
  // Every passer-by here walks along the line of sight; each comes with 1 or 2 companions.
  ASSERT_GE(world.figures().size(), 6u);
  int along = 0;
  for (const Figure& f : world.figures()) {
    const double tc = 0.5 * (f.t_begin + f.t_end);
    const Eigen::Vector2d to_target =
        (world.Person(tc).pod_world.head<2>() - Eigen::Vector2d(0, 0)).normalized();
    along += std::abs(f.velocity.normalized().dot(to_target)) > 0.95;
  }
  EXPECT_EQ(along, static_cast<int>(world.figures().size()));
  // Parked occluders: in view, and the walk keeps out of them.
  scene.parked_occluders = 3;
  const World parked(scene, 120, 5, false);
  int counters = 0;
  for (const Panel& p : parked.panels()) {
    if (p.kind != PanelKind::kCounter) continue;  // indoor clutter has no counters
    ++counters;
    const Eigen::Vector2d ab = p.b - p.a;
    for (double t = 0; t < 120; t += 0.1) {
      const Eigen::Vector2d q = parked.Person(t).pod_world.head<2>();
      const double u = std::clamp((q - p.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      EXPECT_GT((p.a + u * ab - q).norm(), 0.2) << t;
    }
  }
  EXPECT_EQ(counters, 3);
  // Shake: the same instant rendered with and without it differs, and the truth box moves.
  scene.distractors_per_min = scene.occlusions_per_min = 0;
  scene.clutter_props = 0;
  const World still_world(scene, 5, 5, false);
  const RunConfig c = RunConfigForScene(scene, still_world.PodInRobot(0));
  PixelBox steady, shaken;
  double visible;
  cv::Mat a, b;
  Renderer(scene, still_world, c.camera, 5).Render(2.0, &a, &steady, &visible);
  scene.shake_pitch_deg = scene.shake_roll_deg = 1.0;
  Renderer(scene, still_world, c.camera, 5).Render(2.0, &b, &shaken, &visible);
  EXPECT_GT(cv::norm(a, b, cv::NORM_L1) / a.total(), 1.0);
  EXPECT_GT(std::hypot(shaken.u - steady.u, shaken.v - steady.v), 0.5);
  EXPECT_LT(std::hypot(shaken.u - steady.u, shaken.v - steady.v), 60);
}

TEST(SceneFile, NewFieldsAreValidatedWithFileAndLine) {
  TempDir dir;
  auto expect_bad = [&](const std::string& body, const std::string& field, int line) {
    WriteText(dir.File("s.yaml"), "%YAML:1.0\n---\nname: x\n" + body);
    try {
      LoadScene(dir.File("s.yaml"));
      ADD_FAILURE() << body;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_EQ(e.file(), dir.File("s.yaml"));
    }
  };
  expect_bad("walls: [0, 1, 2]\n", "walls", 4);                     // not 4 per wall
  expect_bad("walls: [0, 1, 0, 1.05]\n", "shorter than 0.1 m", 4);  // too short
  expect_bad("walls: [0, 1, 5000, 1]\n", "out of range", 4);        // absurd
  expect_bad("walls: wall\n", "walls", 4);
  expect_bad("wall_height_m: 0\n", "wall_height_m", 4);
  expect_bad("robot:\n  search_rate_rps: 5\n", "robot.search_rate_rps", 5);  // beyond 3 rad/s
  expect_bad("robot:\n  search_after_s: -1\n", "robot.search_after_s", 5);
  expect_bad("robot:\n  search_after: 2\n", "robot.search_after': unknown field", 5);
  expect_bad("sonar:\n  rate_hz: 5\n  line_of_sight: 2\n", "sonar.line_of_sight", 6);
  expect_bad("sonar:\n  interference_prob: 1.5\n", "sonar.interference_prob", 5);
  expect_bad("sonar:\n  air_jitter_per_m: -0.01\n", "sonar.air_jitter_per_m", 5);
  expect_bad("sonar:\n  body_radius_m: x\n", "sonar.body_radius_m", 5);
  expect_bad("sonar:\n  floor_echoes: 1\n", "sonar.floor_echoes': unknown field", 5);  // a typo
  expect_bad("wals: [0, 1, 2, 1]\n", "wals': unknown field", 4);
  expect_bad("person:\n  height_m: 1.8\nsonar: 3\n", "sonar", 6);
  expect_bad("camera_sensor:\n  enabled: 1\n  max_gain: 0.5\n", "camera_sensor.max_gain", 6);
  expect_bad("camera_sensor:\n  jpeg_quality: 95.5\n", "whole number", 5);
  expect_bad("person:\n  stop_duration_s: [ 5, 2 ]\n", "person.stop_duration_s", 5);
  expect_bad("hardness:\n  shake_roll_deg: 45\n", "hardness.shake_roll_deg", 5);
  expect_bad("robot:\n  follow_distance_m: 7.5\n", "robot.follow_distance_m", 5);
  expect_bad("sonar:\n  interferer_pods: 2\n", "sonar.interferer_pods", 5);
  expect_bad("shadows:\n  darkness: 1.5\n", "shadows.darkness", 5);
  expect_bad("shadows:\n  shade_patches: [ 0, 0, 1 ]\n", "shadows.shade_patches", 5);
  expect_bad("shadows:\n  shade_patches: [ 2, 0, 1, 1 ]\n", "x1 > x0", 5);  // inverted
  expect_bad("shadows:\n  shade_gain: 0\n", "shadows.shade_gain", 5);
  expect_bad("shadows:\n  sun_bearing: 10\n", "shadows.sun_bearing': unknown field", 5);
  expect_bad("texture:\n  clothing: 1.5\n", "texture.clothing", 5);
  expect_bad("texture:\n  scale_m: 0\n", "texture.scale_m", 5);
  expect_bad("texture:\n  walls: 0.2\n", "texture.walls': unknown field", 5);
  expect_bad("sonar_detection:\n  enabled: 3\n", "sonar_detection.enabled", 5);
  expect_bad("sonar_detection:\n  threshold_db: loud\n", "sonar_detection.threshold_db", 5);
  expect_bad("sonar_detection:\n  carrier_hz: 0\n", "sonar_detection.carrier_hz", 5);
  expect_bad("sonar_detection:\n  ring_up_s: -1e-4\n", "sonar_detection.ring_up_s", 5);
  expect_bad("sonar_detection:\n  listen_cycles: 4.5\n", "whole number", 5);
  expect_bad("sonar_detection:\n  listen_cycles: 100000\n", "sonar_detection.listen_cycles", 5);
  expect_bad("sonar_detection:\n  beam_half_angle_deg: 40\n",
             "sonar_detection.beam_half_angle_deg': unknown field", 5);
  // Every shipped scene reads.
  for (const char* name : {"indoor", "outdoor", "indoor-hard", "outdoor-hard"})
    EXPECT_NO_THROW(SceneNamed(name)) << name;
}

// The office with nothing but the target: no passers-by, props, noise, light changes or blur.
Scene QuietIndoor() {
  Scene scene = SceneNamed("indoor");
  scene.distractors_per_min = scene.occlusions_per_min = 0;
  scene.clutter_props = 0;
  scene.noise_sigma = 0;
  scene.light_variation = scene.light_events_per_min = 0;
  scene.blur_exposure_s = 0;
  return scene;
}

// Frame t of `scene` (render seed 5) in grey levels, and the target's box.
cv::Mat RenderGrey(const Scene& scene, const World& world, const RunConfig& c, double t,
                   PixelBox* box) {
  cv::Mat bgr, grey;
  double visible;
  Renderer(scene, world, c.camera, 5).Render(t, &bgr, box, &visible);
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  return grey;
}

// A truth-only render (no image, as at a sonar reading's instant) gives the drawn frame's box
// and visible fraction, and steps the sensor's state as a drawn frame does: the frames drawn
// after it are the same bytes as those drawn after drawing every instant. On the hard scenes,
// whose sensor model (auto-exposure, read and shot noise) and shake keep or draw state.
TEST(Renderer, TruthOnlyInstantsKeepTheFramesTheSame) {
  for (const char* name : {"indoor-hard", "outdoor-hard", "indoor"}) {
    const Scene scene = SceneNamed(name);
    const World world(scene, 4, 7, false);
    const RunConfig c = RunConfigForScene(scene, world.PodInRobot(0));
    Renderer all(scene, world, c.camera, 5), frames_only(scene, world, c.camera, 5);
    int compared = 0, truth_only = 0;
    for (int k = 0; k < 12; ++k) {
      const double t = 0.5 + 0.27 * k;
      const bool frame = k % 3 != 1;
      cv::Mat a, b;
      PixelBox box_a, box_b;
      double visible_a = -1, visible_b = -2;
      all.Render(t, &a, &box_a, &visible_a);
      frames_only.Render(t, frame ? &b : nullptr, &box_b, &visible_b);
      EXPECT_EQ(visible_a, visible_b) << name << " " << t;
      for (double PixelBox::*f : {&PixelBox::u, &PixelBox::v, &PixelBox::w, &PixelBox::h}) {
        if (std::isnan(box_a.*f))
          EXPECT_TRUE(std::isnan(box_b.*f)) << name << " " << t;
        else
          EXPECT_EQ(box_a.*f, box_b.*f) << name << " " << t;
      }
      if (!frame) {
        EXPECT_TRUE(b.empty());
        ++truth_only;
        continue;
      }
      ASSERT_EQ(a.size(), b.size());
      EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0) << name << " " << t;
      ++compared;
    }
    EXPECT_EQ(compared, 8);
    EXPECT_EQ(truth_only, 4);
  }
}

// A person's cast shadow darkens the floor on the sun's side of the feet and nowhere else; a
// person standing in a shade patch is drawn darker, and so is the floor inside it.
TEST(Renderer, ShadowsAndShade) {
  const Scene scene = QuietIndoor();
  const World world(scene, 5, 5, false);
  const RunConfig c = RunConfigForScene(scene, world.PodInRobot(0));
  const double t = 2.0;
  auto render = [&](const Scene& s, PixelBox* box) { return RenderGrey(s, world, c, t, box); };
  PixelBox box;
  const cv::Mat plain = render(scene, &box);
  ASSERT_TRUE(std::isfinite(box.u));
  // The sun on the robot's left: the shadow falls to the right in the image, at the feet's
  // depth, so the floor just right of the feet darkens.
  Scene sunny = scene;
  sunny.shadow_darkness = 0.5;
  sunny.shadow_length_m = 1.0;
  const Eigen::Vector3d feet = world.Person(t).pod_world;
  const Pose2 robot = world.Robot(t);
  sunny.sun_bearing_deg = (robot.yaw - M_PI / 2) * 180 / M_PI;  // towards the robot's right
  PixelBox sunny_box;
  const cv::Mat shadowed = render(sunny, &sunny_box);
  EXPECT_EQ(sunny_box.u, box.u);  // the truth does not move
  const int feet_v = static_cast<int>(box.v + box.h / 2), feet_u = static_cast<int>(box.u);
  const cv::Rect beside(feet_u + static_cast<int>(0.75 * box.w), feet_v - 3,
                        static_cast<int>(box.w), 6);
  ASSERT_EQ(beside & cv::Rect(0, 0, plain.cols, plain.rows), beside);
  EXPECT_LT(cv::mean(shadowed(beside))[0], 0.8 * cv::mean(plain(beside))[0]);
  const cv::Rect far_side(feet_u - 3 * static_cast<int>(box.w), feet_v - 3, static_cast<int>(box.w),
                          6);
  EXPECT_EQ(cv::norm(shadowed(far_side), plain(far_side), cv::NORM_L1), 0);
  EXPECT_EQ(cv::norm(shadowed.rowRange(0, static_cast<int>(box.v - box.h / 2) - 2),
                     plain.rowRange(0, static_cast<int>(box.v - box.h / 2) - 2), cv::NORM_L1),
            0);  // above the head: the shadow is on the floor only
  // Shade around where the person stands: the shirt darker by the gain, the floor by about it
  // (the haze added with distance is not shaded).
  Scene shaded = scene;
  shaded.shade_patches = {{feet.x() - 0.5, feet.y() - 0.5, feet.x() + 0.5, feet.y() + 0.5}};
  shaded.shade_gain = 0.5;
  const cv::Mat dark = render(shaded, &box);
  const cv::Rect shirt(static_cast<int>(box.u - box.w / 8), static_cast<int>(box.v - box.h / 4),
                       static_cast<int>(box.w / 4), static_cast<int>(box.h / 8));
  EXPECT_NEAR(cv::mean(dark(shirt))[0] / cv::mean(plain(shirt))[0], 0.5, 0.05);
  const cv::Rect floor(feet_u - 2, feet_v + 2, 4, 3);
  const double floor_ratio = cv::mean(dark(floor))[0] / cv::mean(plain(floor))[0];
  EXPECT_GT(floor_ratio, 0.45);
  EXPECT_LT(floor_ratio, 0.65);
}

// Texture: the clothes and the floor mottled about their plain light (mean kept), the clothes'
// pattern fixed to the body: the same person a moment later, elsewhere in the image and at
// another size, shows the same pattern at the same place on the body.
TEST(Renderer, TextureOnClothesAndFloor) {
  const Scene scene = QuietIndoor();
  const World world(scene, 5, 5, false);
  const RunConfig c = RunConfigForScene(scene, world.PodInRobot(0));
  auto render = [&](const Scene& s, double t, PixelBox* box) {
    cv::Mat grey;
    RenderGrey(s, world, c, t, box).convertTo(grey, CV_64F);
    return grey;
  };
  Scene textured = scene;
  textured.texture_clothing = textured.texture_background = 0.5;
  textured.texture_scale_m = 0.05;
  // The shirt: a patch of the torso, in body coordinates (fractions of the box).
  auto shirt = [](const PixelBox& b) {
    return cv::Rect(static_cast<int>(b.u - b.w / 8), static_cast<int>(b.v - b.h / 4),
                    static_cast<int>(b.w / 4), static_cast<int>(b.h / 8));
  };
  PixelBox box, tbox;
  const cv::Mat plain = render(scene, 1.0, &box), mottled = render(textured, 1.0, &tbox);
  EXPECT_EQ(tbox.u, box.u);
  // The light's factor on the shirt (the plain shirt has stripes) and on the floor.
  cv::Scalar m, sd;
  const cv::Mat shirt_gain = mottled(shirt(box)) / plain(shirt(box));
  cv::meanStdDev(shirt_gain, m, sd);
  EXPECT_NEAR(m[0], 1.0, 0.1);
  EXPECT_GT(sd[0], 0.08);
  const cv::Rect floor(10, plain.rows - 40, 80, 30);
  const cv::Mat floor_gain = mottled(floor) / plain(floor);
  cv::meanStdDev(floor_gain, m, sd);
  EXPECT_NEAR(m[0], 1.0, 0.1);
  EXPECT_GT(sd[0], 0.08);
  // Later: the gain pattern on the shirt (textured / plain), resampled to the same body patch,
  // matches the first one.
  PixelBox box2, tbox2;
  const cv::Mat plain2 = render(scene, 3.0, &box2), mottled2 = render(textured, 3.0, &tbox2);
  ASSERT_GT(std::abs(box2.u - box.u) + std::abs(box2.h - box.h), 10) << "the person should move";
  auto gain = [&](const cv::Mat& p, const cv::Mat& m, const PixelBox& b) {
    cv::Mat g = m(shirt(b)) / p(shirt(b)), out;
    cv::resize(g, out, cv::Size(24, 12), 0, 0, cv::INTER_AREA);
    return out;
  };
  const cv::Mat g1 = gain(plain, mottled, box), g2 = gain(plain2, mottled2, box2);
  cv::Mat a, b;
  cv::subtract(g1, cv::mean(g1), a);
  cv::subtract(g2, cv::mean(g2), b);
  const double correlation = a.dot(b) / std::sqrt(a.dot(a) * b.dot(b));
  EXPECT_GT(correlation, 0.8);
}

// A room 5 m wide along the robot's view, from 3 m behind it to 9 m out (the walk's tests).
std::vector<std::array<double, 4>> FiveMetreRoom() {
  return {{-3, -2.5, 9, -2.5}, {-3, 2.5, 9, 2.5}, {9, -2.5, 9, 2.5}, {-3, -2.5, -3, 2.5}};
}

// The longest the person has stood within 0.2 m of one spot, fed the pod's world position in
// time order.
class Standstill {
 public:
  void Add(double t, const Eigen::Vector3d& pod_world) {
    if (!started_ || (pod_world - at_).head<2>().norm() > 0.2) {
      started_ = true;
      at_ = pod_world;
      since_ = t;
    }
    longest_ = std::max(longest_, t - since_);
  }
  double longest() const { return longest_; }

 private:
  bool started_ = false;
  Eigen::Vector3d at_ = Eigen::Vector3d::Zero();
  double since_ = 0, longest_ = 0;
};

TEST(SceneFile, TheWalkKeepsToItsSideOfTheWalls) {
  Scene scene = SceneNamed("indoor");
  scene.walls = FiveMetreRoom();
  scene.leave_view_prob = 0.3;
  for (const bool follow : {false, true}) {
    const World world(scene, 120, 11, follow);
    int wall_panels = 0;
    for (const Panel& p : world.panels()) wall_panels += p.kind == PanelKind::kWall;
    EXPECT_EQ(wall_panels, 4);
    for (double t = 0; t < 120; t += 0.05) {
      const Pose2 r = world.Robot(t);  // the robot, following, stops short of the walls too
      EXPECT_LT(std::abs(r.y), 2.5) << t;
      EXPECT_LT(r.x, 9.0) << t;
      EXPECT_GT(r.x, -3.0) << t;
      const Eigen::Vector3d p = world.Person(t).pod_world;
      EXPECT_LT(std::abs(p.y()), 2.5) << t << " follow " << follow;
      EXPECT_LT(p.x(), 9.0) << t;
      EXPECT_GT(p.x(), -3.0) << t;
    }
  }
}

// A person leading a robot walks on. The walk drew every waypoint in the robot's view, so at
// a dead end ahead of the robot it stood still for good (indoor-hard seed 6: 57 s of 60);
// where the robot came between it and its waypoint it stood pinned at the keep-off distance
// until its 12 s segment ran out (open ground: over 5 s in 22 of 30 seeds of 120 s); and a way
// that brushed a counter stopped it for the same 12 s, again and again (24 of 30 seeds here).
TEST(SceneFile, TheWalkNeitherStallsAtADeadEndNorAgainstTheRobot) {
  enum Ground { kRoom, kRoomWithCounters, kOpen };
  for (const Ground ground : {kRoom, kRoomWithCounters, kOpen}) {
    Scene scene = SceneNamed("indoor");
    if (ground != kOpen) scene.walls = FiveMetreRoom();
    // Counters with free ends, across the room and along it, clear of where the walk starts
    // and 1 m or more from the walls (a narrower pocket still traps the walk, docs/scenes.md).
    if (ground == kRoomWithCounters) {
      scene.walls.push_back({5.5, -1, 5.5, 1});
      scene.walls.push_back({6, 1.2, 7.5, 1.2});
      scene.walls.push_back({0.5, -1.2, 2, -1.2});
    }
    scene.stops_per_min = scene.sit_per_min = 0;  // any stillness is the walk's, not a pause
    for (uint64_t seed = 1; seed <= 30; ++seed) {
      const World world(scene, 120, seed, true);
      Standstill still;
      for (double t = 0; t < 120; t += 0.05) still.Add(t, world.Person(t).pod_world);
      // Turning right round at a wall at 1.2 rad/s takes up to 2.6 s, and the slowest pace
      // (0.3 m/s) covers 0.2 m in 0.7 s; beside a counter a blocked walk may first turn as
      // long (and 0.5 s more) toward a waypoint it then gives up.
      const double bound = ground == kRoomWithCounters ? 2 * M_PI / 1.2 + 0.5 + 0.7 : 4.0;
      EXPECT_LT(still.longest(), bound) << "ground " << ground << ", seed " << seed;
    }
  }
}

// A robot steering on a wrong estimate (here a phantom it chases, then a search in place) drove
// into the person and pinned it against a wall or a van: outdoor-hard seed 5 stood 0.57 m from
// the robot for 45 s; in indoor-hard seed 20 a person backed into the end of the room at the
// keep-off distance stood 23 s, every way out passing nearer the robot than 1.5 m. Now the
// robot stops short of the person, and a person cornered walks past it at arm's length.
TEST(SceneFile, ARobotSteeredAstrayNeitherRunsThePersonDownNorPinsItToAWall) {
  Scene scene = SceneNamed("indoor");
  scene.walls = FiveMetreRoom();
  scene.stops_per_min = scene.sit_per_min = 0;  // any stillness is the walk's, not a pause
  const double duration = 120;
  for (uint64_t seed = 1; seed <= 30; ++seed) {
    World world(scene, duration, seed, true);
    world.StartClosedLoop();
    Standstill still;
    double nearest = 1e9;
    for (double t = 0; t < duration; t += 0.05) {
      // A phantom ahead that wanders from side to side for 8 s, then 4 s of turning in place.
      const double phase = std::fmod(t + 3.0 * seed, 12.0);
      const RobotCommand command =
          phase < 8 ? FollowCommand(scene, Eigen::Vector3d(6, 2 * std::sin(0.37 * t + seed), 0))
                    : RobotCommand{0, 0.6};
      world.AdvanceTo(t, command);
      const Eigen::Vector3d p = world.Person(t).pod_world;
      const Pose2 r = world.Robot(t);
      nearest = std::min(nearest, std::hypot(p.x() - r.x, p.y() - r.y));
      still.Add(t, p);
    }
    // As in the walk's test above: turning right round, then the slowest pace over 0.2 m.
    EXPECT_GE(nearest, 0.8 - 1e-9) << "seed " << seed;  // the pass's arm's length
    EXPECT_LT(still.longest(), 4.0) << "seed " << seed;
  }
}

}  // namespace
}  // namespace camsonar
