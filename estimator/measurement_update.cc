#include "estimator/measurement_update.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace camsonar {

Innovation ComputeInnovation(const SensorModel& model, const Measurement& m,
                             const Eigen::Vector3d& x, const Eigen::Matrix3d& P3,
                             double threshold) {
  Innovation in;
  Eigen::Vector2d h;
  if (!model.Predict(x, &h, &in.H)) return in;
  in.defined = true;
  in.y = m.z - h;
  const Eigen::Matrix<double, 3, 2> PHt = P3 * in.H.transpose();
  in.S_inverse = (in.H * PHt + m.covariance).inverse();
  in.passes = in.y.dot(in.S_inverse * in.y) <= threshold;
  return in;
}

bool ApplyHeightBounds(const HeightBounds& bounds, StateVector* x, const StateMatrix& P) {
  const double z = (*x)(2);
  if (!bounds.Outside(z)) return false;
  if (P(2, 2) > 0) *x += P.col(2) * ((bounds.Clamp(z) - z) / P(2, 2));
  (*x)(2) = bounds.Clamp(z);  // exactly on the bound, whatever the rounding
  return true;
}

bool LostTrackWatch::Observe(const Measurement& m, bool fused, const SensorModel& model,
                             const Eigen::Vector3d& estimate) {
  if (m.sensor != independent_) return false;
  if (fused) {
    gated_ = 0;
    last_refused_.reset();
    last_ruled_out_ = false;
    return false;
  }
  const bool rules_out = model.RulesOut(m, estimate);
  const bool agrees = last_refused_ && FixesAgree(*last_refused_, m, agreement_);
  const bool counts = std::isinf(agreement_) || agrees;
  const bool ruled_out_twice = rules_out && last_ruled_out_ && agrees;
  last_refused_ = m;
  last_ruled_out_ = rules_out;
  if (!counts) {
    gated_ = 0;
    return false;
  }
  if (gated_++ == 0) since_ = m.t;
  if (after_ <= 0) return false;
  if (!ruled_out_twice && (gated_ < 2 || m.t - since_ < after_)) return false;
  gated_ = 0;
  last_ruled_out_ = false;  // the restart's fix rules out nothing after it
  return true;
}

bool FixesAgree(const Measurement& a, const Measurement& b, double threshold) {
  const double dt = std::abs(b.t - a.t);
  const Eigen::Matrix2d C =
      a.covariance + b.covariance +
      DefaultProcessNoise(MotionModel::kRandomWalk) * dt * Eigen::Matrix2d::Identity();
  const Eigen::Vector2d d = b.z - a.z;
  return d.dot(C.ldlt().solve(d)) <= threshold;
}

EstimatorOptions RestartOptions(const EstimatorOptions& o, const SensorModel& model,
                                const Measurement& m, const Eigen::Vector3d& p) {
  EstimatorOptions restart = o;
  restart.initial_position = p;
  Eigen::Vector2d h;
  Eigen::Matrix<double, 2, 3> H;
  if (model.Predict(p, &h, &H))
    restart.initial_sigma_m = std::max(o.initial_sigma_m, (m.z - h).norm());
  return restart;
}

EstimatorOptions LocatedRestartOptions(const EstimatorOptions& o, const SensorModel& model,
                                       const Measurement& m, const Eigen::Vector3d& p) {
  // At the height the run began with, not the parted estimate's: a pod's height is what a
  // walk changes least, and an estimate that has lost the person has lost its height with it.
  const Eigen::Vector3d near(p.x(), p.y(), o.initial_position.z());
  Eigen::Vector3d located;
  if (!model.Locate(m, near, &located)) return RestartOptions(o, model, m, p);
  EstimatorOptions restart = o;
  restart.initial_position = located;
  return restart;
}

}  // namespace camsonar
