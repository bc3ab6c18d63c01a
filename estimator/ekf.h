// The paper's sequential EKF (eqs. prediction, correction): each measurement, camera or sonar,
// is fused when it arrives, in timestamp order. A measurement that arrives late (taken before
// the newest fused one) is fused at its own time by rewinding to the state before it and
// re-applying what followed, as long as it is within the history; older ones are dropped and
// counted. Joseph-form covariance update, chi-square gating, symmetric positive-definite
// covariance, no NaN.
#pragma once

#include <functional>
#include <vector>

#include "estimator/estimate.h"
#include "estimator/measurement_update.h"
#include "problems/sensor_models.h"

namespace camsonar {

class Ekf {
 public:
  Ekf(const SensorSuite& sensors, const EstimatorOptions& options);

  // Feed measurements in arrival order.
  void Add(const Measurement& m);
  // Whole-run use (no on_final): room for a step per measurement of a log of this size, so the
  // store is not copied as it grows. Each copy of a long run's steps moved megabytes and, on
  // fresh pages, faulted them in; it was most of the filter's time (BM_EkfUpdates).
  void Reserve(size_t measurements) { steps_.reserve(measurements); }

  // Streaming: when set, each step is passed here once no late measurement can change it any
  // more (older than the newest step by more than the history) and is then dropped, so memory
  // is bounded by the history, not the run; Finish() passes the rest. steps() and Filtered() then
  // hold only the steps still open. RTS and the batch smoother need every step: leave it unset.
  std::function<void(const StateEstimate&)> on_final;
  void Finish();

  // Lost track (LostTrackWatch): when the gate has refused every sonar fix for this long (at
  // least two, each agreeing with the one before), the filter restarts at the position the last
  // one gives (LocatedRestartOptions) and fuses it alone; that step's prediction is the restart
  // prior, so RTS and the batch smoother, given these steps, begin a new chain there. Two
  // agreeing refused fixes that rule the estimate out (SensorModel::RulesOut) restart it at
  // once. 0 (the default): never.
  void set_reset_after_s(double seconds) {
    watch_ = LostTrackWatch(Sensor::kSonar, seconds, gate_);
  }
  static constexpr double kDefaultResetAfterS = 0.5;  // what `track` and `study` use

  // One entry per distinct measurement time: the filtered estimate after all measurements at
  // that time, and the prediction before them (what RTS needs).
  struct Step {
    double t = 0;
    StateVector x_pred, x;
    StateMatrix P_pred, P;
    std::vector<Measurement> measurements;  // fused or gated here, in the order applied
    std::vector<char> fused;                // per measurement: passed the gate and was fused
    int gated = 0;
    // A restart after a lost track: x_pred and P_pred are the restart's prior, not the motion
    // from the step before, and stay so when the step is re-applied.
    bool restarted = false;
  };
  const std::vector<Step>& steps() const { return steps_; }
  std::vector<StateEstimate> Filtered() const;
  EstimatorCounts counts() const;
  const EstimatorOptions& options() const { return options_; }

 private:
  void Apply(Step* step, const StateVector& x0, const StateMatrix& P0, double t0);
  bool Update(const Measurement& m, StateVector* x, StateMatrix* P) const;
  void Restart(Step* step, const Measurement& refused);

  const SensorSuite& sensors_;
  EstimatorOptions options_;
  double gate_;
  LostTrackWatch watch_{Sensor::kSonar, 0, gate_};
  std::vector<Step> steps_;
  void ReleaseFinalSteps(double horizon);  // passes on every step before it

  EstimatorCounts counts_;  // late, rejected and disabled; fused and gated come from steps_
  // Streaming: how many steps at the front were passed to on_final, and the fused and gated
  // counts of those dropped.
  size_t finalised_ = 0;
  long dropped_fused_ = 0, dropped_gated_ = 0;
};

}  // namespace camsonar
