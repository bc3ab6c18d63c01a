#include "estimator/batch_smoother.h"

namespace camsonar {

BatchResult BatchSmooth(const std::vector<Ekf::Step>& steps,
                        const std::vector<StateEstimate>& initial, const SensorSuite& sensors,
                        const EstimatorOptions& options, const TrajectorySolveOptions& solve) {
  BatchResult out;
  out.estimates.resize(steps.size());
  out.summary.converged = true;
  TrajectorySolveOptions bounded = solve;
  bounded.height_bounds = options.height_bounds;
  // One problem per chain: the run's, and one from each restart of the EKF after a lost track
  // (its prior the restart's), as RTS does.
  for (size_t begin = 0; begin < steps.size();) {
    size_t end = begin + 1;
    while (end < steps.size() && !steps[end].restarted) ++end;
    std::vector<TrajectoryState> states(end - begin);
    for (size_t k = begin; k < end; ++k) {
      TrajectoryState& s = states[k - begin];
      s.t = steps[k].t;
      s.x = initial[k].x;
      for (size_t i = 0; i < steps[k].measurements.size(); ++i) {
        if (steps[k].fused[i]) s.measurements.push_back(steps[k].measurements[i]);
      }
    }
    const GaussianPrior prior =
        steps[begin].restarted
            ? GaussianPrior::FromCovariance(steps[begin].x_pred, steps[begin].P_pred)
            : GaussianPrior::FromCovariance(InitialState(options), InitialCovariance(options));
    const TrajectorySolveSummary summary =
        SolveTrajectory(&states, prior, options.motion, sensors, bounded);
    out.summary.iterations += summary.iterations;
    out.summary.converged = out.summary.converged && summary.converged;
    out.summary.final_cost += summary.final_cost;
    const std::vector<StateMatrix> cov =
        MarginalCovariances(LineariseTrajectory(states, prior, options.motion, sensors, bounded));
    for (size_t k = begin; k < end; ++k)
      out.estimates[k] = {states[k - begin].t, states[k - begin].x, cov[k - begin]};
    begin = end;
  }
  return out;
}

}  // namespace camsonar
