// From a 3-D estimate to what the tracker is told (its TrackerPrior), and from the tracker's
// output to a camera measurement: the two conversions between the estimators' world (metres,
// robot frame) and the tracker's (pixels).
#pragma once

#include <Eigen/Core>

#include "models/camera_model.h"
#include "models/measurement.h"
#include "vision/kcf_tracker.h"

namespace camsonar {

// How the prior's scale uncertainty sigma_3D is formed (eq. scale).
enum class ScaleSigma {
  kPropagated,  // P propagated through s_3D(x)
  kPaper,       // sqrt(P(3,3)), the paper's choice
};
const char* ScaleSigmaName(ScaleSigma s);
// "propagated" or "paper"; std::invalid_argument otherwise.
ScaleSigma ParseScaleSigma(const std::string& name);

// The prior for a frame from the position x and covariance P predicted at its time: the pod's
// pixel h_C(x), its covariance H P H^T, and the scale s_3D(x) (eq. scale_3d) relative to the
// initial box height with its spread. Invalid where x does not project.
TrackerPrior PixelPriorFromPosition(const CameraModel& camera, const Eigen::Vector3d& x,
                                    const Eigen::Matrix3d& P, double person_height_m,
                                    double initial_box_h, ScaleSigma sigma_3d);

// The camera measurement of a tracked frame taken at t: the box centre with Q_C (eq. Q-Ck).
Measurement CameraMeasurement(double t, const TrackerOutput& out);

}  // namespace camsonar
