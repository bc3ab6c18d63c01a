// Posterior Cramer-Rao bounds from the true trajectory and the sensor models and noise the
// estimators assume: the information of the whole trajectory, J = sum over the same factors
// with Jacobians at the truth (the initial prior, the motion model, every measurement at its
// time). Filtering bound: the information recursion, J_k = (F J_{k-1}^-1 F^T + Q)^-1 + H^T R^-1 H,
// i.e. the forward Schur complements of J. Smoothing bound: the diagonal blocks of J^-1.
#pragma once

#include <functional>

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

}  // namespace camsonar
