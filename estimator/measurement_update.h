// What the EKF and the fixed-lag smoother share about taking a measurement in: where in time it
// goes (late measurements inserted at their own time, within the history), the chi-square gate
// on its innovation, and the restart when the gate has refused the independent sensor too long.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <limits>
#include <optional>
#include <vector>

#include "estimator/estimate.h"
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

// The height bounds as the EKF takes them (problems/height_bounds.h): when the estimate's z lies
// outside the range, the estimate is projected onto the bound it crossed, x + P e_z (b - z) /
// P_zz (the mean given z = b), and P is kept: the bound says where the pod cannot be, not how
// well the rest is known, and a covariance shrunk to the bound would refuse the camera when it
// finds the person again. Inside the range nothing changes. True when it acted.
bool ApplyHeightBounds(const HeightBounds& bounds, StateVector* x, const StateMatrix& P);

// The safeguard against a lost track. Once an estimate has parted from the person (the tracker
// on a distractor, or a smoother's solve drawn to the singular camera centre), the measurements
// that would bring it back are the ones its gate refuses, and an over-confident estimate refuses
// them for good. When every measurement of the independent sensor over `after_s` (at least two)
// has failed the gate, the estimator restarts (RestartOptions, LocatedRestartOptions) and fuses
// the last of them. With an `agreement` threshold (FixesAgree), a refused measurement counts only
// if it agrees with the refused one before it: a person the estimate has lost, not the scattered
// fixes of a blocked path or an interfering pod. Infinite: every refused one counts.
// A refused measurement that rules the estimate out (SensorModel::RulesOut: a sonar fix nearer
// than any reflection can make it) does not wait: two in a row that agree restart at once.
class LostTrackWatch {
 public:
  LostTrackWatch(Sensor independent, double after_s,
                 double agreement = std::numeric_limits<double>::infinity())
      : independent_(independent), after_(after_s), agreement_(agreement) {}
  // After each measurement: whether it was fused, the model of its sensor and the estimate it
  // was gated against. True when the estimator must restart now.
  bool Observe(const Measurement& m, bool fused, const SensorModel& model,
               const Eigen::Vector3d& estimate);

 private:
  Sensor independent_;
  double after_;
  double agreement_;
  int gated_ = 0;     // consecutive gated measurements of the independent sensor
  double since_ = 0;  // time of the first of them
  std::optional<Measurement> last_refused_;  // since the last fused one
  bool last_ruled_out_ = false;              // last_refused_ ruled out the estimate
};

// Whether two fixes of one sensor could be of the same walking person: their difference within
// `threshold` (squared Mahalanobis) of their covariances plus the ground the default random walk
// covers between them.
bool FixesAgree(const Measurement& a, const Measurement& b, double threshold);

// The options to restart with at position p, where m was refused: the prior centred there with
// an uncertainty as large as the disagreement (in m's units, metres for the sonar), no smaller
// than the options' own. (The steering filter's.)
EstimatorOptions RestartOptions(const EstimatorOptions& o, const SensorModel& model,
                                const Measurement& m, const Eigen::Vector3d& p);
// The same, centred where m locates the person nearest p, at the height the estimators started
// from (SensorModel::Locate at p's x and y and o.initial_position's z), with the options' own
// uncertainty: an estimate that has parted from the person may be anywhere (at the camera
// centre, where every bearing is cheap), and a prior there, however wide, can hold a restarted
// smoother on the wrong branch of the sonar's circle. Falls back to RestartOptions.
EstimatorOptions LocatedRestartOptions(const EstimatorOptions& o, const SensorModel& model,
                                       const Measurement& m, const Eigen::Vector3d& p);

}  // namespace camsonar
