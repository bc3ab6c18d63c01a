// The front ends over a run with frames: the sonar localiser on every reading and the vision
// tracker on every frame, the tracker given each frame's prior from the paper's EKF running on
// what the front ends have produced so far. Their output is the one measurement log every
// estimator then reads.
#pragma once

#include <string>
#include <vector>

#include "io/run.h"
#include "sonar/sonar_localiser.h"
#include "vision/kcf_tracker.h"

namespace camsonar {

struct FrontEndStats {
  long frames = 0, camera_measurements = 0, lost_frames = 0, redetections = 0;
  long prior_resets = 0;  // the prior's EKF restarted on the sonar (estimator/tracking_prior.h)
  SonarLocaliserStats sonar;
  double tracker_seconds = 0;
  // Against truth, on frames tracked while the person is clearly visible: mean |h / h_true - 1|
  // of the box height, and mean centre error in pixels.
  double scale_error = 0, centre_error_px = 0;
  long scored_frames = 0;
  // The tracker's output at every frame (the first: the initial box), for tracker.csv.
  struct Frame {
    double t = 0;
    TrackerOutput out;
  };
  std::vector<Frame> per_frame;
};

// tracker.csv (docs/run-format.md): per frame t, box, PCE, s_2D, sigma_2D, s_k, lost, redetected.
void WriteTrackerFrames(const std::vector<FrontEndStats::Frame>& frames, const std::string& path);

// The tracker's prior is a TrackingPrior (estimator/tracking_prior.h) with its default options.
// sigma_3d: how the prior's scale uncertainty is formed: "propagated" (P through s_3D(x)) or
// "paper" (sqrt(P(3,3)), the paper's choice).

std::vector<Measurement> RunFrontEnds(const camsonar::Run& run, const std::string& sonar_model,
                                      const TrackerOptions& tracker_options, bool use_camera,
                                      bool use_sonar, FrontEndStats* stats,
                                      const std::string& sigma_3d = "propagated");

}  // namespace camsonar
