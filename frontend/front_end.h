// The front ends over a run with frames, in one closed loop: the sonar localiser on every
// reading and the vision tracker on every frame, the tracker given each frame's prior from a
// SteeringFilter fed with what the front ends have produced so far. Their output is the one
// measurement log every estimator then reads.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "frontend/pixel_prior.h"
#include "frontend/standing_registration.h"
#include "frontend/steering_filter.h"
#include "io/run.h"
#include "sonar/sonar_localiser.h"
#include "vision/kcf_tracker.h"

namespace camsonar {

class SonarGprModel;

struct FrontEndOptions {
  bool camera = true, sonar = true;  // which front ends run
  ScaleSigma sigma_3d = ScaleSigma::kPropagated;
  // The prior's scale from the person's height as the pod's height implies it (feet on the
  // floor, the pod at the box's centre: a seated wearer is a shorter box), where run.yaml gives
  // sonar.height_above_floor_m; off, or without the floor, the standing height (eq. scale_3d).
  // Off by default: on the Table 1 study it lowered fused z but lost the person in more runs
  // (docs/vision.md, "A seated wearer's box").
  bool posture_scale = false;
  // Refuse a tracked box whose bottom edge is not on the floor below the predicted position
  // (FeetOnTheFloor), where run.yaml gives sonar.height_above_floor_m. Off by default: on the
  // hard study it mended the fused height of the runs it acted on, and lost x and y in others
  // (docs/vision.md, "A box that does not stand on the floor").
  bool feet_on_floor = false;
  // Take the tracked box's vertical offset from a standing wearer's box, the median over this
  // many seconds (StandingRegistration), off each box before it becomes a measurement, where
  // run.yaml gives sonar.height_above_floor_m and the sonar runs: the standing box needs the
  // range, which the camera alone gets wrong by metres. 30 s, chosen on the hard study's seeds
  // 1-10 and checked on 11-20 (docs/vision.md, "The box's vertical registration"): shorter
  // windows hold a seated wearer at standing height, longer ones follow the box's drift less.
  // 0: off.
  double standing_registration_s = 30;
  static constexpr double kMaxStandingRegistrationS = 3600;
  TrackerOptions tracker;
  SonarLocaliserOptions localiser;
};

struct FrontEndStats {
  long frames = 0, camera_measurements = 0, lost_frames = 0, redetections = 0;
  long prior_resets = 0;  // the steering filter restarted
  long implausible = 0;   // tracked boxes refused by PlausibleBox (counted as lost)
  SonarLocaliserStats sonar;
  double tracker_seconds = 0;
  // The tracker's output at every frame (the first: the initial box), for tracker.csv.
  struct Frame {
    double t = 0;
    TrackerOutput out;
  };
  std::vector<Frame> per_frame;
};

// tracker.csv (docs/run-format.md): per frame t, box, PCE, s_2D, sigma_2D, s_k, lost, redetected.
void WriteTrackerFrames(const std::vector<FrontEndStats::Frame>& frames, const std::string& path);

// The front ends one sample at a time, in time order: what RunFrontEnds does over a recorded
// run, and what a robot (or the simulator's closed loop, where the robot steers on the
// estimate) does live. Each measurement emitted is fed to `steering` (required with the
// camera) and kept in log().
class FrontEnds {
 public:
  // The sonar model file is checked against the configuration's array; `config_file` names the
  // file it came from in errors.
  FrontEnds(const RunConfig& config, const std::string& config_file, const std::string& sonar_model,
            const FrontEndOptions& options, SteeringFilter* steering, FrontEndStats* stats);
  ~FrontEnds();
  FrontEnds(const FrontEnds&) = delete;
  FrontEnds& operator=(const FrontEnds&) = delete;

  void OnSonar(const SonarReading& reading);
  // The first frame starts the tracker from the box the initial position projects to.
  void OnFrame(double t, const cv::Mat& frame);
  const std::vector<Measurement>& log() const { return log_; }
  std::vector<Measurement> TakeLog() { return std::move(log_); }

 private:
  const RunConfig& config_;
  FrontEndOptions o_;
  SteeringFilter* steering_;
  FrontEndStats* stats_;
  std::unique_ptr<SonarLocaliser> localiser_;
  std::unique_ptr<SonarGprModel> model_;
  std::unique_ptr<KcfTracker> tracker_;
  PixelBox init_box_;
  double floor_z_;  // NaN: the floor is not known
  StandingRegistration registration_;
  bool started_ = false;
  std::vector<Measurement> log_;
};

// Runs the enabled front ends over `run` (FrontEnds over its readings and frames in time order).
std::vector<Measurement> RunFrontEnds(const Run& run, const std::string& sonar_model,
                                      const FrontEndOptions& options, SteeringFilter* steering,
                                      FrontEndStats* stats);

}  // namespace camsonar
