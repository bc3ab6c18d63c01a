#include "estimator/crlb.h"

#include <algorithm>
#include <map>

namespace camsonar {

CramerRaoBounds ComputeCramerRaoBounds(const std::vector<Measurement>& measurements,
                                       const std::function<StateVector(double)>& truth,
                                       const SensorSuite& sensors,
                                       const EstimatorOptions& options) {
  std::map<double, std::vector<Measurement>> by_time;
  for (const Measurement& m : measurements) {
    if (IsFinite(m) && sensors.enabled(m.sensor)) by_time[m.t].push_back(m);
  }
  std::vector<TrajectoryState> states;
  for (auto& [t, ms] : by_time) states.push_back({t, truth(t), ms});
  // The prior is centred on the truth: only its information matters here.
  const GaussianPrior prior = GaussianPrior::FromCovariance(
      states.empty() ? InitialState(options) : states[0].x, InitialCovariance(options));
  const ChainInformation info = LineariseTrajectory(states, prior, options.motion, sensors);
  CramerRaoBounds b;
  for (const auto& s : states) b.t.push_back(s.t);
  for (const StateMatrix& D : FilteringInformation(info)) b.filtering.push_back(D.inverse());
  b.smoothing = MarginalCovariances(info);
  return b;
}

}  // namespace camsonar
