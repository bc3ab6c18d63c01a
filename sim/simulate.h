// `camsonar simulate`: writes a complete run directory (docs/run-format.md) for a scene, a
// measurement log drawn straight from the models (--measurements_only), or a sonar calibration
// sweep (--sweep). Same scene, seed and options: byte-identical CSV files.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "io/run.h"
#include "sim/scene.h"
#include "sim/world.h"

namespace cv {
class Mat;
}

namespace camsonar {

// The robot's own estimate in the simulator's loop: it is shown every frame as rendered and
// every sonar reading as drawn, in time order, and asked after each where the person is; the
// robot then follows that position with the scene's controller until the next sample, as the
// paper's robot follows its EKF. apps/ implements it with the
// front ends and the EKF; sim/ knows only this interface.
class ClosedLoopSteering {
 public:
  virtual ~ClosedLoopSteering() = default;
  // Before the first sample: the run's true configuration (the robot's software is calibrated).
  virtual void Start(const RunConfig& config) = 0;
  virtual void OnFrame(double t, const cv::Mat& frame) = 0;
  virtual void OnSonar(const SonarReading& reading) = 0;
  // The robot-frame position to steer toward at t. When it is not `confident` (a lost track)
  // the robot does not drive toward it but still turns to face it; with no answer it stops.
  struct Target {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    bool confident = true;
  };
  virtual std::optional<Target> TargetAt(double t) = 0;
};

// The following robot's controller on its own estimate: the paper's proportional controller
// toward a confident target; toward a doubtful one it only turns, and with no answer it stands;
// lost (doubtful or no answer) for longer than the scene's search_after_s it turns in place at
// search_rate_rps toward the side the person was last seen on, so that the camera and the
// sonar's beam sweep round for them. A robot that stands looks at nothing new: a person who
// walked past it stayed behind it for the rest of the run.
class EstimateFollower {
 public:
  explicit EstimateFollower(const Scene& scene) : scene_(scene) {}
  RobotCommand Command(double t, const std::optional<ClosedLoopSteering::Target>& target);

 private:
  const Scene& scene_;
  double lost_since_ = -1;  // < 0: not lost
  double last_side_ = 1;    // the sign of the last confident target's bearing
};

enum class SimulationMode { kRendered, kMeasurementsOnly, kSweep };
enum class TruthMotion { kScene, kRandomWalk, kConstantVelocity };

struct SimulateOptions {
  SimulationMode mode = SimulationMode::kRendered;
  double duration_s = 60.0;
  uint64_t seed = 1;
  bool follow_robot = false;
  TruthMotion truth_motion = TruthMotion::kScene;  // --measurements_only only
  bool write_video = true;                         // false renders (for truth) but skips encoding
  // Sweep grid over (x_U, y_U).
  double sweep_x_min = 0.6, sweep_x_max = 8.0, sweep_y_min = -6.0, sweep_y_max = 6.0;
  double sweep_step = 0.25;
  int sweep_repeats = 2;
  // Calibration studies: run.yaml is written with these errors while the data are drawn with
  // the true values, which go to calibration_truth.yaml (docs/calibration.md). The extrinsics
  // are turned by perturb_extrinsics_deg about a random axis and t_cam_robot moved by
  // perturb_extrinsics_m in a random direction; camera stamps are written on a clock
  // time_offset_s ahead of the sonar's (frames.csv, or the log's camera rows); with
  // --measurements_only the measurement noise is drawn with noise_scale x the covariance the log
  // states; the sonar receivers are written moved by perturb_sonar_origin_m in a random
  // direction.
  double perturb_extrinsics_deg = 0, perturb_extrinsics_m = 0, time_offset_s = 0;
  double perturb_sonar_origin_m = 0;
  double noise_scale_camera = 1, noise_scale_sonar = 1;
  // With follow_robot, rendered runs: steer on this estimate (the closed loop) instead of the
  // true position (null). Not owned.
  ClosedLoopSteering* steering = nullptr;
  std::string command_line;  // recorded in run.yaml's description
  std::function<void(double done_s, double total_s)> progress;
};

struct SimulationSummary {
  int frames = 0;
  int sonar_readings = 0;
  int measurements = 0;
  int sweep_samples = 0;
  double seconds = 0;  // wall time
};

// Writes into `out_dir` atomically (a temporary directory renamed at the end).
SimulationSummary Simulate(const Scene& scene, const SimulateOptions& options,
                           const std::string& out_dir);

}  // namespace camsonar
