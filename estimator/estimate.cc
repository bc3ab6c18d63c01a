#include "estimator/estimate.h"

#include <cmath>
#include <limits>

#include "io/run.h"
#include "problems/sensor_models.h"

namespace camsonar {

EstimatorOptions ForRun(const EstimatorOptions& options, const RunConfig& run) {
  EstimatorOptions o = options;
  o.initial_position = run.initial_position;
  o.height_bounds = HeightBounds();
  if (o.bound_height && std::isfinite(run.sonar_height_above_floor_m)) {
    const double floor_z = FloorZ(run);
    o.height_bounds.min_z = floor_z + kPodLowestFractionOfHeight * run.person_height_m;
    o.height_bounds.max_z = floor_z + kPodHighestFractionOfHeight * run.person_height_m;
  }
  return o;
}

StateVector InitialState(const EstimatorOptions& o) {
  StateVector x = StateVector::Zero(o.motion.dim());
  x.head<3>() = o.initial_position;
  return x;
}

StateMatrix InitialCovariance(const EstimatorOptions& o) {
  StateMatrix P = StateMatrix::Identity(o.motion.dim(), o.motion.dim()) *
                  (o.initial_sigma_m * o.initial_sigma_m);
  if (o.motion.dim() == 6) {
    P.bottomRightCorner<3, 3>() =
        Eigen::Matrix3d::Identity() * (o.initial_velocity_sigma_mps * o.initial_velocity_sigma_mps);
  }
  return P;
}

double GateThreshold(const EstimatorOptions& o) {
  if (!(o.gate_probability > 0 && o.gate_probability < 1))
    return std::numeric_limits<double>::infinity();
  return -2.0 * std::log(1.0 - o.gate_probability);  // chi-square, 2 degrees of freedom
}

bool IsFinite(const Measurement& m) {
  return std::isfinite(m.t) && m.z.allFinite() && m.covariance.allFinite() &&
         m.covariance(0, 0) > 0 && m.covariance.determinant() > 0;
}

bool Admit(const Measurement& m, const SensorSuite& sensors, EstimatorCounts* counts) {
  if (!IsFinite(m)) {
    ++counts->rejected;
    return false;
  }
  if (!sensors.enabled(m.sensor)) {
    ++counts->disabled;
    return false;
  }
  return true;
}

}  // namespace camsonar
