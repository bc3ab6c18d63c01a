// Motion models (eq. prediction): random walk, or constant velocity (white-noise acceleration),
// with process noise growing with the time step, R_k = R (t_k - t_{k-1}).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <string>

#include "io/enum_names.h"

namespace camsonar {

// State vectors and matrices of at most 6 entries per side: no heap allocation in the filter.
using StateVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;
using StateMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;

enum class MotionModel { kRandomWalk, kConstantVelocity };

// The default process noise of each model, per axis: 0.25 m^2/s (random walk), 1 m^2/s^3
// (constant velocity). A walker's velocity changes by about 1 m/s within a second (turning a
// corner, stopping, starting at walking pace), so the white-noise acceleration's density is of
// the order (1 m/s)^2 / 1 s. A tenth of that cannot follow the rendered walkers' turns: the
// track outruns the gate and never returns (docs/estimators.md, "Constant velocity").
inline double DefaultProcessNoise(MotionModel m) {
  return m == MotionModel::kRandomWalk ? 0.25 : 1.0;
}

// The range every reader (options file, flag, study) accepts for MotionSpec::vertical_q_ratio.
inline constexpr double kMinVerticalQRatio = 1e-6;
inline constexpr double kMaxVerticalQRatio = 1e3;

struct MotionSpec {
  MotionModel model = MotionModel::kRandomWalk;
  // random walk: m^2/s per axis; constant velocity: m^2/s^3 per axis
  double q = DefaultProcessNoise(MotionModel::kRandomWalk);
  // The process noise on z (height) as a fraction of q. A walker's pod changes height far less
  // than it moves across the floor (sitting down lowers it about 0.5 m in a second); 1 treats
  // the three axes alike, as the paper does.
  double vertical_q_ratio = 1.0;

  // q on each axis.
  Eigen::Vector3d AxisNoise() const { return Eigen::Vector3d(q, q, q * vertical_q_ratio); }

  int dim() const { return model == MotionModel::kRandomWalk ? 3 : 6; }
  StateMatrix Transition(double dt) const {
    StateMatrix F = StateMatrix::Identity(dim(), dim());
    if (model == MotionModel::kConstantVelocity)
      F.topRightCorner<3, 3>().diagonal().setConstant(dt);
    return F;
  }
  StateMatrix ProcessNoise(double dt) const {
    const Eigen::Matrix3d q_axes = AxisNoise().asDiagonal();
    if (model == MotionModel::kRandomWalk) return dt * q_axes;
    StateMatrix Q = StateMatrix::Zero(6, 6);
    Q.topLeftCorner<3, 3>() = dt * dt * dt / 3.0 * q_axes;
    Q.topRightCorner<3, 3>() = dt * dt / 2.0 * q_axes;
    Q.bottomLeftCorner<3, 3>() = dt * dt / 2.0 * q_axes;
    Q.bottomRightCorner<3, 3>() = dt * q_axes;
    return Q;
  }
};

inline const EnumNames<MotionModel>& MotionModelNames() {
  static const EnumNames<MotionModel> names = {
      {"random_walk", MotionModel::kRandomWalk},
      {"constant_velocity", MotionModel::kConstantVelocity}};
  return names;
}
inline const char* MotionName(MotionModel m) { return NameOf(MotionModelNames(), m); }

}  // namespace camsonar
