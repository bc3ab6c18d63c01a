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

AxisStats EvaluateTrajectory(const EstimatorRun& r, const TruthTrack& truth,
                             const CramerRaoBounds* bounds) {
  if (truth.empty()) return AxisStats();
  std::map<double, size_t> bound_index;
  if (bounds)
    for (size_t i = 0; i < bounds->t.size(); ++i) bound_index[bounds->t[i]] = i;
  TrajectoryScore score;
  for (const StateEstimate& e : r.track) {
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
  return score.Result();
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
