#include "estimator/batch_smoother.h"

namespace camsonar {

BatchResult BatchSmooth(const std::vector<Ekf::Step>& steps,
                        const std::vector<StateEstimate>& initial, const SensorSuite& sensors,
                        const EstimatorOptions& options, const TrajectorySolveOptions& solve) {
  BatchResult out;
  std::vector<TrajectoryState> states(steps.size());
  for (size_t k = 0; k < steps.size(); ++k) {
    states[k].t = steps[k].t;
    states[k].x = initial[k].x;
    for (size_t i = 0; i < steps[k].measurements.size(); ++i) {
      if (steps[k].fused[i]) states[k].measurements.push_back(steps[k].measurements[i]);
    }
  }
  const GaussianPrior prior =
      GaussianPrior::FromCovariance(InitialState(options), InitialCovariance(options));
  TrajectorySolveOptions bounded = solve;
  bounded.height_bounds = options.height_bounds;
  out.summary = SolveTrajectory(&states, prior, options.motion, sensors, bounded);
  const std::vector<StateMatrix> cov =
      MarginalCovariances(LineariseTrajectory(states, prior, options.motion, sensors, bounded));
  out.estimates.resize(states.size());
  for (size_t k = 0; k < states.size(); ++k) out.estimates[k] = {states[k].t, states[k].x, cov[k]};
  return out;
}

}  // namespace camsonar
