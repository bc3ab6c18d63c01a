#include "eval/estimator_metrics.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <map>

namespace camsonar {

AxisStats EvaluateTrajectory(const EstimatorRun& r, const TruthTrack& truth,
                             const CramerRaoBounds* bounds) {
  AxisStats s;
  if (truth.empty()) return s;
  std::map<double, size_t> bound_index;
  if (bounds)
    for (size_t i = 0; i < bounds->t.size(); ++i) bound_index[bounds->t[i]] = i;
  Eigen::Vector3d abs = Eigen::Vector3d::Zero(), sq = abs, bound = abs;
  double nees = 0;
  long nb = 0;
  for (const StateEstimate& e : r.track) {
    const Eigen::Vector3d t = truth.At(e.t);
    if (!t.allFinite()) continue;
    const Eigen::Vector3d err = e.x.head<3>() - t;
    abs += err.cwiseAbs();
    sq += err.cwiseProduct(err);
    nees += err.dot(Eigen::Matrix3d(e.P.topLeftCorner<3, 3>()).inverse() * err);
    ++s.n;
    if (bounds) {
      const auto it = bound_index.find(e.t);
      if (it != bound_index.end()) {
        const StateMatrix& B =
            r.smoothing ? bounds->smoothing[it->second] : bounds->filtering[it->second];
        bound += B.diagonal().head<3>();
        ++nb;
      }
    }
  }
  if (s.n == 0) return s;
  s.mae = abs / s.n;
  s.rmse = (sq / s.n).cwiseSqrt();
  s.nees = nees / s.n;
  if (nb > 0) s.crlb_ratio = s.rmse.cwiseQuotient((bound / nb).cwiseSqrt());
  return s;
}

CramerRaoBounds BoundsAlongTruth(const std::vector<Measurement>& log, const TruthTrack& truth,
                                 const SensorSuite& sensors, const EstimatorOptions& eo,
                                 const Eigen::Vector3d& fallback_position) {
  return ComputeCramerRaoBounds(
      log,
      [&](double t) {
        StateVector x = StateVector::Zero(eo.motion.dim());
        x.head<3>() = truth.At(t);
        if (eo.motion.dim() == 6) x.tail<3>() = truth.Velocity(t);
        if (!x.allFinite()) x.head<3>() = fallback_position;
        return x;
      },
      sensors, eo);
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
