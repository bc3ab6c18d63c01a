// Every estimator on one measurement log: the paper's EKF (with the lost-track restart), RTS over
// its steps (those of the EKF without the restart, where it restarted), the batch smoother
// started from RTS, and the fixed-lag smoother (its lagged and real-time outputs), each with its
// counts and wall time, for comparison against each other and the truth.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "estimator/ekf.h"
#include "estimator/estimate.h"
#include "estimator/fixed_lag_smoother.h"
#include "io/enum_names.h"
#include "problems/trajectory_problem.h"

namespace camsonar {

enum class EstimatorKind { kEkf, kRts, kFixedLag, kBatch };
const EnumNames<EstimatorKind>& EstimatorKindNames();  // ekf, rts, fixed_lag, batch
inline const char* EstimatorKindName(EstimatorKind k) { return NameOf(EstimatorKindNames(), k); }

struct EstimatorRunOptions {
  std::set<EstimatorKind> which = {EstimatorKind::kEkf, EstimatorKind::kRts,
                                   EstimatorKind::kFixedLag, EstimatorKind::kBatch};
  EstimatorOptions estimator;
  double lag_s = 2.0;  // the fixed-lag smoother's window
  double fixed_lag_reset_after_s = FixedLagSmoother::kDefaultResetAfterS;  // 0: never
  double ekf_reset_after_s = Ekf::kDefaultResetAfterS;  // 0: never (RTS and batch: never)
  TrajectorySolveOptions batch_solve;
  TrajectorySolveOptions fixed_lag_solve = FixedLagSmoother::FastSolveOptions();
};

struct EstimatorRun {
  std::string name;  // ekf, rts, batch, fixed_lag, fixed_lag_head
  std::vector<StateEstimate> track;
  EstimatorCounts counts;
  double seconds = 0;
  bool smoothing = false;  // which Cramer-Rao bound it is held to
};

std::vector<EstimatorRun> RunEstimators(const std::vector<Measurement>& log,
                                        const SensorSuite& sensors,
                                        const EstimatorRunOptions& options);

}  // namespace camsonar
