#include "estimator/ekf.h"

#include <algorithm>
#include <limits>

#include "estimator/measurement_update.h"

namespace camsonar {

Ekf::Ekf(const SensorSuite& sensors, const EstimatorOptions& options)
    : sensors_(sensors), options_(options), gate_(GateThreshold(options)) {}

bool Ekf::Update(const Measurement& m, StateVector* x, StateMatrix* P) const {
  // eq. (correction), with the Joseph form for the covariance.
  const Innovation in =
      ComputeInnovation(sensors_.For(m.sensor), m, x->head<3>(), P->topLeftCorner<3, 3>(), gate_);
  if (!in.passes) return false;
  const int d = static_cast<int>(x->size());
  Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, 6> H =
      Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, 6>::Zero(2, d);
  H.leftCols<3>() = in.H;
  const Eigen::Matrix<double, Eigen::Dynamic, 2, 0, 6, 2> PHt = (*P) * H.transpose();
  const Eigen::Matrix<double, Eigen::Dynamic, 2, 0, 6, 2> K = PHt * in.S_inverse;
  *x += K * in.y;
  StateMatrix IKH = StateMatrix::Identity(d, d) - K * H;
  *P = IKH * (*P) * IKH.transpose() + K * m.covariance * K.transpose();
  *P = 0.5 * (*P + P->transpose());
  return true;
}

void Ekf::Apply(Step* step, const StateVector& x0, const StateMatrix& P0, double t0) {
  // eq. (prediction): x_k = F x_{k-1}, P_k = F P F^T + R (t_k - t_{k-1}).
  const double dt = step->t - t0;
  if (!step->restarted) {  // a restarted step keeps the restart's prior (Restart)
    if (dt > 0) {
      const StateMatrix F = options_.motion.Transition(dt);
      step->x_pred = F * x0;
      step->P_pred = F * P0 * F.transpose() + options_.motion.ProcessNoise(dt);
    } else {
      step->x_pred = x0;
      step->P_pred = P0;
    }
  }
  step->x = step->x_pred;
  step->P = step->P_pred;
  step->gated = 0;
  step->fused.assign(step->measurements.size(), 0);
  for (size_t i = 0; i < step->measurements.size(); ++i) {
    step->fused[i] = Update(step->measurements[i], &step->x, &step->P);
    step->gated += !step->fused[i];
  }
  ApplyHeightBounds(options_.height_bounds, &step->x, step->P);
}

void Ekf::Add(const Measurement& m) {
  if (!Admit(m, sensors_, &counts_)) return;
  const std::optional<size_t> k = PlaceInTime(&steps_, m.t, options_.history_s, [&](size_t) {
    Step s;
    s.t = m.t;
    return s;
  });
  if (!k) {
    ++counts_.late_dropped;
    return;
  }
  steps_[*k].measurements.push_back(m);
  // Everything from there on is re-applied.
  for (size_t j = *k; j < steps_.size(); ++j) {
    if (j == 0) {
      Apply(&steps_[0], InitialState(options_), InitialCovariance(options_), steps_[0].t);
    } else {
      Apply(&steps_[j], steps_[j - 1].x, steps_[j - 1].P, steps_[j - 1].t);
    }
  }
  // Only the newest step restarts (a late measurement's successors were fused after it).
  if (*k + 1 == steps_.size()) {
    // m is the step's last measurement, so the step's estimate is the one m was gated against.
    if (watch_.Observe(m, steps_[*k].fused.back(), sensors_.For(m.sensor), steps_[*k].x.head<3>()))
      Restart(&steps_[*k], m);
  }
  if (on_final) ReleaseFinalSteps(steps_.back().t - options_.history_s);
}

void Ekf::Restart(Step* step, const Measurement& refused) {
  const EstimatorOptions restart =
      LocatedRestartOptions(options_, sensors_.For(refused.sensor), refused, step->x.head<3>());
  // As the fixed-lag smoother's restart, from the fix alone: what else was fused at that time
  // was fused against the parted estimate, and is dropped (counted as gated).
  counts_.gated += static_cast<long>(step->measurements.size()) - 1;
  step->measurements.assign(1, refused);
  step->restarted = true;
  step->x_pred = InitialState(restart);
  step->P_pred = InitialCovariance(restart);
  Apply(step, step->x_pred, step->P_pred, step->t);
  ++counts_.restarts;
}

void Ekf::ReleaseFinalSteps(double horizon) {
  // A step older than the newest by more than the history is final: PlaceInTime refuses any
  // measurement before it. The newest final step stays as the predecessor a late measurement
  // is re-applied from; the ones before it are dropped in batches (erasing from the front of
  // a vector is linear).
  while (finalised_ < steps_.size() && steps_[finalised_].t < horizon) {
    const Step& s = steps_[finalised_++];
    on_final({s.t, s.x, s.P});
  }
  if (finalised_ > 256) {
    const size_t drop = finalised_ - 1;
    for (size_t i = 0; i < drop; ++i) {
      dropped_gated_ += steps_[i].gated;
      dropped_fused_ += static_cast<long>(steps_[i].measurements.size()) - steps_[i].gated;
    }
    steps_.erase(steps_.begin(), steps_.begin() + static_cast<std::ptrdiff_t>(drop));
    finalised_ = 1;
  }
}

void Ekf::Finish() {
  if (on_final) ReleaseFinalSteps(std::numeric_limits<double>::infinity());
}

std::vector<StateEstimate> Ekf::Filtered() const {
  std::vector<StateEstimate> out;
  out.reserve(steps_.size());
  for (const Step& s : steps_) out.push_back({s.t, s.x, s.P});
  return out;
}

EstimatorCounts Ekf::counts() const {
  EstimatorCounts c = counts_;
  c.gated += dropped_gated_;
  c.fused += dropped_fused_;
  for (const Step& s : steps_) {
    c.gated += s.gated;
    c.fused += static_cast<long>(s.measurements.size()) - s.gated;
  }
  return c;
}

}  // namespace camsonar
