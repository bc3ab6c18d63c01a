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

// The initial box's anchor (docs/calibration.md, "The initial box"): a tracker started on the box
// that run.yaml's extrinsics project from person.initial_position follows the body point at that
// box's centre, so its measurements say nothing of the camera's translation across its optical
// axis (a camera 5 cm to the left and a tracker locked 5 cm to the right look the same). The
// correction is made to put the initial position where the tracker's point was: its projection
// at the initial box's centre, the translation across the axis derived from the rotation and
// the translation along it.
struct InitialBoxAnchor {
  Eigen::Vector3d p_cam0;  // person.initial_position in run.yaml's camera frame
  Eigen::Vector2d target;  // the initial box's centre, normalised image coordinates
};

// Given omega and delta[2], sets delta[0..1] so that the corrected camera sees p_cam0 at the
// anchor's target.
template <typename T>
void AnchorTranslation(const InitialBoxAnchor& anchor, const T* omega, T* delta) {
  const T c0[3] = {T(anchor.p_cam0.x()), T(anchor.p_cam0.y()), T(anchor.p_cam0.z())};
  T c[3];
  ceres::AngleAxisRotatePoint(omega, c0, c);
  const T depth = c[2] + delta[2];
  delta[0] = T(anchor.target.x()) * depth - c[0];
  delta[1] = T(anchor.target.y()) * depth - c[1];
}

// The translation prior (zero mean, `sd` metres) on the derived translation across the axis: the
// anchor moves the camera with the rotation, it does not free it from the prior.
struct AnchoredTranslationPrior {
  template <typename T>
  bool operator()(const T* const omega, const T* const delta, T* residual) const {
    T d[3] = {delta[0], delta[1], delta[2]};
    AnchorTranslation(anchor, omega, d);
    residual[0] = d[0] / T(sd);
    residual[1] = d[1] / T(sd);
    return true;
  }
  static ceres::CostFunction* Create(const InitialBoxAnchor& anchor, double sd) {
    return new ceres::AutoDiffCostFunction<AnchoredTranslationPrior, 2, 3, 3>(
        new AnchoredTranslationPrior{anchor, sd});
  }
  InitialBoxAnchor anchor;
  double sd;
};

template <int kStateDim>
struct CameraExtrinsicsResidual {
  // With `anchor`, the translation across the optical axis is AnchorTranslation's and the delta
  // block's first two entries are unused.
  CameraExtrinsicsResidual(const CameraModel& camera, const Measurement& m,
                           const InitialBoxAnchor* anchor)
      : camera(camera),
        z(m.z),
        sqrt_information(SqrtInformation<2>(m.covariance)),
        anchored(anchor != nullptr),
        anchor(anchor ? *anchor : InitialBoxAnchor{}) {}
  template <typename T>
  bool operator()(const T* const x, const T* const omega, const T* const delta, T* residual) const {
    const Eigen::Matrix<T, 3, 1> p(x[0], x[1], x[2]);
    T d[3] = {delta[0], delta[1], delta[2]};
    if (anchored) AnchorTranslation(anchor, omega, d);
    Eigen::Matrix<T, 2, 1> h;
    if (!ProjectCameraPoint(camera, CorrectedRobotToCamera(camera, omega, d, p), &h)) return false;
    Eigen::Map<Eigen::Matrix<T, 2, 1>> r(residual);
    r = sqrt_information.cast<T>() * (z.cast<T>() - h);
    return true;
  }
  static ceres::CostFunction* Create(const CameraModel& camera, const Measurement& m,
                                     const InitialBoxAnchor* anchor = nullptr) {
    return new ceres::AutoDiffCostFunction<CameraExtrinsicsResidual, 2, kStateDim, 3, 3>(
        new CameraExtrinsicsResidual(camera, m, anchor));
  }
  CameraModel camera;
  Eigen::Vector2d z;
  Eigen::Matrix2d sqrt_information;
  bool anchored;
  InitialBoxAnchor anchor;
};

}  // namespace camsonar
