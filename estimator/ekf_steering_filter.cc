#include "estimator/ekf_steering_filter.h"

#include <algorithm>

namespace camsonar {

EkfSteeringFilter::EkfSteeringFilter(const SensorSuite& sensors, const EkfSteeringOptions& options)
    : sensors_(sensors), o_(options), watch_(options.independent, options.reset_after_s) {
  Start(o_.ekf);
}

void EkfSteeringFilter::Start(const EstimatorOptions& options) {
  ekf_.emplace(sensors_, options);
  // Only the newest step is ever read: streamed, the filter holds the history, not the run.
  ekf_->on_final = [](const StateEstimate&) {};
}

void EkfSteeringFilter::Add(const Measurement& m) {
  ekf_->Add(m);
  if (m.sensor != o_.independent || ekf_->steps().empty()) return;
  const Ekf::Step& st = ekf_->steps().back();
  const bool gated = st.t == m.t && !st.measurements.empty() &&
                     st.measurements.back().sensor == m.sensor && !st.fused.back();
  if (!watch_.Observe(m, !gated, sensors_.For(m.sensor), st.x.head<3>())) return;
  const EstimatorOptions restart =
      RestartOptions(o_.ekf, sensors_.For(m.sensor), m, st.x.head<3>());
  Start(restart);
  ekf_->Add(m);
  ++resets_;
}

bool EkfSteeringFilter::Predict(double t, Eigen::Vector3d* x, Eigen::Matrix3d* P) const {
  if (ekf_->steps().empty()) return false;
  const Ekf::Step& last = ekf_->steps().back();
  const double dt = std::max(0.0, t - last.t);
  const StateMatrix F = o_.ekf.motion.Transition(dt);
  const StateVector xp = F * last.x;
  const StateMatrix Pp = F * last.P * F.transpose() + o_.ekf.motion.ProcessNoise(dt);
  *x = xp.head<3>();
  *P = Pp.topLeftCorner<3, 3>();
  return true;
}

}  // namespace camsonar
