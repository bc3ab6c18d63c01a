// The offline batch smoother: every state of a run in one Ceres problem (sparse Cholesky,
// SuiteSparse), started from the RTS solution, fusing what the EKF's gate let through; marginal
// covariances of every state from the sparse (block-tridiagonal) information at the optimum.
#pragma once

#include "estimator/ekf.h"
#include "problems/trajectory_problem.h"

namespace camsonar {

struct BatchResult {
  std::vector<StateEstimate> estimates;
  TrajectorySolveSummary summary;
};

BatchResult BatchSmooth(const std::vector<Ekf::Step>& steps,
                        const std::vector<StateEstimate>& initial, const SensorSuite& sensors,
                        const EstimatorOptions& options, const TrajectorySolveOptions& solve = {});

}  // namespace camsonar
