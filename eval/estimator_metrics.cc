#include "eval/estimator_metrics.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <map>

namespace camsonar {

void TrajectoryScore::Add(const StateEstimate& e, const Eigen::Vector3d& t) {
  if (!t.allFinite()) return;
  const Eigen::Vector3d err = e.x.head<3>() - t;
  abs_ += err.cwiseAbs();
  sq_ += err.cwiseProduct(err);
  nees_ += err.dot(Eigen::Matrix3d(e.P.topLeftCorner<3, 3>()).inverse() * err);
  ++n_;
}

void TrajectoryScore::AddBound(const Eigen::Vector3d& variances) {
  bound_ += variances;
  ++nb_;
}

AxisStats TrajectoryScore::Result() const {
  AxisStats s;
  s.n = n_;
  if (n_ == 0) return s;
  s.mae = abs_ / n_;
  s.rmse = (sq_ / n_).cwiseSqrt();
  s.nees = nees_ / n_;
  if (nb_ > 0) s.crlb_ratio = s.rmse.cwiseQuotient((bound_ / nb_).cwiseSqrt());
  return s;
}

TruthClockScore::TruthClockScore(const std::vector<TruthSample>& samples)
    : next_([&samples, i = size_t{0}](TruthSample* s) mutable {
        if (i == samples.size()) return false;
        *s = samples[i++];
        return true;
      }) {}

bool TruthClockScore::Pending() {
  if (!have_sample_ && !at_end_) {
    have_sample_ = next_(&sample_);
    at_end_ = !have_sample_;
  }
  return have_sample_;
}

void TruthClockScore::Score(const Eigen::Vector3d& held) {
  if (sample_.position.allFinite()) {
    abs_ += (held - sample_.position).cwiseAbs();
    ++n_;
  }
  have_sample_ = false;
}

void TruthClockScore::AddEstimate(double t, const Eigen::Vector3d& position) {
  // Samples before this estimate's time hold the previous one (this one, before the first).
  while (Pending() && sample_.t < t) Score(have_held_ ? held_ : position);
  held_ = position;
  have_held_ = true;
}

void TruthClockScore::Finish() {
  if (!have_held_) return;
  while (Pending()) Score(held_);
}

Eigen::Vector3d TruthClockScore::mae() const {
  return n_ > 0 ? Eigen::Vector3d(abs_ / n_) : Eigen::Vector3d::Constant(std::nan(""));
}

AxisStats EvaluateTrajectory(const EstimatorRun& r, const TruthTrack& truth,
                             const CramerRaoBounds* bounds) {
  if (truth.empty()) return AxisStats();
  std::map<double, size_t> bound_index;
  if (bounds)
    for (size_t i = 0; i < bounds->t.size(); ++i) bound_index[bounds->t[i]] = i;
  TrajectoryScore score;
  TruthClockScore clock(truth.samples());
  for (const StateEstimate& e : r.track) {
    clock.AddEstimate(e.t, e.x.head<3>());
    const Eigen::Vector3d t = truth.At(e.t);
    if (!t.allFinite()) continue;
    score.Add(e, t);
    if (bounds) {
      const auto it = bound_index.find(e.t);
      if (it != bound_index.end()) {
        const StateMatrix& B =
            r.smoothing ? bounds->smoothing[it->second] : bounds->filtering[it->second];
        score.AddBound(B.diagonal().head<3>());
      }
    }
  }
  clock.Finish();
  AxisStats stats = score.Result();
  stats.clock_mae = clock.mae();
  stats.clock_n = clock.n();
  return stats;
}

CramerRaoBounds BoundsAlongTruth(const std::vector<Measurement>& log, const TruthTrack& truth,
                                 const SensorSuite& sensors, const EstimatorOptions& eo,
                                 const Eigen::Vector3d& fallback_position) {
  return ComputeCramerRaoBounds(
      log, [&](double t) { return TrueStateAt(truth, t, eo, fallback_position); }, sensors, eo);
}

void PlanarErrors::Add(const Eigen::Vector2d& e, const Eigen::Matrix2d& q) {
  ++n;
  abs_sum += e.cwiseAbs();
  sq_sum += e.cwiseProduct(e);
  nees_sum += e.dot(q.inverse() * e);
}

Eigen::Vector2d PlanarErrors::Mae() const { return abs_sum / std::max<long>(1, n); }
Eigen::Vector2d PlanarErrors::Rmse() const { return (sq_sum / std::max<long>(1, n)).cwiseSqrt(); }
double PlanarErrors::MeanNees() const { return nees_sum / std::max<long>(1, n); }

}  // namespace camsonar
