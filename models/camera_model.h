// Pinhole camera with OpenCV's distortion model: the vision measurement model h_C
// (eq. camera_measure). The box a person makes in the image is models/box_model.h.
//
// Frames: the robot frame has x forward, y left, z up. The camera frame is OpenCV's: x right,
// y down, z along the optical axis. Extrinsics map robot-frame points into the camera frame,
// p_cam = R_cam_robot * p_robot + t_cam_robot.
#pragma once

#include <Eigen/Core>
#include <array>

namespace camsonar {

struct CameraModel {
  int width = 640;
  int height = 480;
  double fx = 525.0;
  double fy = 525.0;
  double cx = 319.5;
  double cy = 239.5;
  std::array<double, 5> distortion{0, 0, 0, 0, 0};  // k1 k2 p1 p2 k3, OpenCV order
  Eigen::Matrix3d R_cam_robot = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_cam_robot = Eigen::Vector3d::Zero();

  Eigen::Matrix3d K() const;
  // Camera centre expressed in the robot frame.
  Eigen::Vector3d CentreInRobot() const { return -R_cam_robot.transpose() * t_cam_robot; }
};

// Extrinsics of a camera at `position_robot` looking along the robot's x axis, tilted down by
// `pitch_down_rad` (positive looks at the floor) and rotated about z by `yaw_rad`.
void SetForwardLookingExtrinsics(const Eigen::Vector3d& position_robot, double pitch_down_rad,
                                 double yaw_rad, CameraModel* camera);

// Points closer than this along the optical axis are not projected: the model is singular at
// the camera centre and meaningless behind it.
constexpr double kMinProjectionDepthM = 0.05;

// The normalised image coordinates (x/z, y/z in the camera frame) of a pixel: the inverse of the
// intrinsics and the distortion (fixed-point iteration, as OpenCV's undistortPoints).
Eigen::Vector2d PixelToNormalised(const CameraModel& cam, const Eigen::Vector2d& uv);

template <typename T>
Eigen::Matrix<T, 3, 1> RobotToCamera(const CameraModel& cam, const Eigen::Matrix<T, 3, 1>& p) {
  return cam.R_cam_robot.cast<T>() * p + cam.t_cam_robot.cast<T>();
}

// eq. (camera_measure) from a point already in the camera frame: OpenCV's radial/tangential
// distortion on the normalised coordinates, then the intrinsics. False behind the camera.
template <typename T>
bool ProjectCameraPoint(const CameraModel& cam, const Eigen::Matrix<T, 3, 1>& pc,
                        Eigen::Matrix<T, 2, 1>* uv) {
  if (!(pc.z() > T(kMinProjectionDepthM))) return false;
  const T x = pc.x() / pc.z();
  const T y = pc.y() / pc.z();
  const auto& d = cam.distortion;
  const T r2 = x * x + y * y;
  const T radial = T(1.0) + r2 * (T(d[0]) + r2 * (T(d[1]) + r2 * T(d[4])));
  const T xd = x * radial + T(2.0 * d[2]) * x * y + T(d[3]) * (r2 + T(2.0) * x * x);
  const T yd = y * radial + T(d[2]) * (r2 + T(2.0) * y * y) + T(2.0 * d[3]) * x * y;
  (*uv)(0) = T(cam.fx) * xd + T(cam.cx);
  (*uv)(1) = T(cam.fy) * yd + T(cam.cy);
  return true;
}

// eq. (camera_measure): [u v 1]^T ~ A [R|t] [x 1]^T, with OpenCV's radial/tangential distortion
// applied to the normalised coordinates. Returns false where the point is not in front of the
// camera.
template <typename T>
bool ProjectToPixel(const CameraModel& cam, const Eigen::Matrix<T, 3, 1>& p_robot,
                    Eigen::Matrix<T, 2, 1>* uv) {
  return ProjectCameraPoint(cam, RobotToCamera(cam, p_robot), uv);
}

}  // namespace camsonar
