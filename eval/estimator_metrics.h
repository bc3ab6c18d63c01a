// How close an estimator's trajectory is to the truth: per-axis mean absolute error and RMSE,
// the mean NEES (is its covariance honest?), and the RMSE over the Cramer-Rao bound at the same
// times (how far from the best any estimator could do).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "estimator/crlb.h"
#include "estimator/estimator_runs.h"
#include "eval/truth.h"

namespace camsonar {

struct AxisStats {
  Eigen::Vector3d mae = Eigen::Vector3d::Constant(std::nan("")), rmse = mae, crlb_ratio = mae;
  double nees = std::nan("");
  long n = 0;  // estimates with truth at their time
  // On the truth's clock (TruthClockScore): per-axis mean absolute error over truth samples.
  Eigen::Vector3d clock_mae = Eigen::Vector3d::Constant(std::nan(""));
  long clock_n = 0;  // truth samples scored
};

// The truth's clock: every truth sample scored against the estimate the estimator holds at its
// time (its latest at or before it; its first, before it starts), i.e. what the robot believes
// at every instant. The estimators of one run share its truth samples, so their figures compare
// like with like whatever instants each emits at: a camera-only track falls silent while the
// tracker has lost the person and a sonar-only one between fixes, and scored as emitted those
// stretches count for nothing (docs/estimators.md).
class TruthClockScore {
 public:
  // The truth's samples in time order, one per call; false at the end.
  using TruthSource = std::function<bool(TruthSample*)>;
  explicit TruthClockScore(TruthSource next_truth) : next_(std::move(next_truth)) {}
  // The samples of a truth held in memory, which must outlive the score.
  explicit TruthClockScore(const std::vector<TruthSample>& samples);
  // Estimates in time order.
  void AddEstimate(double t, const Eigen::Vector3d& position);
  // Scores the samples left against the last estimate (none without an estimate).
  void Finish();
  Eigen::Vector3d mae() const;  // NaN when nothing was scored
  long n() const { return n_; }

 private:
  bool Pending();  // a truth sample waits in sample_
  void Score(const Eigen::Vector3d& held);

  TruthSource next_;
  TruthSample sample_;
  bool have_sample_ = false, at_end_ = false, have_held_ = false;
  Eigen::Vector3d held_ = Eigen::Vector3d::Zero(), abs_ = held_;
  long n_ = 0;
};

// AxisStats accumulated one estimate at a time (EvaluateTrajectory and the streaming track).
class TrajectoryScore {
 public:
  // An estimate and the truth at its time (skipped when the truth is not finite).
  void Add(const StateEstimate& e, const Eigen::Vector3d& truth);
  // The Cramer-Rao bound's position variances at the time of an added estimate.
  void AddBound(const Eigen::Vector3d& variances);
  AxisStats Result() const;

 private:
  Eigen::Vector3d abs_ = Eigen::Vector3d::Zero(), sq_ = abs_, bound_ = abs_;
  double nees_ = 0;
  long n_ = 0, nb_ = 0;
};

// `bounds` may be null (no ratio); run.smoothing picks the smoothing or the filtering bound.
AxisStats EvaluateTrajectory(const EstimatorRun& run, const TruthTrack& truth,
                             const CramerRaoBounds* bounds);

// The true state at t the bounds are linearised at: position (and, for constant velocity, the
// velocity) from `truth` (a TruthTrack or TruthStream), `fallback_position` where it has none.
template <typename Truth>
StateVector TrueStateAt(Truth& truth, double t, const EstimatorOptions& options,
                        const Eigen::Vector3d& fallback_position) {
  StateVector x = StateVector::Zero(options.motion.dim());
  x.template head<3>() = truth.At(t);
  if (options.motion.dim() == 6) x.template tail<3>() = truth.Velocity(t);
  if (!x.allFinite()) x.template head<3>() = fallback_position;
  return x;
}

// The bounds along the true trajectory, at the log's measurement times; where the truth has no
// sample, `fallback_position` stands in.
CramerRaoBounds BoundsAlongTruth(const std::vector<Measurement>& log, const TruthTrack& truth,
                                 const SensorSuite& sensors, const EstimatorOptions& options,
                                 const Eigen::Vector3d& fallback_position);

// Errors of 2-D fixes (the sonar's (x_U, y_U)) with their covariances.
struct PlanarErrors {
  long n = 0;
  Eigen::Vector2d abs_sum = Eigen::Vector2d::Zero(), sq_sum = Eigen::Vector2d::Zero();
  double nees_sum = 0;
  void Add(const Eigen::Vector2d& error, const Eigen::Matrix2d& covariance);
  Eigen::Vector2d Mae() const;
  Eigen::Vector2d Rmse() const;
  double MeanNees() const;
};

}  // namespace camsonar
