// Whitening by the square-root information, in one place: a residual r with covariance C becomes
// U r with U^T U = C^-1, so every cost is a plain sum of squares.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

namespace camsonar {

// Upper-triangular U with U^T U = covariance^-1. The covariance must be positive definite.
template <int N>
Eigen::Matrix<double, N, N> SqrtInformation(const Eigen::Matrix<double, N, N>& covariance) {
  const Eigen::Matrix<double, N, N> information = covariance.inverse();
  return information.llt().matrixU();
}

// Upper-triangular U with U^T U = information, for any size (motion, priors, marginalisation).
inline Eigen::MatrixXd SqrtOfInformation(const Eigen::MatrixXd& information) {
  return information.llt().matrixU();
}

}  // namespace camsonar
