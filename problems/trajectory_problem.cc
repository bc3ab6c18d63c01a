#include "problems/trajectory_problem.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <memory>

#include "problems/motion_residuals.h"

namespace camsonar {

GaussianPrior GaussianPrior::FromCovariance(const StateVector& mean,
                                            const StateMatrix& covariance) {
  GaussianPrior p;
  p.mean = mean;
  const Eigen::MatrixXd info = Eigen::MatrixXd(covariance).inverse();
  p.sqrt_information = SqrtOfInformation(info);
  return p;
}

std::unique_ptr<ceres::LossFunction> MakeLoss(const TrajectorySolveOptions& options) {
  if (options.loss == RobustLoss::kHuber)
    return std::make_unique<ceres::HuberLoss>(options.loss_scale);
  if (options.loss == RobustLoss::kCauchy)
    return std::make_unique<ceres::CauchyLoss>(options.loss_scale);
  return nullptr;
}

namespace {

// Solves H dx = -g for the block-tridiagonal H of `info` by block elimination (the block Thomas
// algorithm, each pivot factored by Cholesky). False when a pivot is not positive definite.
bool SolveChainNormalEquations(const ChainInformation& info, std::vector<StateVector>* dx) {
  const size_t n = info.diag.size();
  std::vector<Eigen::LLT<StateMatrix>> pivot(n);
  std::vector<StateVector> y(n);
  for (size_t k = 0; k < n; ++k) {
    StateMatrix D = info.diag[k];
    y[k] = info.gradient[k];
    if (k > 0) {
      const StateMatrix& U = info.upper[k - 1];
      D -= U.transpose() * pivot[k - 1].solve(U);
      y[k] -= U.transpose() * pivot[k - 1].solve(y[k - 1]);
    }
    pivot[k].compute(0.5 * (D + D.transpose()));
    if (pivot[k].info() != Eigen::Success) return false;
  }
  dx->resize(n);
  for (size_t k = n; k-- > 0;) {
    StateVector rhs = y[k];
    if (k + 1 < n) rhs += info.upper[k] * (*dx)[k + 1];
    (*dx)[k] = -pivot[k].solve(rhs);
  }
  return true;
}

// The projected Newton step's system (Bertsekas): each height on a bound that the step would
// push beyond is held, its row and column of the information replaced by the identity's and its
// gradient zeroed, so the step moves the rest as if it were fixed there.
ChainInformation HoldBlockedHeights(const ChainInformation& info,
                                    const std::vector<TrajectoryState>& s,
                                    const HeightBounds& bounds) {
  ChainInformation held = info;
  for (size_t k = 0; k < s.size(); ++k) {
    if (!bounds.Blocks(s[k].x(2), info.gradient[k](2))) continue;
    held.diag[k].row(2).setZero();
    held.diag[k].col(2).setZero();
    held.diag[k](2, 2) = 1;
    held.gradient[k](2) = 0;
    if (k > 0) held.upper[k - 1].col(2).setZero();
    if (k + 1 < s.size()) held.upper[k].row(2).setZero();
  }
  return held;
}

// Gauss-Newton on the chain, from the states' current values: each iteration one linearisation
// and one block-tridiagonal solve; a step that raises the cost, or leaves more measurements
// undefined (a state stepped behind the camera), is halved (up to 8 times) and the solve stops
// there if none is better.
TrajectorySolveSummary SolveChain(std::vector<TrajectoryState>* states, const GaussianPrior& prior,
                                  const MotionSpec& motion, const SensorSuite& sensors,
                                  const TrajectorySolveOptions& options,
                                  ChainInformation* at_solution) {
  TrajectorySolveSummary out;
  std::vector<TrajectoryState>& s = *states;
  ChainInformation info = LineariseTrajectory(s, prior, motion, sensors, options);
  std::vector<StateVector> dx;
  std::vector<StateVector> start(s.size());
  const HeightBounds& bounds = options.height_bounds;
  for (int it = 0; it < options.max_iterations; ++it) {
    if (!SolveChainNormalEquations(bounds.active() ? HoldBlockedHeights(info, s, bounds) : info,
                                   &dx))
      break;
    for (size_t k = 0; k < s.size(); ++k) start[k] = s[k].x;
    bool accepted = false;
    double scale = 1.0;
    for (int tries = 0; tries < 9 && !accepted; ++tries, scale *= 0.5) {
      for (size_t k = 0; k < s.size(); ++k) {
        s[k].x = start[k] + scale * dx[k];
        s[k].x(2) = bounds.Clamp(s[k].x(2));
      }
      ChainInformation next = LineariseTrajectory(s, prior, motion, sensors, options);
      const bool fewer_undefined = next.undefined < info.undefined;
      if (fewer_undefined || (next.undefined == info.undefined && next.cost <= info.cost)) {
        const double decrease = info.cost - next.cost;
        info = std::move(next);
        accepted = true;
        ++out.iterations;
        if (!fewer_undefined &&
            decrease <= options.function_tolerance * std::max(info.cost, 1e-300)) {
          out.converged = true;
        }
      }
    }
    if (!accepted) {
      for (size_t k = 0; k < s.size(); ++k) s[k].x = start[k];
      out.converged = true;  // no step lowers the cost: at the minimum to rounding
      break;
    }
    if (out.converged) break;
  }
  out.final_cost = info.cost;
  if (at_solution) *at_solution = std::move(info);
  return out;
}

// One Ceres solve of the trajectory, the heights of the `held` states kept where they are.
TrajectorySolveSummary SolveWithCeres(std::vector<TrajectoryState>* states,
                                      const std::vector<char>& held, const GaussianPrior& prior,
                                      const MotionSpec& motion, const SensorSuite& sensors,
                                      const TrajectorySolveOptions& options) {
  const std::unique_ptr<ceres::LossFunction> loss = MakeLoss(options);
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  const int d = motion.dim();
  std::vector<TrajectoryState>& s = *states;
  problem.AddResidualBlock(CreatePriorResidual(prior.mean, prior.sqrt_information), nullptr,
                           s[0].x.data());
  for (size_t k = 0; k < s.size(); ++k) {
    problem.AddParameterBlock(s[k].x.data(), d);
    if (held[k]) problem.SetManifold(s[k].x.data(), new ceres::SubsetManifold(d, {2}));
    if (k > 0) {
      problem.AddResidualBlock(CreateMotionResidual(motion, s[k].t - s[k - 1].t), nullptr,
                               s[k - 1].x.data(), s[k].x.data());
    }
    for (const Measurement& m : s[k].measurements) {
      problem.AddResidualBlock(sensors.For(m.sensor).Residual(m, d), loss.get(), s[k].x.data());
    }
  }
  ceres::Solver::Options so;
  so.linear_solver_type =
      options.sparse ? ceres::SPARSE_NORMAL_CHOLESKY : ceres::DENSE_NORMAL_CHOLESKY;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-10;
  // Warm-started near the optimum: start as Gauss-Newton, let the trust region shrink if needed.
  so.initial_trust_region_radius = 1e8;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  TrajectorySolveSummary out;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.final_cost = summary.final_cost;
  return out;
}

}  // namespace

TrajectorySolveSummary SolveTrajectory(std::vector<TrajectoryState>* states,
                                       const GaussianPrior& prior, const MotionSpec& motion,
                                       const SensorSuite& sensors,
                                       const TrajectorySolveOptions& options,
                                       ChainInformation* at_solution) {
  TrajectorySolveSummary out;
  if (states->empty()) {
    if (at_solution) *at_solution = LineariseTrajectory(*states, prior, motion, sensors, options);
    return out;
  }
  // Both solvers start inside the height bounds (Ceres refuses an infeasible start).
  for (TrajectoryState& st : *states) st.x(2) = options.height_bounds.Clamp(st.x(2));
  if (options.solver == TrajectorySolver::kChain)
    return SolveChain(states, prior, motion, sensors, options, at_solution);
  std::vector<TrajectoryState>& s = *states;
  const HeightBounds& bounds = options.height_bounds;
  // Ceres with the height bounds: an active-set loop. Ceres's own parameter bounds project each
  // step onto the box, and on a 6-state test chain they stalled short of the minimum (cost 77.84
  // against 77.07). Instead a height that leaves the range is held on its bound (a
  // SubsetManifold) and the rest solved again, and a held one that the cost pulls back inside
  // is freed, until neither happens.
  std::vector<char> held(s.size(), 0);
  for (int round = 0; round < 20; ++round) {
    const TrajectorySolveSummary one = SolveWithCeres(&s, held, prior, motion, sensors, options);
    out.iterations += one.iterations;
    out.converged = one.converged;
    out.final_cost = one.final_cost;
    if (!bounds.active()) break;
    bool changed = false;
    for (size_t k = 0; k < s.size(); ++k) {
      if (!held[k] && bounds.Outside(s[k].x(2))) {
        s[k].x(2) = bounds.Clamp(s[k].x(2));
        held[k] = changed = true;
      }
    }
    if (!changed) {
      ChainInformation info = LineariseTrajectory(s, prior, motion, sensors, options);
      for (size_t k = 0; k < s.size(); ++k) {
        if (held[k] && !bounds.Blocks(s[k].x(2), info.gradient[k](2))) held[k] = 0, changed = true;
      }
      if (!changed) {  // settled: this linearisation is the one at the solution
        if (at_solution) *at_solution = std::move(info);
        return out;
      }
    }
    out.converged = false;
  }
  if (at_solution) *at_solution = LineariseTrajectory(s, prior, motion, sensors, options);
  return out;
}

ChainInformation LineariseTrajectory(const std::vector<TrajectoryState>& s,
                                     const GaussianPrior& prior, const MotionSpec& motion,
                                     const SensorSuite& sensors,
                                     const TrajectorySolveOptions& loss_options) {
  const std::unique_ptr<ceres::LossFunction> loss = MakeLoss(loss_options);
  const int d = motion.dim();
  const size_t n = s.size();
  ChainInformation info;
  info.diag.assign(n, StateMatrix::Zero(d, d));
  info.upper.assign(n > 0 ? n - 1 : 0, StateMatrix::Zero(d, d));
  info.gradient.assign(n, StateVector::Zero(d));
  info.forward_motion.assign(n, StateMatrix::Zero(d, d));
  if (n == 0) return info;
  {  // prior: J = U, r = U (x - mean)
    const StateMatrix& U = prior.sqrt_information;
    const StateVector r = U * (s[0].x - prior.mean);
    info.diag[0] += U.transpose() * U;
    info.gradient[0] += U.transpose() * r;
    info.cost += 0.5 * r.squaredNorm();
  }
  for (size_t k = 0; k < n; ++k) {
    for (const Measurement& m : s[k].measurements) {
      // r = W (z - h(p)), J = -W H on the position part.
      Eigen::Vector2d h;
      Eigen::Matrix<double, 2, 3> H;
      if (!sensors.For(m.sensor).Predict(s[k].x.head<3>(), &h, &H)) {
        ++info.undefined;
        continue;
      }
      const Eigen::Matrix2d Rinv = m.covariance.inverse();
      double weight = 1.0;  // rho'(s), s = r^T r = (z - h)^T R^-1 (z - h)
      const double sq = (m.z - h).dot(Rinv * (m.z - h));
      if (loss) {
        double rho[3];
        loss->Evaluate(sq, rho);
        weight = rho[1];
        info.cost += 0.5 * rho[0];
      } else {
        info.cost += 0.5 * sq;
      }
      info.diag[k].topLeftCorner<3, 3>() += weight * (H.transpose() * Rinv * H);
      info.gradient[k].head<3>() -= weight * (H.transpose() * Rinv * (m.z - h));
    }
    if (k + 1 < n) {
      // r = W (x_{k+1} - F x_k): J_k = -W F, J_{k+1} = W.
      const double dt = s[k + 1].t - s[k].t;
      const StateMatrix F = motion.Transition(dt);
      const StateMatrix Qinv = motion.ProcessNoise(dt).inverse();
      const StateVector e = s[k + 1].x - F * s[k].x;
      info.forward_motion[k] = F.transpose() * Qinv * F;
      info.diag[k] += info.forward_motion[k];
      info.diag[k + 1] += Qinv;
      info.upper[k] -= F.transpose() * Qinv;
      info.gradient[k] -= F.transpose() * (Qinv * e);
      info.gradient[k + 1] += Qinv * e;
      info.cost += 0.5 * e.dot(Qinv * e);
    }
  }
  return info;
}

namespace {
// Forward Schur complements of the whole chain: what is left of H_kk after eliminating every
// state before k (the future factor (k, k+1) still included).
std::vector<StateMatrix> ForwardElimination(const ChainInformation& info) {
  const size_t n = info.diag.size();
  std::vector<StateMatrix> D(n);
  for (size_t k = 0; k < n; ++k) {
    D[k] = info.diag[k];
    if (k > 0) D[k] -= info.upper[k - 1].transpose() * D[k - 1].inverse() * info.upper[k - 1];
    D[k] = 0.5 * (D[k] + D[k].transpose());
  }
  return D;
}
}  // namespace

std::vector<StateMatrix> FilteringInformation(const ChainInformation& info) {
  std::vector<StateMatrix> D = ForwardElimination(info);
  for (size_t k = 0; k < D.size(); ++k) D[k] -= info.forward_motion[k];
  return D;
}

std::vector<StateMatrix> MarginalCovariances(const ChainInformation& info) {
  const size_t n = info.diag.size();
  if (n == 0) return {};
  // Marginal information of k: H_kk minus what eliminating the left part (forward Schur D) and
  // the right part (backward Schur E) takes away: M_k = D_k + E_k - H_kk.
  const std::vector<StateMatrix> D = ForwardElimination(info);
  std::vector<StateMatrix> E(n);
  for (size_t j = n; j-- > 0;) {
    E[j] = info.diag[j];
    if (j + 1 < n) E[j] -= info.upper[j] * E[j + 1].inverse() * info.upper[j].transpose();
  }
  std::vector<StateMatrix> cov(n);
  for (size_t k = 0; k < n; ++k) {
    const StateMatrix M = D[k] + E[k] - info.diag[k];
    cov[k] = M.inverse();
    cov[k] = 0.5 * (cov[k] + cov[k].transpose());
  }
  return cov;
}

}  // namespace camsonar
