#include "problems/sensor_models.h"

#include <algorithm>
#include <cmath>

namespace camsonar {

SensorSuite SensorSuite::FromModels(const CameraModel& camera, const SonarArray& sonar) {
  return SensorSuite(std::make_unique<ModelSensor<CameraProjection>>(CameraProjection{camera}),
                     std::make_unique<SonarSensor>(SonarProjection{sonar.Origin()}));
}

bool SonarSensor::Locate(const Measurement& m, const Eigen::Vector3d& near,
                         Eigen::Vector3d* p) const {
  const Eigen::Vector3d& o = model().origin;
  const double range = m.z(0);
  if (!(range > 0) || !std::isfinite(m.z(1))) return false;
  double height = near.z() - o.z();
  if (!(std::abs(height) < range)) height = 0;
  *p = o + Eigen::Vector3d(std::sqrt(range * range - height * height), m.z(1), height);
  return true;
}

bool SonarSensor::RulesOut(const Measurement& m, const Eigen::Vector3d& p) const {
  // |(range about the receiver line, lateral offset)| is the distance to the line's centre.
  Eigen::Vector2d h;
  const double fix = m.z.norm();
  if (!Predict(p, &h, nullptr) || !(fix > 0) || !m.covariance.allFinite()) return false;
  const Eigen::Vector2d along = m.z / fix;
  const double sd = std::sqrt(std::max(0.0, along.dot(m.covariance * along)));
  return fix < h.norm() - kRuleOutSigmas * sd;
}

}  // namespace camsonar
