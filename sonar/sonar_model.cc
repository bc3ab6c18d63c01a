#include "sonar/sonar_model.h"

namespace camsonar {

Eigen::Vector3d SonarArray::Origin() const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& r : receivers) sum += r;
  return sum / kNumReceivers;
}

double SpeedOfSoundFromTemperature(double celsius) {
  return 331.3 * std::sqrt(1.0 + celsius / 273.15);
}

void SonarMeasurementWithJacobian(const SonarArray& array, const Eigen::Vector3d& pod_robot,
                                  Eigen::Vector2d* z, Eigen::Matrix<double, 2, 3>* jacobian) {
  using Jet = ceres::Jet<double, 3>;
  const Eigen::Vector3d rel = pod_robot - array.Origin();
  Eigen::Matrix<Jet, 3, 1> p;
  for (int i = 0; i < 3; ++i) p(i) = Jet(rel(i), i);
  const Eigen::Matrix<Jet, 2, 1> out = SonarMeasurementModel(p);
  for (int r = 0; r < 2; ++r) {
    (*z)(r) = out(r).a;
    if (jacobian) jacobian->row(r) = out(r).v.transpose();
  }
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
