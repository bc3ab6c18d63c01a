// A fixed-lag sliding-window smoother on Ceres: the states of the last L seconds, one per
// measurement time, with the motion and measurement residuals of problems/. A state leaving the
// window is marginalised into a Gaussian prior on its successor by the Schur complement of the
// window's information, linearised once at the estimate it leaves with (first-estimate
// Jacobians: the prior is never relinearised). Ceres has no marginalisation of its own.
//
// Outputs: each state's estimate when it leaves the window (the lag-L smoothed output) and, at
// every step, the newest state's estimate (the real-time output), each with its marginal
// covariance. With L longer than the run, Finish() gives the batch solution.
//
// Lost track: when the gate has refused every sonar fix for `reset_after_s` (at least two, each
// agreeing with the one before; LostTrackWatch), every state in the window is output and the
// window restarts where the last fix locates the person (LocatedRestartOptions); at once after
// two agreeing refused fixes that rule the estimate out (SensorModel::RulesOut).
#pragma once

#include <functional>
#include <vector>

#include "estimator/estimate.h"
#include "estimator/measurement_update.h"
#include "problems/trajectory_problem.h"

namespace camsonar {

class FixedLagSmoother {
 public:
  FixedLagSmoother(const SensorSuite& sensors, const EstimatorOptions& options, double lag_s,
                   const TrajectorySolveOptions& solve = FastSolveOptions());

  // Feed measurements in arrival order; one late by less than the window (and the history) is
  // inserted at its own time, an older one dropped and counted.
  void Add(const Measurement& m);
  // Ends the run: every state still in the window is output as smoothed by everything.
  void Finish();

  // Outputs go to these when set, else they are kept (lagged(), head()).
  std::function<void(const StateEstimate&)> on_lagged, on_head;
  const std::vector<StateEstimate>& lagged() const { return lagged_; }
  const std::vector<StateEstimate>& head() const { return head_; }
  EstimatorCounts counts() const { return counts_; }
  size_t window_size() const { return window_.size(); }
  size_t max_window_size() const { return max_window_; }
  // Wall time of each Add(), seconds.
  const std::vector<double>& step_seconds() const { return step_seconds_; }
  void set_record_step_times(bool on) { record_times_ = on; }
  // 0: never restart. Before the first Add().
  void set_reset_after_s(double seconds) {
    watch_ = LostTrackWatch(Sensor::kSonar, seconds, gate_);
  }
  static constexpr double kDefaultResetAfterS = 0.5;

  static TrajectorySolveOptions FastSolveOptions();

 private:
  void Marginalise();  // folds window_.front() into the prior on its successor
  void Restart(const Measurement& refused);
  void Emit(std::vector<StateEstimate>* into, const std::function<void(const StateEstimate&)>& sink,
            const StateEstimate& e);

  const SensorSuite& sensors_;
  EstimatorOptions options_;
  double lag_;
  TrajectorySolveOptions solve_;
  double gate_;
  std::vector<TrajectoryState> window_;
  GaussianPrior prior_;  // on window_.front()
  std::vector<StateEstimate> lagged_, head_;
  EstimatorCounts counts_;
  std::vector<double> step_seconds_;
  bool record_times_ = true;
  size_t max_window_ = 0;
  LostTrackWatch watch_{Sensor::kSonar, kDefaultResetAfterS, gate_};
  // The last real-time output, for gating the next measurement without a chain pass.
  bool have_head_ = false;
  double head_t_ = 0;
  StateMatrix head_P_;
};

}  // namespace camsonar
