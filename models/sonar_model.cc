#include "models/sonar_model.h"

namespace camsonar {

Eigen::Vector3d SonarArray::Origin() const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& r : receivers) sum += r;
  return sum / kNumReceivers;
}

double SpeedOfSoundFromTemperature(double celsius) {
  return 331.3 * std::sqrt(1.0 + celsius / 273.15);
}

std::array<Eigen::Vector3d, kNumEmitters> EmitterPositions(const SonarArray& array,
                                                           const Eigen::Vector3d& pod_robot,
                                                           double heading_rad) {
  const double c = std::cos(heading_rad), s = std::sin(heading_rad);
  std::array<Eigen::Vector3d, kNumEmitters> out;
  for (int j = 0; j < kNumEmitters; ++j) {
    const Eigen::Vector3d& o = array.emitter_offsets[j];
    out[j] = pod_robot + Eigen::Vector3d(c * o.x() - s * o.y(), s * o.x() + c * o.y(), o.z());
  }
  return out;
}

}  // namespace camsonar
