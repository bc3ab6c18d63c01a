#include "problems/sensor_models.h"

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

}  // namespace camsonar
