// The estimate a front end's tracker is steered by: the paper's EKF over the measurements
// produced so far, with one safeguard. The tracker searches where this prior says, so once it
// has latched onto a distractor its measurements agree with the prior they came from, and the
// independent sensor (the sonar) is what the EKF's gate refuses. When every measurement of the
// independent sensor over `reset_after_s` (at least two) has failed the gate, the filter is
// restarted at its estimate with an uncertainty as large as the disagreement (in that sensor's
// units, metres for the sonar) and the measurement fused: the prior moves back to the person.
#pragma once

#include <optional>

#include "estimator/ekf.h"

namespace camsonar {

struct TrackingPriorOptions {
  EstimatorOptions ekf;
  Sensor independent = Sensor::kSonar;
  double reset_after_s = 0.5;  // 0: never reset
};

class TrackingPrior {
 public:
  TrackingPrior(const SensorSuite& sensors, const TrackingPriorOptions& options);
  // Measurements in time order.
  void Add(const Measurement& m);
  // The position and its covariance predicted at t (random walk or constant velocity, as
  // options.ekf.motion); false before the first measurement.
  bool Predict(double t, Eigen::Vector3d* x, Eigen::Matrix3d* P) const;
  long resets() const { return resets_; }

 private:
  const SensorSuite& sensors_;
  TrackingPriorOptions o_;
  std::optional<Ekf> ekf_;
  int gated_ = 0;           // consecutive gated measurements of the independent sensor
  double gated_since_ = 0;  // time of the first of them
  long resets_ = 0;
};

}  // namespace camsonar
