#include "estimator/fixed_lag_smoother.h"

#include <algorithm>
#include <chrono>

#include "estimator/measurement_update.h"

namespace camsonar {

TrajectorySolveOptions FixedLagSmoother::FastSolveOptions() {
  TrajectorySolveOptions o;
  o.max_iterations = 2;  // warm-started from the previous window: nearly converged after one step
  o.function_tolerance = 1e-12;
  o.sparse = true;
  o.solver = TrajectorySolver::kChain;  // a Ceres solve per step costs more than the step's budget
  return o;
}

FixedLagSmoother::FixedLagSmoother(const SensorSuite& sensors, const EstimatorOptions& options,
                                   double lag_s, const TrajectorySolveOptions& solve)
    : sensors_(sensors),
      options_(options),
      lag_(lag_s),
      solve_(solve),
      gate_(GateThreshold(options)) {
  solve_.height_bounds = options.height_bounds;
  prior_ = GaussianPrior::FromCovariance(InitialState(options), InitialCovariance(options));
}

void FixedLagSmoother::Emit(std::vector<StateEstimate>* into,
                            const std::function<void(const StateEstimate&)>& sink,
                            const StateEstimate& e) {
  if (sink) {
    sink(e);
  } else {
    into->push_back(e);
  }
}

void FixedLagSmoother::Add(const Measurement& m) {
  const auto start = std::chrono::steady_clock::now();
  if (!Admit(m, sensors_, &counts_)) return;
  const MotionSpec& motion = options_.motion;
  const std::optional<size_t> placed =
      PlaceInTime(&window_, m.t, options_.history_s, [&](size_t at) {
        // A new state, started from its predecessor's prediction (the prior's mean if first).
        if (at == 0) return TrajectoryState{m.t, InitialState(options_), {}};
        const TrajectoryState& before = window_[at - 1];
        return TrajectoryState{m.t, motion.Transition(m.t - before.t) * before.x, {}};
      });
  if (!placed) {
    ++counts_.late_dropped;  // its neighbours are already marginalised
    return;
  }
  const size_t k = *placed;
  // Gate against the state's marginal given the window so far. For the newest state that is
  // the last head covariance carried forward by the motion model; a late measurement inside the
  // window needs the chain's marginal.
  StateMatrix P;
  if (k + 1 == window_.size() && have_head_) {
    const double dt = window_[k].t - head_t_;
    P = dt > 0 ? StateMatrix(motion.Transition(dt) * head_P_ * motion.Transition(dt).transpose() +
                             motion.ProcessNoise(dt))
               : head_P_;
  } else if (k + 1 == window_.size()) {
    P = InitialCovariance(options_);
  } else {
    P = MarginalCovariances(LineariseTrajectory(window_, prior_, motion, sensors_, solve_))[k];
  }
  const bool passes = ComputeInnovation(sensors_.For(m.sensor), m, window_[k].x.head<3>(),
                                        P.topLeftCorner<3, 3>(), gate_)
                          .passes;
  if (passes) {
    window_[k].measurements.push_back(m);
    ++counts_.fused;
  } else {
    ++counts_.gated;
  }
  // Only the newest state restarts the window (a late measurement's successors would be lost).
  if (k + 1 == window_.size() &&
      watch_.Observe(m, passes, sensors_.For(m.sensor), window_[k].x.head<3>()))
    Restart(m);
  // One linearisation at the solution gives every marginal: the newest state's for the real-time
  // output, the oldest's for the lagged output.
  ChainInformation at_solution;
  SolveTrajectory(&window_, prior_, motion, sensors_, solve_, &at_solution);
  std::vector<StateMatrix> cov = MarginalCovariances(at_solution);
  head_t_ = window_.back().t;
  head_P_ = cov.back();
  have_head_ = true;
  Emit(&head_, on_head, {window_.back().t, window_.back().x, cov.back()});
  size_t leaving = 0;
  while (window_.size() - leaving > 1 && window_[leaving].t < window_.back().t - lag_) ++leaving;
  if (leaving > 0) {
    for (size_t i = 0; i < leaving; ++i) {
      // After the first, each leaving state's marginal must include what the prior now holds;
      // with the prior exact (Schur complement), the marginals computed above still apply.
      Emit(&lagged_, on_lagged, {window_[0].t, window_[0].x, cov[i]});
      Marginalise();
    }
  }
  max_window_ = std::max(max_window_, window_.size());
  if (record_times_) {
    step_seconds_.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
}

void FixedLagSmoother::Marginalise() {
  const MotionSpec& motion = options_.motion;
  // The factors that touch state 0 (its prior, its measurements, the motion to state 1),
  // linearised at the current estimate, and the Schur complement onto state 1:
  //   H' = H11 - H10 H00^-1 H01,  g' = g1 - H10 H00^-1 g0,  prior mean x1 - H'^-1 g'.
  std::vector<TrajectoryState> pair = {window_[0], {window_[1].t, window_[1].x, {}}};
  const ChainInformation info = LineariseTrajectory(pair, prior_, motion, sensors_, solve_);
  const StateMatrix H00inv = info.diag[0].inverse();
  const StateMatrix& H01 = info.upper[0];
  StateMatrix Hm = info.diag[1] - H01.transpose() * H00inv * H01;
  Hm = 0.5 * (Hm + Hm.transpose());
  const StateVector gm = info.gradient[1] - H01.transpose() * (H00inv * info.gradient[0]);
  prior_.mean = window_[1].x - Hm.inverse() * gm;
  prior_.sqrt_information = SqrtOfInformation(Eigen::MatrixXd(Hm));
  window_.erase(window_.begin());
}

void FixedLagSmoother::Restart(const Measurement& refused) {
  // Everything solved so far goes out as it stands (its covariance from the last solution, which
  // the refused measurement did not change); the window starts afresh at the refused
  // measurement's time, where that measurement locates the person.
  const ChainInformation info =
      LineariseTrajectory(window_, prior_, options_.motion, sensors_, solve_);
  const std::vector<StateMatrix> cov = MarginalCovariances(info);
  TrajectoryState newest = window_.back();
  for (size_t k = 0; k + 1 < window_.size(); ++k)
    Emit(&lagged_, on_lagged, {window_[k].t, window_[k].x, cov[k]});
  const EstimatorOptions restart =
      LocatedRestartOptions(options_, sensors_.For(refused.sensor), refused, newest.x.head<3>());
  prior_ = GaussianPrior::FromCovariance(InitialState(restart), InitialCovariance(restart));
  // As the steering filter's restart, from the fix alone: what else was fused at that time was
  // fused against the parted estimate.
  // The others at that time are dropped (counted as gated) and the refused fix is fused.
  counts_.gated += static_cast<long>(newest.measurements.size()) - 1;
  counts_.fused -= static_cast<long>(newest.measurements.size()) - 1;
  newest.x = InitialState(restart);
  newest.measurements.assign(1, refused);
  window_.assign(1, newest);
  ++counts_.restarts;
}

void FixedLagSmoother::Finish() {
  if (window_.empty()) return;
  const ChainInformation info =
      LineariseTrajectory(window_, prior_, options_.motion, sensors_, solve_);
  const std::vector<StateMatrix> cov = MarginalCovariances(info);
  for (size_t k = 0; k < window_.size(); ++k)
    Emit(&lagged_, on_lagged, {window_[k].t, window_[k].x, cov[k]});
  window_.clear();
}

}  // namespace camsonar
