// What steers the tracker: an estimate of the person's position from the measurements the front
// ends have produced so far. The front end hands it each measurement it emits and asks it for a
// prediction at each frame; how the estimate is made is not the front end's business (the paper's
// EKF with a reset, estimator/ekf_steering_filter.h, is what `track` gives it).
#pragma once

#include <Eigen/Core>

#include "models/measurement.h"

namespace camsonar {

class SteeringFilter {
 public:
  virtual ~SteeringFilter() = default;
  // Measurements in time order.
  virtual void Add(const Measurement& m) = 0;
  // Position and covariance predicted at t; false before the first measurement.
  virtual bool Predict(double t, Eigen::Vector3d* x, Eigen::Matrix3d* P) const = 0;
  // How often the filter restarted (0 for a filter that never does).
  virtual long resets() const { return 0; }
};

}  // namespace camsonar
