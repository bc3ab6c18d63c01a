// What the estimators share: their configuration and their output, one estimate per
// measurement time.
#pragma once

#include <vector>

#include "models/measurement.h"
#include "problems/motion_model.h"

namespace camsonar {

struct EstimatorOptions {
  MotionSpec motion;
  Eigen::Vector3d initial_position = Eigen::Vector3d(3, 0, 0);
  double initial_sigma_m = 0.5;             // prior on the first position, per axis
  double initial_velocity_sigma_mps = 1.0;  // constant velocity only
  // Mahalanobis gate: a measurement whose squared distance exceeds the chi-square quantile
  // (2 degrees of freedom) at this probability is not fused. 0 disables gating.
  double gate_probability = 0.9999;
  // A measurement arriving up to this much later than the newest one fused is still fused at its
  // own time; later than that it is dropped and counted.
  double history_s = 2.0;
};

struct StateEstimate {
  double t = 0;
  StateVector x;
  StateMatrix P;
};

struct EstimatorCounts {
  long fused = 0;
  long gated = 0;         // failed the Mahalanobis gate
  long late_dropped = 0;  // arrived later than the history allows
  long rejected = 0;      // NaN or infinite values, or a model undefined at the state
  long disabled = 0;      // from a sensor switched off (--sensors)
  long restarts = 0;      // after a lost track (the fixed-lag smoother's LostTrackWatch)
};

// The prior every estimator starts from (at the first measurement's time).
StateVector InitialState(const EstimatorOptions& o);
StateMatrix InitialCovariance(const EstimatorOptions& o);
// Squared-distance threshold of the gate, or +inf when gating is off.
double GateThreshold(const EstimatorOptions& o);
// True when a measurement's numbers can be used at all.
bool IsFinite(const Measurement& m);

// Whether an estimator takes `m` at all: finite, from an enabled sensor. Counts a refusal.
class SensorSuite;
bool Admit(const Measurement& m, const SensorSuite& sensors, EstimatorCounts* counts);

}  // namespace camsonar
