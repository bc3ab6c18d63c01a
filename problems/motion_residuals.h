// Motion and prior factors as Ceres residuals, whitened like the measurements.
//   random walk (eq. prediction):   x_k = x_{k-1} + w,            w ~ N(0, q dt I3)
//   constant velocity:              [p; v]_k = F [p; v]_{k-1} + w, w ~ N(0, q [dt^3/3, dt^2/2;
//   dt^2/2, dt] (x) I3)
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>

#include "problems/motion_model.h"
#include "problems/whitening.h"

namespace camsonar {

// r = U (x_k - F x_{k-1}), U^T U = Q(dt)^-1, for a state of dimension D (3 or 6).
template <int D>
struct MotionResidual {
  MotionResidual(const Eigen::Matrix<double, D, D>& F,
                 const Eigen::Matrix<double, D, D>& sqrt_information)
      : F(F), U(sqrt_information) {}
  template <typename T>
  bool operator()(const T* const previous, const T* const current, T* residual) const {
    const Eigen::Map<const Eigen::Matrix<T, D, 1>> a(previous), b(current);
    Eigen::Map<Eigen::Matrix<T, D, 1>> r(residual);
    r = U.template cast<T>() * (b - F.template cast<T>() * a);
    return true;
  }
  static ceres::CostFunction* Create(const MotionSpec& motion, double dt) {
    const Eigen::MatrixXd F = motion.Transition(dt);
    const Eigen::MatrixXd Qinv = Eigen::MatrixXd(motion.ProcessNoise(dt)).inverse();
    const Eigen::MatrixXd U = SqrtOfInformation(Qinv);
    return new ceres::AutoDiffCostFunction<MotionResidual, D, D, D>(
        new MotionResidual(Eigen::Matrix<double, D, D>(F), Eigen::Matrix<double, D, D>(U)));
  }
  Eigen::Matrix<double, D, D> F, U;
};

// A Gaussian prior on one state: r = U (x - mean). The marginalisation prior of the fixed-lag
// smoother and the initial prior of every estimator.
template <int D>
struct GaussianPriorResidual {
  GaussianPriorResidual(const Eigen::Matrix<double, D, 1>& mean,
                        const Eigen::Matrix<double, D, D>& sqrt_information)
      : mean(mean), U(sqrt_information) {}
  template <typename T>
  bool operator()(const T* const x, T* residual) const {
    const Eigen::Map<const Eigen::Matrix<T, D, 1>> v(x);
    Eigen::Map<Eigen::Matrix<T, D, 1>> r(residual);
    r = U.template cast<T>() * (v - mean.template cast<T>());
    return true;
  }
  static ceres::CostFunction* Create(const Eigen::VectorXd& mean,
                                     const Eigen::MatrixXd& sqrt_information) {
    return new ceres::AutoDiffCostFunction<GaussianPriorResidual, D, D>(new GaussianPriorResidual(
        Eigen::Matrix<double, D, 1>(mean), Eigen::Matrix<double, D, D>(sqrt_information)));
  }
  Eigen::Matrix<double, D, 1> mean;
  Eigen::Matrix<double, D, D> U;
};

inline ceres::CostFunction* CreateMotionResidual(const MotionSpec& motion, double dt) {
  return motion.dim() == 3 ? MotionResidual<3>::Create(motion, dt)
                           : MotionResidual<6>::Create(motion, dt);
}

inline ceres::CostFunction* CreatePriorResidual(const Eigen::VectorXd& mean,
                                                const Eigen::MatrixXd& sqrt_information) {
  return mean.size() == 3 ? GaussianPriorResidual<3>::Create(mean, sqrt_information)
                          : GaussianPriorResidual<6>::Create(mean, sqrt_information);
}

}  // namespace camsonar
