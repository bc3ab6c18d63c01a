// The front ends over a run with frames, in one closed loop: the sonar localiser on every
// reading and the vision tracker on every frame, the tracker given each frame's prior from a
// SteeringFilter fed with what the front ends have produced so far. Their output is the one
// measurement log every estimator then reads.
#pragma once

#include <string>
#include <vector>

#include "frontend/pixel_prior.h"
#include "frontend/steering_filter.h"
#include "io/run.h"
#include "sonar/sonar_localiser.h"
#include "vision/kcf_tracker.h"

namespace camsonar {

struct FrontEndOptions {
  bool camera = true, sonar = true;  // which front ends run
  ScaleSigma sigma_3d = ScaleSigma::kPropagated;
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

// Runs the enabled front ends over `run`. The sonar model file is checked against the run's
// array. `steering` (required with the camera) steers the tracker; it is fed every measurement
// emitted, in time order.
std::vector<Measurement> RunFrontEnds(const Run& run, const std::string& sonar_model,
                                      const FrontEndOptions& options, SteeringFilter* steering,
                                      FrontEndStats* stats);

}  // namespace camsonar
