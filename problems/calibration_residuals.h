// The camera residual of eq. (camera_measure) with the extrinsics as parameters, for
// self-calibration in the batch problem (docs/calibration.md). The correction is a local chart
// of SO(3) x R^3 at the extrinsics run.yaml gives (R0, t0): R = Exp(omega) R0, t = Exp(omega) t0
// + delta, with omega (a rotation vector, radians) and delta (metres) in the camera frame. The
// chart is the exponential map, exact for any rotation; run.yaml's rotation is its origin, so
// the parameters are the correction itself and their covariance reads directly in radians.
#pragma once

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "models/camera_model.h"
#include "models/measurement.h"
#include "problems/whitening.h"

namespace camsonar {

// p_cam under the corrected extrinsics.
template <typename T>
Eigen::Matrix<T, 3, 1> CorrectedRobotToCamera(const CameraModel& cam, const T* omega,
                                              const T* delta, const Eigen::Matrix<T, 3, 1>& p) {
  const Eigen::Matrix<T, 3, 1> prior = RobotToCamera(cam, p);
  Eigen::Matrix<T, 3, 1> out;
  ceres::AngleAxisRotatePoint(omega, prior.data(), out.data());
  return out + Eigen::Matrix<T, 3, 1>(delta[0], delta[1], delta[2]);
}

// The corrected extrinsics as matrices (R = Exp(omega) R0, t = Exp(omega) t0 + delta).
inline void CorrectedExtrinsics(const CameraModel& cam, const Eigen::Vector3d& omega,
                                const Eigen::Vector3d& delta, Eigen::Matrix3d* R,
                                Eigen::Vector3d* t) {
  Eigen::Matrix<double, 3, 3, Eigen::ColMajor> E;
  ceres::AngleAxisToRotationMatrix(omega.data(), E.data());
  *R = E * cam.R_cam_robot;
  *t = E * cam.t_cam_robot + delta;
}

template <int kStateDim>
struct CameraExtrinsicsResidual {
  CameraExtrinsicsResidual(const CameraModel& camera, const Measurement& m)
      : camera(camera), z(m.z), sqrt_information(SqrtInformation<2>(m.covariance)) {}
  template <typename T>
  bool operator()(const T* const x, const T* const omega, const T* const delta, T* residual) const {
    const Eigen::Matrix<T, 3, 1> p(x[0], x[1], x[2]);
    Eigen::Matrix<T, 2, 1> h;
    if (!ProjectCameraPoint(camera, CorrectedRobotToCamera(camera, omega, delta, p), &h))
      return false;
    Eigen::Map<Eigen::Matrix<T, 2, 1>> r(residual);
    r = sqrt_information.cast<T>() * (z.cast<T>() - h);
    return true;
  }
  static ceres::CostFunction* Create(const CameraModel& camera, const Measurement& m) {
    return new ceres::AutoDiffCostFunction<CameraExtrinsicsResidual, 2, kStateDim, 3, 3>(
        new CameraExtrinsicsResidual(camera, m));
  }
  CameraModel camera;
  Eigen::Vector2d z;
  Eigen::Matrix2d sqrt_information;
};

}  // namespace camsonar
