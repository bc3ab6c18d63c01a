// The two measurement models as callables templated on the scalar type, so that the EKF (through
// dual numbers, EvaluateWithJacobian), the Ceres residuals (problems/sensor_models.h) and the
// front end's pixel prior all evaluate the one definition.
#pragma once

#include <ceres/jet.h>

#include <Eigen/Core>

#include "models/camera_model.h"
#include "models/sonar_model.h"

namespace camsonar {

// eq. (camera_measure).
struct CameraProjection {
  CameraModel camera;
  template <typename T>
  bool Evaluate(const Eigen::Matrix<T, 3, 1>& p, Eigen::Matrix<T, 2, 1>* uv) const {
    return ProjectToPixel(camera, p, uv);
  }
};

// eq. (sonar_measure), measured from the receiver line's centre.
struct SonarProjection {
  Eigen::Vector3d origin;
  template <typename T>
  bool Evaluate(const Eigen::Matrix<T, 3, 1>& p, Eigen::Matrix<T, 2, 1>* z) const {
    *z = SonarMeasurementModel<T>(p - origin.cast<T>());
    return true;
  }
};

// z = A p + b: for closed-form tests of the estimators on a linear-Gaussian model.
struct LinearProjection {
  Eigen::Matrix<double, 2, 3> A;
  Eigen::Vector2d b;
  template <typename T>
  bool Evaluate(const Eigen::Matrix<T, 3, 1>& p, Eigen::Matrix<T, 2, 1>* z) const {
    *z = A.cast<T>() * p + b.cast<T>();
    return true;
  }
};

// h(p) and dh/dp (2x3) of any model above through dual numbers; false where the model is
// undefined (behind the camera) or not finite.
template <typename Model>
bool EvaluateWithJacobian(const Model& model, const Eigen::Vector3d& p, Eigen::Vector2d* z,
                          Eigen::Matrix<double, 2, 3>* H) {
  using Jet = ceres::Jet<double, 3>;
  Eigen::Matrix<Jet, 3, 1> pj;
  for (int i = 0; i < 3; ++i) pj(i) = Jet(p(i), i);
  Eigen::Matrix<Jet, 2, 1> out;
  if (!model.Evaluate(pj, &out)) return false;
  for (int r = 0; r < 2; ++r) {
    (*z)(r) = out(r).a;
    if (H) H->row(r) = out(r).v.transpose();
  }
  return z->allFinite();
}

}  // namespace camsonar
