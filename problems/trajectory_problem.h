// A trajectory as a Ceres problem: one state per measurement time, a motion factor between
// neighbours, the measurements fused at each state, and a Gaussian prior on the first state.
// The fixed-lag smoother solves a window of it, the batch smoother all of it. The same factors,
// linearised, give the block-tridiagonal information matrix from which marginal covariances,
// Schur-complement marginalisation and the Cramer-Rao bounds are computed.
#pragma once

#include <ceres/ceres.h>

#include <memory>
#include <vector>

#include "io/enum_names.h"
#include "models/measurement.h"
#include "problems/height_bounds.h"
#include "problems/motion_model.h"
#include "problems/sensor_models.h"

namespace camsonar {

struct TrajectoryState {
  double t = 0;
  StateVector x;                          // position (and velocity)
  std::vector<Measurement> measurements;  // fused at this state (gated ones left out)
};

// r = U (x_0 - mean) on the first state.
struct GaussianPrior {
  StateVector mean;
  StateMatrix sqrt_information;
  static GaussianPrior FromCovariance(const StateVector& mean, const StateMatrix& covariance);
};

enum class RobustLoss { kNone, kHuber, kCauchy };
inline const EnumNames<RobustLoss>& RobustLossNames() {
  static const EnumNames<RobustLoss> names = {
      {"none", RobustLoss::kNone}, {"huber", RobustLoss::kHuber}, {"cauchy", RobustLoss::kCauchy}};
  return names;
}
inline const char* RobustLossName(RobustLoss l) { return NameOf(RobustLossNames(), l); }

// How the normal equations are solved. Ceres builds the problem from the residual functors of
// problems/ and runs Levenberg-Marquardt with sparse Cholesky. Chain runs Gauss-Newton on the
// same factors linearised by LineariseTrajectory (the models' own Jacobians, the same robust
// weighting), solving the block-tridiagonal system by block elimination with a backtracking
// step: no problem to build, no symbolic analysis, so a step of the fixed-lag smoother's
// 60-state window costs a fraction of a Ceres solve (docs/estimators.md). Both minimise the
// same cost; tests/trajectory_problem_test.cc holds them to the same solution.
enum class TrajectorySolver { kCeres, kChain };
inline const EnumNames<TrajectorySolver>& TrajectorySolverNames() {
  static const EnumNames<TrajectorySolver> names = {{"ceres", TrajectorySolver::kCeres},
                                                    {"chain", TrajectorySolver::kChain}};
  return names;
}
inline const char* TrajectorySolverName(TrajectorySolver s) {
  return NameOf(TrajectorySolverNames(), s);
}

struct TrajectorySolveOptions {
  TrajectorySolver solver = TrajectorySolver::kCeres;
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale = 2.0;  // in whitened units (sigmas)
  int max_iterations = 20;
  double function_tolerance = 1e-10;
  bool sparse = true;  // SuiteSparse Cholesky; dense for small windows
  // The range every state's height is held to (problems/height_bounds.h; none by default): the
  // cost is minimised subject to it. The linearisation and so the covariances are the cost's
  // own, as the EKF keeps its covariance when it projects.
  HeightBounds height_bounds;
};

struct TrajectorySolveSummary {
  int iterations = 0;
  bool converged = false;
  double final_cost = 0;
};

// The measurement residuals' loss of `options` (null for kNone).
std::unique_ptr<ceres::LossFunction> MakeLoss(const TrajectorySolveOptions& options);

struct ChainInformation;
// Refines the states' x in place, from their current values. With `at_solution`, also the
// linearisation at the returned states (the chain solver has it already).
TrajectorySolveSummary SolveTrajectory(std::vector<TrajectoryState>* states,
                                       const GaussianPrior& prior, const MotionSpec& motion,
                                       const SensorSuite& sensors,
                                       const TrajectorySolveOptions& options,
                                       ChainInformation* at_solution = nullptr);

// The Gauss-Newton information H = J^T J of all factors at the states' x, by blocks:
// diag[k] = H_kk, upper[k] = H_{k,k+1}; gradient[k] = (J^T r)_k.
struct ChainInformation {
  std::vector<StateMatrix> diag, upper;
  std::vector<StateVector> gradient;
  std::vector<StateMatrix> forward_motion;  // the part of diag[k] from the factor (k, k+1)
  double cost = 0;  // 1/2 the sum of squared whitened residuals (robustified), as Ceres's
  // Measurements whose model is undefined at the states (behind the camera): left out of the
  // cost and the information. A solver must not step into more of them, as Ceres refuses a step
  // whose residual cannot be evaluated: with the camera's residuals gone, the sonar alone fits
  // the mirror image behind the camera as well as the person in front (its range is symmetric).
  int undefined = 0;
};
// With a robust loss (as SolveTrajectory applies it to the measurement residuals), each
// measurement's factor is weighted by rho'(|r|^2), the iteratively-reweighted form: the gradient
// is exactly that of the robustified cost, and the information is rho' J^T J (the Gauss-Newton
// part; Ceres's second-order correction is left out, which keeps it positive semi-definite). An
// outlier far out in the loss's tail thus adds little information, as it adds little cost.
ChainInformation LineariseTrajectory(const std::vector<TrajectoryState>& states,
                                     const GaussianPrior& prior, const MotionSpec& motion,
                                     const SensorSuite& sensors,
                                     const TrajectorySolveOptions& loss = {});

// Diagonal blocks of H^-1: each state's marginal covariance given everything in the chain.
std::vector<StateMatrix> MarginalCovariances(const ChainInformation& info);
// Forward Schur complements D_k: the information of state k given the factors up to k (the
// filtering information); D_k^-1 is the filtered covariance.
std::vector<StateMatrix> FilteringInformation(const ChainInformation& info);

}  // namespace camsonar
