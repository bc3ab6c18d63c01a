// The simulator's closed loop as the paper's robot runs it: the front ends (sonar localiser and
// vision tracker) on every sample as it is simulated, the EKF steering filter on their
// measurements, and its prediction as the position the robot follows.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "estimator/ekf_steering_filter.h"
#include "eval/pipeline_options.h"
#include "frontend/front_end.h"
#include "sim/simulate.h"

namespace camsonar {

class EstimateSteering : public ClosedLoopSteering {
 public:
  // `max_sigma_m`: while the estimate's horizontal standard deviation exceeds it (a lost track)
  // the robot stops driving toward a stale position and only turns to face it.
  EstimateSteering(PipelineOptions options, std::string sonar_model, double max_sigma_m = 1.0);
  ~EstimateSteering() override;
  void Start(const RunConfig& config) override;
  void OnFrame(double t, const cv::Mat& frame) override;
  void OnSonar(const SonarReading& reading) override;
  std::optional<Target> TargetAt(double t) override;
  long stopped_samples() const { return stopped_; }
  const FrontEndStats& stats() const { return stats_; }

 private:
  PipelineOptions options_;
  std::string sonar_model_;
  double max_sigma_m_;
  RunConfig config_;
  std::unique_ptr<SensorSuite> sensors_;  // the filter keeps a reference
  FrontEndStats stats_;
  std::unique_ptr<EkfSteeringFilter> filter_;
  std::unique_ptr<FrontEnds> front_ends_;
  long stopped_ = 0;
};

}  // namespace camsonar
