// From a 3-D estimate to what the tracker is told (its TrackerPrior), and from the tracker's
// output to a camera measurement: the two conversions between the estimators' world (metres,
// robot frame) and the tracker's (pixels).
#pragma once

#include <Eigen/Core>
#include <optional>

#include "io/enum_names.h"
#include "models/box_model.h"
#include "models/camera_model.h"
#include "models/measurement.h"
#include "vision/kcf_tracker.h"

namespace camsonar {

// How the prior's scale uncertainty sigma_3D is formed (eq. scale).
enum class ScaleSigma {
  kPropagated,  // P propagated through s_3D(x)
  kPaper,       // sqrt(P(3,3)), the paper's choice
};
const EnumNames<ScaleSigma>& ScaleSigmaNames();  // propagated, paper
inline const char* ScaleSigmaName(ScaleSigma s) { return NameOf(ScaleSigmaNames(), s); }

// The prior for a frame from the position x and covariance P predicted at its time: the pod's
// pixel h_C(x), its covariance H P H^T, and the scale s_3D(x) (eq. scale_3d) relative to the
// initial box height with its spread. Invalid where x does not project. `floor_z` (robot frame;
// NaN: not known or not used) makes the predicted height the one the pod's height implies
// (VisibleHeight: a seated wearer is a shorter box) instead of the standing person_height_m.
TrackerPrior PixelPriorFromPosition(const CameraModel& camera, const Eigen::Vector3d& x,
                                    const Eigen::Matrix3d& P, double person_height_m,
                                    double floor_z, double initial_box_h, ScaleSigma sigma_3d);

// Whether a tracked box may be fused: its centre inside the image, its height between 8 px and
// 1.5 image heights and, when the prior predicts the person's height (scale s_3D), within a
// factor 2 of it. Rendered runs showed boxes of 100-355 x 430-1550 px reported (and fused) while
// the person was out of view; such a frame is lost, not a measurement.
// Where the predicted height is itself implausible (prior.scale_sigma 0: the estimate collapsed
// towards the camera, or ran far off) the factor-2 check is made only with `range_sensor` (the
// sonar on). Camera measurements of a static patch, while the wearer is hidden, draw the estimate
// towards the camera centre, where every bearing is cheap; refusing them there stops the
// collapse, and the sonar's restart brings the estimate back. Without a range sensor nothing
// would, so a camera-only estimate keeps fusing.
bool PlausibleBox(const PixelBox& box, const CameraModel& camera, const TrackerPrior& prior,
                  double initial_box_h, bool range_sensor);

// The box eq. (initial) gives a person of person_height_m standing on the floor (floor_z, robot
// frame) at x's (x, y); nullopt where the floor is not known or the box does not project.
std::optional<PixelBox> StandingBox(const CameraModel& camera, const Eigen::Vector3d& x,
                                    double floor_z, double person_height_m);

// Whether a tracked box stands on the floor: people's feet are on it, so the box's bottom edge
// lies within half a standing person's projected height of the floor's row below the position
// x (robot frame; only x and y are used, so a height the box itself has pulled astray does not
// excuse it). A box floating above the person or slid down onto the floor's pattern fails. True
// where the floor (floor_z, robot frame) is not known or the floor point does not project.
bool FeetOnTheFloor(const PixelBox& box, const CameraModel& camera, const Eigen::Vector3d& x,
                    double floor_z, double person_height_m);

// The camera measurement of a tracked frame taken at t: the box centre with Q_C (eq. Q-Ck).
Measurement CameraMeasurement(double t, const TrackerOutput& out);

}  // namespace camsonar
