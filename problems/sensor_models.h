// The measurement models of eq. (camera_measure) and eq. (sonar_measure), seen from the
// estimators: the same templated functions give the EKF its prediction and Jacobian H and give
// Ceres its residual, whitened by the measurement's square-root information.
#pragma once

#include <ceres/ceres.h>

#include <memory>

#include "models/measurement.h"
#include "models/projections.h"
#include "problems/whitening.h"

namespace camsonar {

class SensorModel {
 public:
  virtual ~SensorModel() = default;
  // h(p) and dh/dp for a robot-frame pod position; false where the model is undefined (behind
  // the camera).
  virtual bool Predict(const Eigen::Vector3d& p, Eigen::Vector2d* z,
                       Eigen::Matrix<double, 2, 3>* H) const = 0;
  // A Ceres cost for `m` on a state block of `state_dim` (3: position; 6: position, velocity),
  // whitened by m's covariance. Ownership passes to the caller (or the Ceres problem).
  virtual ceres::CostFunction* Residual(const Measurement& m, int state_dim) const = 0;
  // A position that m alone measures, the one nearest `near` where m leaves a freedom; false
  // where m cannot give one (a pixel measures only a bearing).
  virtual bool Locate(const Measurement&, const Eigen::Vector3d&, Eigen::Vector3d*) const {
    return false;
  }
  // Whether m rules out a person at p whatever paths its signal took: false where the sensor
  // cannot tell (a pixel's bearing may be of anything along it).
  virtual bool RulesOut(const Measurement&, const Eigen::Vector3d&) const { return false; }
};

// Residual functor shared by all sensors: r = U (z - h(x[0:3])), U from the covariance.
template <typename Model, int kStateDim>
struct WhitenedMeasurementResidual {
  WhitenedMeasurementResidual(const Model& model, const Measurement& m)
      : model(model), z(m.z), sqrt_information(SqrtInformation<2>(m.covariance)) {}
  template <typename T>
  bool operator()(const T* const x, T* residual) const {
    const Eigen::Matrix<T, 3, 1> p(x[0], x[1], x[2]);
    Eigen::Matrix<T, 2, 1> h;
    if (!model.Evaluate(p, &h)) return false;
    Eigen::Map<Eigen::Matrix<T, 2, 1>> r(residual);
    r = sqrt_information.cast<T>() * (z.cast<T>() - h);
    return true;
  }
  static ceres::CostFunction* Create(const Model& model, const Measurement& m) {
    return new ceres::AutoDiffCostFunction<WhitenedMeasurementResidual, 2, kStateDim>(
        new WhitenedMeasurementResidual(model, m));
  }
  Model model;
  Eigen::Vector2d z;
  Eigen::Matrix2d sqrt_information;
};

// A SensorModel from any of the callables above: Jacobians through dual numbers.
template <typename Model>
class ModelSensor : public SensorModel {
 public:
  explicit ModelSensor(const Model& model) : model_(model) {}
  bool Predict(const Eigen::Vector3d& p, Eigen::Vector2d* z,
               Eigen::Matrix<double, 2, 3>* H) const override {
    return EvaluateWithJacobian(model_, p, z, H);
  }
  ceres::CostFunction* Residual(const Measurement& m, int state_dim) const override {
    if (state_dim == 3) return WhitenedMeasurementResidual<Model, 3>::Create(model_, m);
    return WhitenedMeasurementResidual<Model, 6>::Create(model_, m);
  }
  const Model& model() const { return model_; }

 private:
  Model model_;
};

// The sonar, which can also locate: its range is in the x-z plane, so a measurement is a circle
// about the receiver line; the point on it at the height of `near` and in front of the array
// (the side the camera sees: the range cannot tell front from back), at the height of the
// receivers where the circle does not reach near's.
class SonarSensor : public ModelSensor<SonarProjection> {
 public:
  using ModelSensor<SonarProjection>::ModelSensor;
  bool Locate(const Measurement& m, const Eigen::Vector3d& near, Eigen::Vector3d* p) const override;
  // True when m puts the pod nearer the array's centre than p by more than kRuleOutSigmas of
  // m's spread along that line. An echo off a wall or a body arrives after the direct one,
  // never before, so reflections lengthen the ranges a fix is made from and cannot bring it
  // nearer than the person: a fix that much nearer than p says the person is not at p. (A fix
  // farther than p may be a reflection of a person at p.)
  bool RulesOut(const Measurement& m, const Eigen::Vector3d& p) const override;
  static constexpr double kRuleOutSigmas = 3.0;
};

// The two sensors of a run, switchable for ablation (--sensors).
class SensorSuite {
 public:
  SensorSuite(std::unique_ptr<SensorModel> camera, std::unique_ptr<SensorModel> sonar)
      : camera_(std::move(camera)), sonar_(std::move(sonar)) {}
  // The camera and the sonar array of a rig.
  static SensorSuite FromModels(const CameraModel& camera, const SonarArray& sonar);
  const SensorModel& For(Sensor s) const { return s == Sensor::kCamera ? *camera_ : *sonar_; }
  bool enabled(Sensor s) const { return s == Sensor::kCamera ? camera_enabled_ : sonar_enabled_; }
  void Enable(bool camera, bool sonar) {
    camera_enabled_ = camera;
    sonar_enabled_ = sonar;
  }

 private:
  std::unique_ptr<SensorModel> camera_, sonar_;
  bool camera_enabled_ = true, sonar_enabled_ = true;
};

}  // namespace camsonar
