// One measurement as every front end emits it and every estimator takes it: when it was taken
// and when it arrived, which sensor, the value and its covariance (camera: pixels; sonar: the
// (x_U, y_U) of eq. sonar_measure, metres). Its file form is io/measurement_log.h.
#pragma once

#include <Eigen/Core>

namespace camsonar {

enum class Sensor { kCamera, kSonar };

inline const char* SensorName(Sensor s) { return s == Sensor::kCamera ? "camera" : "sonar"; }

struct Measurement {
  double arrival_t = 0;
  double t = 0;
  Sensor sensor = Sensor::kCamera;
  Eigen::Vector2d z = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Identity();
};

}  // namespace camsonar
