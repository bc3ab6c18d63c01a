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

// How tall the person stands in the image when the pod is at pod_z and the floor at floor_z
// (robot frame): the feet are on the floor and the pod at kPodHeightFraction of the visible
// height (eq. initial_def), so a seated or crouching wearer, whose pod has come down, is a
// shorter box. Never taller than the person nor shorter than half of them (seated about 0.7,
// crouching about 0.6 of the standing height). A floor_z that is not finite: the person's height.
double VisibleHeight(double pod_z, double floor_z, double person_height_m);

}  // namespace camsonar
