// Fuses a measurement stream online with the installed library's EKF and fixed-lag smoother:
// a person standing 3 m in front of the robot, seen by the camera at 10 Hz and the sonar at
// 5 Hz, with noise of known spread. Exits 0 when both estimates end within 10 cm of the truth
// (the random-walk model weighs mostly the last second's measurements: about 4 cm here).
#include <cmath>
#include <cstdio>
#include <random>

#include "estimator/ekf.h"
#include "estimator/fixed_lag_smoother.h"
#include "models/camera_model.h"
#include "models/sonar_model.h"
#include "problems/sensor_models.h"

int main() {
  using namespace camsonar;
  CameraModel camera;  // 640x480, f = 525 px
  SetForwardLookingExtrinsics(Eigen::Vector3d(0, 0, 0.3), 0.0, 0.0, &camera);
  SonarArray sonar;
  for (int i = 0; i < kNumReceivers; ++i)
    sonar.receivers[i] = Eigen::Vector3d(0, -0.3 + 0.2 * i, 0);
  const SensorSuite sensors = SensorSuite::FromModels(camera, sonar);

  EstimatorOptions options;
  options.initial_position = Eigen::Vector3d(2.5, 0, 0);
  Ekf ekf(sensors, options);
  FixedLagSmoother smoother(sensors, options, /*lag_s=*/1.0);

  const Eigen::Vector3d person(3.0, 0.2, 0.1);
  std::mt19937 rng(7);
  std::normal_distribution<double> unit(0.0, 1.0);
  for (int k = 0; k < 100; ++k) {  // 10 s
    Measurement m;
    m.t = m.arrival_t = 0.1 * k;
    m.sensor = k % 2 ? Sensor::kSonar : Sensor::kCamera;
    const double sigma = m.sensor == Sensor::kCamera ? 3.0 : 0.05;  // px, or m and rad
    Eigen::Vector2d z;
    if (!sensors.For(m.sensor).Predict(person, &z, nullptr)) return 1;
    m.z = z + sigma * Eigen::Vector2d(unit(rng), unit(rng));
    m.covariance = sigma * sigma * Eigen::Matrix2d::Identity();
    ekf.Add(m);
    smoother.Add(m);
  }
  smoother.Finish();
  const Eigen::Vector3d e = ekf.Filtered().back().x.head<3>();
  const Eigen::Vector3d s = smoother.lagged().back().x.head<3>();
  std::printf("truth %.3f %.3f %.3f\nekf   %.3f %.3f %.3f\nlag   %.3f %.3f %.3f\n", person.x(),
              person.y(), person.z(), e.x(), e.y(), e.z(), s.x(), s.y(), s.z());
  return (e - person).norm() < 0.1 && (s - person).norm() < 0.1 ? 0 : 1;
}
