#include <gtest/gtest.h>

#include <cmath>

// clang-format off
#include "models/box_model.h"
#include "models/camera_model.h"
#include "problems/sensor_models.h"  // Eigen before OpenCV's Eigen bridge
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
// clang-format on

namespace camsonar {
namespace {

CameraModel TestCamera() {
  CameraModel cam;
  cam.fx = 530;
  cam.fy = 520;
  cam.cx = 322;
  cam.cy = 241;
  cam.distortion = {0.08, -0.2, 0.001, -0.0015, 0.05};
  SetForwardLookingExtrinsics(Eigen::Vector3d(0.05, -0.02, 0.12), 0.07, 0.03, &cam);
  return cam;
}

TEST(CameraModel, ForwardLookingAxes) {
  CameraModel cam;
  SetForwardLookingExtrinsics(Eigen::Vector3d(0, 0, 0.5), 0.0, 0.0, &cam);
  // A point ahead at camera height projects to the principal point; left of it, to smaller u;
  // above it, to smaller v.
  Eigen::Vector2d uv;
  ASSERT_TRUE(ProjectToPixel(cam, Eigen::Vector3d(4, 0, 0.5), &uv));
  EXPECT_NEAR(uv.x(), cam.cx, 1e-9);
  EXPECT_NEAR(uv.y(), cam.cy, 1e-9);
  ASSERT_TRUE(ProjectToPixel(cam, Eigen::Vector3d(4, 1, 0.5), &uv));
  EXPECT_LT(uv.x(), cam.cx);
  ASSERT_TRUE(ProjectToPixel(cam, Eigen::Vector3d(4, 0, 1.5), &uv));
  EXPECT_LT(uv.y(), cam.cy);
  EXPECT_NEAR((cam.CentreInRobot() - Eigen::Vector3d(0, 0, 0.5)).norm(), 0, 1e-12);
  EXPECT_FALSE(ProjectToPixel(cam, Eigen::Vector3d(-1, 0, 0.5), &uv));  // behind
}

TEST(CameraModel, PitchDownAndYawLeft) {
  CameraModel cam;
  SetForwardLookingExtrinsics(Eigen::Vector3d(0, 0, 0.5), 0.1, 0.0, &cam);
  Eigen::Vector2d uv;
  // Tilted toward the floor, the camera sees a point level with it above the image centre,
  // and a point 0.1 rad below the horizon at the centre.
  ASSERT_TRUE(ProjectToPixel(cam, Eigen::Vector3d(4, 0, 0.5), &uv));
  EXPECT_LT(uv.y(), cam.cy - 40);
  ASSERT_TRUE(ProjectToPixel(cam, Eigen::Vector3d(4, 0, 0.5 - 4 * std::tan(0.1)), &uv));
  EXPECT_NEAR(uv.y(), cam.cy, 1e-9);
  SetForwardLookingExtrinsics(Eigen::Vector3d(0, 0, 0.5), 0.0, 0.2, &cam);
  ASSERT_TRUE(ProjectToPixel(cam, Eigen::Vector3d(4 * std::cos(0.2), 4 * std::sin(0.2), 0.5), &uv));
  EXPECT_NEAR(uv.x(), cam.cx, 1e-9);
}

TEST(CameraModel, MatchesOpenCvProjectPoints) {
  const CameraModel cam = TestCamera();
  cv::Mat K, R, rvec;
  cv::eigen2cv(cam.K(), K);
  cv::eigen2cv(cam.R_cam_robot, R);
  cv::Rodrigues(R, rvec);
  const cv::Mat tvec =
      (cv::Mat_<double>(3, 1) << cam.t_cam_robot.x(), cam.t_cam_robot.y(), cam.t_cam_robot.z());
  const cv::Mat dist(1, 5, CV_64F, const_cast<double*>(cam.distortion.data()));
  std::vector<cv::Point3d> points;
  for (double x : {1.5, 3.0, 7.0})
    for (double y : {-1.2, 0.0, 0.9})
      for (double z : {-0.8, 0.0, 0.7}) points.emplace_back(x, y, z);
  std::vector<cv::Point2d> expected;
  cv::projectPoints(points, rvec, tvec, K, dist, expected);
  for (size_t i = 0; i < points.size(); ++i) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(ProjectToPixel(cam, Eigen::Vector3d(points[i].x, points[i].y, points[i].z), &uv));
    EXPECT_NEAR(uv.x(), expected[i].x, 1e-6) << i;
    EXPECT_NEAR(uv.y(), expected[i].y, 1e-6) << i;
  }
}

TEST(CameraModel, PixelToNormalisedInvertsTheProjection) {
  const CameraModel cam = TestCamera();
  for (double x : {-0.4, 0.0, 0.35})
    for (double y : {-0.3, 0.1, 0.3}) {
      Eigen::Vector2d uv;
      ASSERT_TRUE(ProjectCameraPoint(cam, Eigen::Vector3d(2 * x, 2 * y, 2), &uv));
      const Eigen::Vector2d n = PixelToNormalised(cam, uv);
      EXPECT_NEAR(n.x(), x, 1e-9);
      EXPECT_NEAR(n.y(), y, 1e-9);
    }
}

// Through the path the EKF and the fixed-lag gate use: SensorSuite -> ModelSensor::Predict.
TEST(CameraModel, JacobianMatchesNumericDifferentiation) {
  const CameraModel cam = TestCamera();
  const SensorSuite sensors = SensorSuite::FromModels(cam, SonarArray());
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(2.0, 0.3, -0.1), Eigen::Vector3d(6.5, -1.4, 0.6),
                                   Eigen::Vector3d(1.6, 0.8, 0.2)}) {
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> J;
    ASSERT_TRUE(sensors.For(Sensor::kCamera).Predict(x, &uv, &J));
    Eigen::Vector2d direct;
    ASSERT_TRUE(ProjectToPixel(cam, x, &direct));
    EXPECT_NEAR((uv - direct).norm(), 0, 1e-12);
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d xp = x, xm = x;
      xp(k) += h;
      xm(k) -= h;
      Eigen::Vector2d up, um;
      ASSERT_TRUE(ProjectToPixel(cam, xp, &up));
      ASSERT_TRUE(ProjectToPixel(cam, xm, &um));
      const Eigen::Vector2d numeric = (up - um) / (2 * h);
      EXPECT_NEAR(J(0, k), numeric(0), 1e-4 * (1 + std::abs(numeric(0))));
      EXPECT_NEAR(J(1, k), numeric(1), 1e-4 * (1 + std::abs(numeric(1))));
    }
  }
}

