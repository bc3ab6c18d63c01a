#include "models/box_model.h"

#include <algorithm>
#include <cmath>

namespace camsonar {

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

double VisibleHeight(double pod_z, double floor_z, double person_height_m) {
  if (!std::isfinite(floor_z)) return person_height_m;
  return std::clamp((pod_z - floor_z) / kPodHeightFraction, 0.5 * person_height_m, person_height_m);
}

}  // namespace camsonar
