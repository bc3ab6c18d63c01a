#include "vision/camera_model.h"

#include <cmath>

namespace camsonar {

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

void SetForwardLookingExtrinsics(const Eigen::Vector3d& position_robot, double pitch_down_rad,
                                 double yaw_rad, CameraModel* camera) {
  // Rows: camera x (right) = -robot y, camera y (down) = -robot z, camera z = robot x.
  Eigen::Matrix3d axes;
  axes << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  const double cp = std::cos(pitch_down_rad), sp = std::sin(pitch_down_rad);
  // Columns: the pitched camera's axes in the level camera's frame (y down, z forward); a
  // positive pitch turns the optical axis toward +y, the floor.
  Eigen::Matrix3d pitch;
  pitch << 1, 0, 0, 0, cp, sp, 0, -sp, cp;
  const double cy = std::cos(yaw_rad), sy = std::sin(yaw_rad);
  Eigen::Matrix3d yaw;  // camera-to-robot yaw about robot z
  yaw << cy, -sy, 0, sy, cy, 0, 0, 0, 1;
  camera->R_cam_robot = pitch.transpose() * axes * yaw.transpose();
  camera->t_cam_robot = -camera->R_cam_robot * position_robot;
}

bool ProjectToPixelWithJacobian(const CameraModel& cam, const Eigen::Vector3d& p_robot,
                                Eigen::Vector2d* uv, Eigen::Matrix<double, 2, 3>* jacobian) {
  using Jet = ceres::Jet<double, 3>;
  Eigen::Matrix<Jet, 3, 1> p;
  for (int i = 0; i < 3; ++i) p(i) = Jet(p_robot(i), i);
  Eigen::Matrix<Jet, 2, 1> out;
  if (!ProjectToPixel(cam, p, &out)) return false;
  for (int r = 0; r < 2; ++r) {
    (*uv)(r) = out(r).a;
    if (jacobian) jacobian->row(r) = out(r).v.transpose();
  }
  return true;
}

std::optional<PixelBox> BoxFromPodPosition(const CameraModel& cam, const Eigen::Vector3d& pod_robot,
                                           double person_height_m) {
  const Eigen::Vector3d left = pod_robot + Eigen::Vector3d(0, kPersonWidthM / 2, 0);
  const Eigen::Vector3d right = pod_robot - Eigen::Vector3d(0, kPersonWidthM / 2, 0);
  const Eigen::Vector3d head =
      pod_robot + Eigen::Vector3d(0, 0, (1.0 - kPodHeightFraction) * person_height_m);
  const Eigen::Vector3d feet =
      pod_robot - Eigen::Vector3d(0, 0, kPodHeightFraction * person_height_m);
  Eigen::Vector2d ul, ur, uh, uf;
  if (!ProjectToPixel(cam, left, &ul) || !ProjectToPixel(cam, right, &ur) ||
      !ProjectToPixel(cam, head, &uh) || !ProjectToPixel(cam, feet, &uf)) {
    return std::nullopt;
  }
  PixelBox box;
  box.w = ur.x() - ul.x();        // eq. (initial:A)
  box.h = uf.y() - uh.y();        // eq. (initial:B)
  box.u = (ul.x() + ur.x()) / 2;  // eq. (initial:C)
  box.v = (uf.y() + uh.y()) / 2;  // eq. (initial:D)
  // Close to the image plane the corners can fold over; such a box means nothing.
  if (!(box.w > 0 && box.h > 0)) return std::nullopt;
  return box;
}

}  // namespace camsonar