TEST(CameraModel, InitialBoxHandWorkedExample) {
  // Camera at the robot origin looking along x, f = 500, c = (320, 240), no distortion. A
  // 1.8 m person with the pod 4 m ahead: the sides at y = +-0.2 project to u = 320 -+ 500 *
  // 0.2 / 4 = 295 and 345; head and feet at z = +-0.9 to v = 240 -+ 500 * 0.9 / 4 = 127.5 and
  // 352.5.
  CameraModel cam;
  cam.fx = cam.fy = 500;
  cam.cx = 320;
  cam.cy = 240;
  SetForwardLookingExtrinsics(Eigen::Vector3d::Zero(), 0, 0, &cam);
  const auto box = BoxFromPodPosition(cam, Eigen::Vector3d(4, 0, 0), 1.8);
  ASSERT_TRUE(box.has_value());
  EXPECT_NEAR(box->w, 50.0, 1e-9);
  EXPECT_NEAR(box->h, 225.0, 1e-9);
  EXPECT_NEAR(box->u, 320.0, 1e-9);
  EXPECT_NEAR(box->v, 240.0, 1e-9);
  // Moved 1 m left and 0.2 m up: centre shifts to u = 320 - 500 / 4 = 195, v = 240 - 25 = 215.
  const auto moved = BoxFromPodPosition(cam, Eigen::Vector3d(4, 1, 0.2), 1.8);
  ASSERT_TRUE(moved.has_value());
  EXPECT_NEAR(moved->u, 195.0, 1e-9);
  EXPECT_NEAR(moved->v, 215.0, 1e-9);
  EXPECT_FALSE(BoxFromPodPosition(cam, Eigen::Vector3d(-2, 0, 0), 1.8).has_value());
}

// The feet on the floor, the pod at the box's centre: the height the pod's height implies.
TEST(BoxModel, VisibleHeightFollowsThePodsHeightAboveTheFloor) {
  const double floor_z = -0.85, height = 1.8;
  // Standing: the pod 0.9 m above the floor, the whole person.
  EXPECT_NEAR(VisibleHeight(floor_z + 0.9, floor_z, height), 1.8, 1e-12);
  // Seated: the pod 0.6 m above the floor, a 1.2 m box.
  EXPECT_NEAR(VisibleHeight(floor_z + 0.6, floor_z, height), 1.2, 1e-12);
  // Never taller than the person, never below half of them (a pod at or under the floor).
  EXPECT_NEAR(VisibleHeight(floor_z + 1.3, floor_z, height), 1.8, 1e-12);
  EXPECT_NEAR(VisibleHeight(floor_z + 0.2, floor_z, height), 0.9, 1e-12);
  EXPECT_NEAR(VisibleHeight(floor_z - 1.0, floor_z, height), 0.9, 1e-12);
  // No floor: the person's height, wherever the pod is.
  EXPECT_EQ(VisibleHeight(-0.3, std::nan(""), height), height);
}

}  // namespace
}  // namespace camsonar
