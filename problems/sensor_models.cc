#include "problems/sensor_models.h"

namespace camsonar {

SensorSuite SensorSuite::FromModels(const CameraModel& camera, const SonarArray& sonar) {
  return SensorSuite(
      std::make_unique<ModelSensor<CameraProjection>>(CameraProjection{camera}),
      std::make_unique<ModelSensor<SonarProjection>>(SonarProjection{sonar.Origin()}));
}

}  // namespace camsonar
