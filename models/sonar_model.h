// The ultrasonic measurement model h_U (eq. sonar_measure) and the geometry of the array.
//
// The four receivers lie on a line parallel to the robot's y axis, so their times of flight fix
// only the distance from that line and the position along it: h_U(x) = (sqrt(x^2 + z^2), y),
// with x, y, z measured from the centre of the receiver line.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>

namespace camsonar {

constexpr int kNumReceivers = 4;
constexpr int kNumEmitters = 3;

struct SonarArray {
  // Receiver positions in the robot frame (collinear, parallel to y).
  std::array<Eigen::Vector3d, kNumReceivers> receivers;
  // Emitter positions in the pod's own frame (x along the person's heading, y left, z up).
  std::array<Eigen::Vector3d, kNumEmitters> emitter_offsets;
  double speed_of_sound_mps = 343.0;

  // The point h_U is measured from: the centre of the receiver line.
  Eigen::Vector3d Origin() const;
};

// Dry air, the usual linear-in-sqrt law: 331.3 m/s at 0 °C.
double SpeedOfSoundFromTemperature(double celsius);

// eq. (sonar_measure), for a pod position relative to SonarArray::Origin().
template <typename T>
Eigen::Matrix<T, 2, 1> SonarMeasurementModel(const Eigen::Matrix<T, 3, 1>& p) {
  using std::sqrt;
  Eigen::Matrix<T, 2, 1> out;
  out(0) = sqrt(p.x() * p.x() + p.z() * p.z());
  out(1) = p.y();
  return out;
}

// Pod emitter positions in the robot frame for a pod at `pod_robot` whose person faces
// `heading_rad` (about z, robot frame).
std::array<Eigen::Vector3d, kNumEmitters> EmitterPositions(const SonarArray& array,
                                                           const Eigen::Vector3d& pod_robot,
                                                           double heading_rad);

}  // namespace camsonar
