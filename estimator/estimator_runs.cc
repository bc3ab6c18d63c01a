#include "estimator/estimator_runs.h"

#include <chrono>
#include <optional>

#include "estimator/batch_smoother.h"
#include "estimator/ekf.h"
#include "estimator/rts.h"

namespace camsonar {
namespace {
using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
}  // namespace

const EnumNames<EstimatorKind>& EstimatorKindNames() {
  static const EnumNames<EstimatorKind> names = {{"ekf", EstimatorKind::kEkf},
                                                 {"rts", EstimatorKind::kRts},
                                                 {"fixed_lag", EstimatorKind::kFixedLag},
                                                 {"batch", EstimatorKind::kBatch}};
  return names;
}

std::vector<EstimatorRun> RunEstimators(const std::vector<Measurement>& log,
                                        const SensorSuite& sensors, const EstimatorRunOptions& o) {
  const EstimatorOptions& eo = o.estimator;
  auto want = [&](EstimatorKind k) { return o.which.count(k) > 0; };
  std::vector<EstimatorRun> runs;
  auto t0 = Clock::now();
  Ekf ekf(sensors, eo);
  ekf.Reserve(log.size());
  ekf.set_reset_after_s(o.ekf_reset_after_s);
  for (const Measurement& m : log) ekf.Add(m);
  const double ekf_s = Since(t0);
  if (want(EstimatorKind::kEkf))
    runs.push_back({"ekf", ekf.Filtered(), ekf.counts(), ekf_s, false});
  // RTS and batch start from the EKF's steps (and its gate's decisions) without the restart:
  // they see the whole run, and a chain cut at each restart cost them more on the hard scenes
  // than it gained on the others (docs/estimators.md). Where it did not restart, that is the
  // same filter.
  std::optional<Ekf> unrestarted;
  const bool smooth = want(EstimatorKind::kRts) || want(EstimatorKind::kBatch);
  t0 = Clock::now();
  if (smooth && ekf.counts().restarts > 0) {
    unrestarted.emplace(sensors, eo);
    unrestarted->Reserve(log.size());
    for (const Measurement& m : log) unrestarted->Add(m);
  }
  const Ekf& chain = unrestarted ? *unrestarted : ekf;
  std::vector<StateEstimate> rts;
  if (smooth) {
    rts = RtsSmooth(chain.steps(), eo.motion, eo.height_bounds);
    if (want(EstimatorKind::kRts)) runs.push_back({"rts", rts, chain.counts(), Since(t0), true});
  }
  if (want(EstimatorKind::kBatch)) {
    t0 = Clock::now();
    BatchResult b = BatchSmooth(chain.steps(), rts, sensors, eo, o.batch_solve);
    runs.push_back({"batch", std::move(b.estimates), chain.counts(), Since(t0), true});
  }
  if (want(EstimatorKind::kFixedLag)) {
    t0 = Clock::now();
    FixedLagSmoother fl(sensors, eo, o.lag_s, o.fixed_lag_solve);
    fl.set_reset_after_s(o.fixed_lag_reset_after_s);
    for (const Measurement& m : log) fl.Add(m);
    fl.Finish();
    const double s = Since(t0);
    runs.push_back({"fixed_lag", fl.lagged(), fl.counts(), s, true});
    runs.push_back({"fixed_lag_head", fl.head(), fl.counts(), s, false});
  }
  return runs;
}

}  // namespace camsonar
