#include "models/camera_model.h"

#include <cmath>

namespace camsonar {

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Eigen::Vector2d PixelToNormalised(const CameraModel& cam, const Eigen::Vector2d& uv) {
  const Eigen::Vector2d xd((uv.x() - cam.cx) / cam.fx, (uv.y() - cam.cy) / cam.fy);
  const auto& d = cam.distortion;
  Eigen::Vector2d x = xd;
  for (int i = 0; i < 50; ++i) {
    const double r2 = x.squaredNorm();
    const double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    const Eigen::Vector2d tangential(2 * d[2] * x.x() * x.y() + d[3] * (r2 + 2 * x.x() * x.x()),
                                     d[2] * (r2 + 2 * x.y() * x.y()) + 2 * d[3] * x.x() * x.y());
    x = (xd - tangential) / radial;
  }
  return x;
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

}  // namespace camsonar
