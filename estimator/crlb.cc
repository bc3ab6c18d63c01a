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

CramerRaoBoundStream::CramerRaoBoundStream(const SensorSuite& sensors,
                                           const EstimatorOptions& options,
                                           std::function<StateVector(double)> truth,
                                           double lookahead_s)
    : sensors_(sensors), options_(options), truth_(std::move(truth)), lookahead_(lookahead_s) {}

void CramerRaoBoundStream::Add(const Measurement& m) {
  if (!IsFinite(m) || !sensors_.enabled(m.sensor)) return;
  if (m.t <= released_t_) {
    // Its time is already in the chain or before it: placing it would need the chain's past.
    // Only a measurement later than the history can get here, and the estimators drop those.
    auto it = std::find_if(chain_.begin(), chain_.end(),
                           [&](const TrajectoryState& s) { return s.t == m.t; });
    if (it != chain_.end()) {
      it->measurements.push_back(m);
    } else {
      ++left_out_;
    }
    return;
  }
  pending_[m.t].push_back(m);
  newest_t_ = std::max(newest_t_, m.t);
  Release(newest_t_ - options_.history_s);
  if (!chain_.empty() && chain_.back().t - chain_.front().t >= 2 * lookahead_) Process(false);
}

void CramerRaoBoundStream::Release(double before_t) {
  while (!pending_.empty() && pending_.begin()->first < before_t) {
    auto node = pending_.extract(pending_.begin());
    released_t_ = node.key();
    chain_.push_back({node.key(), truth_(node.key()), std::move(node.mapped())});
  }
}

void CramerRaoBoundStream::Process(bool final) {
  if (chain_.empty()) return;
  if (!have_prior_) {
    // As ComputeCramerRaoBounds: the initial prior, centred on the truth.
    prior_ = GaussianPrior::FromCovariance(chain_[0].x, InitialCovariance(options_));
    have_prior_ = true;
  }
  const MotionSpec& motion = options_.motion;
  const ChainInformation info = LineariseTrajectory(chain_, prior_, motion, sensors_);
  const std::vector<StateMatrix> filtering = FilteringInformation(info);
  const std::vector<StateMatrix> smoothing = MarginalCovariances(info);
  size_t done = chain_.size();
  if (!final) {
    done = 0;
    while (done < chain_.size() && chain_[done].t < chain_.back().t - lookahead_) ++done;
  }
  for (size_t k = 0; k < done; ++k) {
    if (on_bound) on_bound(chain_[k].t, StateMatrix(filtering[k].inverse()), smoothing[k]);
  }
  if (done == 0) return;
  if (done == chain_.size()) {
    chain_.clear();
    have_prior_ = false;
    return;
  }
  // The past, marginalised onto the first state kept: its predicted information
  // (F D^-1 F^T + Q)^-1 from the filtering information D of the state before it.
  const double dt = chain_[done].t - chain_[done - 1].t;
  const StateMatrix F = motion.Transition(dt);
  const StateMatrix predicted =
      F * filtering[done - 1].inverse() * F.transpose() + motion.ProcessNoise(dt);
  prior_ = GaussianPrior::FromCovariance(chain_[done].x, predicted);
  chain_.erase(chain_.begin(), chain_.begin() + static_cast<std::ptrdiff_t>(done));
}

void CramerRaoBoundStream::Finish() {
  Release(1e300);
  Process(true);
}

}  // namespace camsonar
