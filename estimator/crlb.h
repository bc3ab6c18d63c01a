// Posterior Cramer-Rao bounds from the true trajectory and the sensor models and noise the
// estimators assume: the information of the whole trajectory, J = sum over the same factors
// with Jacobians at the truth (the initial prior, the motion model, every measurement at its
// time). Filtering bound: the information recursion, J_k = (F J_{k-1}^-1 F^T + Q)^-1 + H^T R^-1 H,
// i.e. the forward Schur complements of J. Smoothing bound: the diagonal blocks of J^-1.
#pragma once

#include <functional>
#include <map>
#include <vector>

#include "estimator/estimate.h"
#include "problems/trajectory_problem.h"

namespace camsonar {

struct CramerRaoBounds {
  std::vector<double> t;
  std::vector<StateMatrix> filtering, smoothing;  // covariance bounds
};

// `truth` gives the true state at each measurement time (position; velocity for CV, else the
// first 3 entries are used). Measurements are grouped by time as the estimators group them.
CramerRaoBounds ComputeCramerRaoBounds(const std::vector<Measurement>& measurements,
                                       const std::function<StateVector(double)>& truth,
                                       const SensorSuite& sensors, const EstimatorOptions& options);

// The same bounds in bounded memory, for logs too long to hold: measurements are fed in arrival
// order (a late one is placed at its time if it is no older than the options' history, else
// left out) and each time's bounds are passed to on_bound. The chain is linearised in chunks of
// 2 x lookahead: the filtering bound is exact (the past is carried as the Schur complement onto
// the chunk's first state, as the fixed-lag smoother does), the smoothing bound sees the
// measurements up to at least `lookahead_s` past its time and none later. Leaving out the
// later future can only raise it, and the information of a measurement decays with its
// distance in time, so with a lookahead many times the motion's correlation time it agrees with
// the whole-run bound to far below the significance of a metric (tests/crlb_test.cc).
class CramerRaoBoundStream {
 public:
  CramerRaoBoundStream(const SensorSuite& sensors, const EstimatorOptions& options,
                       std::function<StateVector(double)> truth, double lookahead_s);
  void Add(const Measurement& m);
  void Finish();
  std::function<void(double t, const StateMatrix& filtering, const StateMatrix& smoothing)>
      on_bound;
  long left_out() const { return left_out_; }  // late beyond the history

 private:
  void Release(double before_t);
  void Process(bool final);

  const SensorSuite& sensors_;
  EstimatorOptions options_;
  std::function<StateVector(double)> truth_;
  double lookahead_;
  std::map<double, std::vector<Measurement>> pending_;  // not yet in the chain, by time
  double newest_t_ = -1e300, released_t_ = -1e300;
  std::vector<TrajectoryState> chain_;
  bool have_prior_ = false;
  GaussianPrior prior_;  // on chain_.front()
  long left_out_ = 0;
};

}  // namespace camsonar
