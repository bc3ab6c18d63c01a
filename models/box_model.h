// The person's box in the image from a 3-D pod position and the person's height: the initial box
// of the tracker (eqs. initial_def, initial) and the scale the 3-D estimate predicts (eq.
// scale_3d).
#pragma once

#include <Eigen/Core>
#include <optional>

#include "models/camera_model.h"

namespace camsonar {

// Person geometry of the paper's experiments (eq. initial_def).
constexpr double kPersonWidthM = 0.4;
constexpr double kPodHeightFraction = 0.5;  // pod to feet, as a fraction of the height

// A box by its centre, width and height, in pixels.
struct PixelBox {
  double u = 0, v = 0, w = 0, h = 0;
};

// eqs. (initial_def, initial): the box of a person of height `person_height_m` whose pod is at
// `pod_robot`. Empty when a boundary point cannot be projected.
std::optional<PixelBox> BoxFromPodPosition(const CameraModel& cam, const Eigen::Vector3d& pod_robot,
                                           double person_height_m);

}  // namespace camsonar
