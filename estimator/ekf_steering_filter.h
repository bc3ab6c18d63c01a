// The SteeringFilter `track` gives the front end (frontend/steering_filter.h): the paper's EKF
// over the measurements produced so far, with the estimators' motion model, process noise and
// gate unless told otherwise, and one safeguard. The tracker searches where this prior says, so
// once it has latched onto a distractor its measurements agree with the prior they came from, and
// the independent sensor (the sonar) is what the EKF's gate refuses. When every measurement of the
// independent sensor over `reset_after_s` (at least two) has failed the gate, the filter is
// restarted at its estimate with an uncertainty as large as the disagreement (in that sensor's
// units, metres for the sonar) and the measurement fused: the prior moves back to the person.
// Two refused fixes in a row that rule the estimate out (SensorModel::RulesOut) restart it at
// once.
#pragma once

#include <optional>

#include "estimator/ekf.h"
#include "estimator/measurement_update.h"
#include "frontend/steering_filter.h"

namespace camsonar {

struct EkfSteeringOptions {
  EstimatorOptions ekf;
  Sensor independent = Sensor::kSonar;
  double reset_after_s = 0.5;  // 0: never reset
};

class EkfSteeringFilter : public SteeringFilter {
 public:
  EkfSteeringFilter(const SensorSuite& sensors, const EkfSteeringOptions& options);
  // Measurements in time order.
  void Add(const Measurement& m) override;
  // The position and its covariance predicted at t (random walk or constant velocity, as
  // options.ekf.motion); false before the first measurement.
  bool Predict(double t, Eigen::Vector3d* x, Eigen::Matrix3d* P) const override;
  long resets() const override { return resets_; }

 private:
  void Start(const EstimatorOptions& options);

  const SensorSuite& sensors_;
  EkfSteeringOptions o_;
  std::optional<Ekf> ekf_;
  LostTrackWatch watch_;
  long resets_ = 0;
};

}  // namespace camsonar
