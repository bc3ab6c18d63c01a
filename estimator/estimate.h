// What the estimators share: their configuration and their output, one estimate per
// measurement time.
#pragma once

#include <vector>

#include "models/measurement.h"
#include "problems/height_bounds.h"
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
  // Keep the pod between the floor and the wearer's head, where the run says how high its
  // receivers are above the floor (ForRun). `height_bounds` is the range in use: none until
  // ForRun has set it.
  bool bound_height = true;
  HeightBounds height_bounds;
};

// The height bounds' range: from the floor to the top of the wearer's head, as fractions of
// their height. The widest that is certain (docs/estimators.md).
constexpr double kPodLowestFractionOfHeight = 0.0, kPodHighestFractionOfHeight = 1.0;

// The options for one run: started at its pod's initial position, and with its height bounds
// when bound_height and the run gives the receivers' height above the floor.
struct RunConfig;
EstimatorOptions ForRun(const EstimatorOptions& options, const RunConfig& run);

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
  long restarts = 0;      // after a lost track (the EKF's and fixed-lag smoother's LostTrackWatch)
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
