// What the EKF and the fixed-lag smoother share about taking a measurement in: where in time it
// goes (late measurements inserted at their own time, within the history), and the chi-square
// gate on its innovation.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <optional>
#include <vector>

#include "problems/sensor_models.h"

namespace camsonar {

// The index, among `states` sorted by their member t, of the state at time t: an existing one,
// or one made by make(k) and inserted at k. Nothing (too late) when t is before the first state
// or more than history_s before the newest; their neighbours are gone.
template <typename State, typename Make>
std::optional<size_t> PlaceInTime(std::vector<State>* states, double t, double history_s,
                                  Make make) {
  if (!states->empty() && (t < states->front().t || t < states->back().t - history_s))
    return std::nullopt;
  auto it = std::lower_bound(states->begin(), states->end(), t,
                             [](const State& s, double v) { return s.t < v; });
  const size_t k = static_cast<size_t>(it - states->begin());
  if (k == states->size() || (*states)[k].t != t) states->insert(states->begin() + k, make(k));
  return k;
}

// The innovation of m at position x with position covariance P3, and the gate's verdict.
struct Innovation {
  Eigen::Vector2d y = Eigen::Vector2d::Zero();  // z - h(x)
  Eigen::Matrix<double, 2, 3> H = Eigen::Matrix<double, 2, 3>::Zero();
  Eigen::Matrix2d S_inverse = Eigen::Matrix2d::Zero();  // (H P3 H^T + R)^-1
  bool defined = false;                                 // the model is defined at x
  bool passes = false;  // defined, and y^T S^-1 y within the threshold
};
// The threshold is GateThreshold(options) (+inf: no gate).
Innovation ComputeInnovation(const SensorModel& model, const Measurement& m,
                             const Eigen::Vector3d& x, const Eigen::Matrix3d& P3, double threshold);

}  // namespace camsonar
