#include "problems/sensor_models.h"

namespace camsonar {

SensorSuite SensorSuite::FromRun(const RunConfig& config) {
  return SensorSuite(
      std::make_unique<ModelSensor<CameraProjection>>(CameraProjection{config.camera}),
      std::make_unique<ModelSensor<SonarProjection>>(SonarProjection{config.sonar.Origin()}));
}

}  // namespace camsonar
