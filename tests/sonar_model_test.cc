#include "models/sonar_model.h"

#include <gtest/gtest.h>

#include "problems/sensor_models.h"

namespace camsonar {
namespace {

SonarArray TestArray() {
  SonarArray a;
  for (int i = 0; i < kNumReceivers; ++i)
    a.receivers[i] = Eigen::Vector3d(0.1, -0.3 + 0.2 * i, 0.05);
  for (int j = 0; j < kNumEmitters; ++j)
    a.emitter_offsets[j] = Eigen::Vector3d(0.06 * std::cos(2.1 * j), 0.06 * std::sin(2.1 * j), 0);
  return a;
}

// h_U and H_U through the path the EKF uses: SensorSuite -> ModelSensor::Predict.
Eigen::Vector2d Predict(const SonarArray& a, const Eigen::Vector3d& x,
                        Eigen::Matrix<double, 2, 3>* J) {
  const SensorSuite sensors = SensorSuite::FromModels(CameraModel(), a);
  Eigen::Vector2d z;
  EXPECT_TRUE(sensors.For(Sensor::kSonar).Predict(x, &z, J));
  return z;
}

TEST(SonarModel, ClosedForm) {
  const SonarArray a = TestArray();
  const Eigen::Vector2d z = Predict(a, Eigen::Vector3d(3.1, 0.4, 0.45), nullptr);
  // Relative to the array centre (0.1, 0, 0.05): x = 3, y = 0.4, z = 0.4 -> (sqrt(9.16), 0.4).
  EXPECT_NEAR(z(0), std::sqrt(9.16), 1e-12);
  EXPECT_NEAR(z(1), 0.4, 1e-12);
}

TEST(SonarModel, JacobianMatchesNumericDifferentiation) {
  const SonarArray a = TestArray();
  for (const Eigen::Vector3d& x :
       {Eigen::Vector3d(2.0, 0.3, -0.1), Eigen::Vector3d(6.5, -1.4, 0.6)}) {
    Eigen::Matrix<double, 2, 3> J;
    Predict(a, x, &J);
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d xp = x, xm = x;
      xp(k) += h;
      xm(k) -= h;
      // The plain double model, relative to the array's centre.
      const Eigen::Vector2d zp = SonarMeasurementModel<double>(xp - a.Origin());
      const Eigen::Vector2d zm = SonarMeasurementModel<double>(xm - a.Origin());
      const Eigen::Vector2d numeric = (zp - zm) / (2 * h);
      EXPECT_NEAR(J(0, k), numeric(0), 1e-7);
      EXPECT_NEAR(J(1, k), numeric(1), 1e-7);
    }
  }
}

TEST(SonarModel, SpeedOfSound) {
  EXPECT_NEAR(SpeedOfSoundFromTemperature(0), 331.3, 1e-9);
  EXPECT_NEAR(SpeedOfSoundFromTemperature(20), 343.2, 0.1);
}

TEST(SonarModel, EmittersFollowHeading) {
  const SonarArray a = TestArray();
  const Eigen::Vector3d pod(3, 0, 0);
  const auto e0 = EmitterPositions(a, pod, 0.0);
  const auto e90 = EmitterPositions(a, pod, M_PI / 2);
  for (int j = 0; j < kNumEmitters; ++j) {
    EXPECT_NEAR((e0[j] - pod).norm(), 0.06, 1e-12);
    // Rotating the wearer by 90 degrees maps (ox, oy) to (-oy, ox).
    EXPECT_NEAR(e90[j].x() - pod.x(), -(e0[j].y() - pod.y()), 1e-12);
    EXPECT_NEAR(e90[j].y() - pod.y(), e0[j].x() - pod.x(), 1e-12);
  }
}

}  // namespace
}  // namespace camsonar
