#include "frontend/pixel_prior.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "models/box_model.h"
#include "models/projections.h"

namespace camsonar {
namespace {

// eq. (scale_3d): the person's projected height at x over the initial height, and its standard
// deviation with P propagated through it (numerically). With the floor known the height is the
// one the pod's height implies (VisibleHeight), so z's uncertainty enters sigma too.
void PredictScale(const CameraModel& cam, const Eigen::Vector3d& x, const Eigen::Matrix3d& P,
                  double height, double floor_z, double initial_h, double* s, double* sigma) {
  auto scale_at = [&](const Eigen::Vector3d& p) {
    const auto box = BoxFromPodPosition(cam, p, VisibleHeight(p.z(), floor_z, height));
    return box ? box->h / initial_h : std::nan("");
  };
  *s = scale_at(x);
  Eigen::RowVector3d J;
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d(i) = 1e-4;
    J(i) = (scale_at(x + d) - scale_at(x - d)) / 2e-4;
  }
  *sigma = std::sqrt(std::max(0.0, (J * P * J.transpose())(0, 0)));
}

}  // namespace

const EnumNames<ScaleSigma>& ScaleSigmaNames() {
  static const EnumNames<ScaleSigma> names = {{"propagated", ScaleSigma::kPropagated},
                                              {"paper", ScaleSigma::kPaper}};
  return names;
}

TrackerPrior PixelPriorFromPosition(const CameraModel& camera, const Eigen::Vector3d& x,
                                    const Eigen::Matrix3d& P, double person_height_m,
                                    double floor_z, double initial_box_h, ScaleSigma sigma_3d) {
  TrackerPrior prior;
  Eigen::Vector2d uv;
  Eigen::Matrix<double, 2, 3> H;
  if (!EvaluateWithJacobian(CameraProjection{camera}, x, &uv, &H)) return prior;
  prior.valid = true;
  prior.uv = uv;
  prior.covariance = H * P * H.transpose();
  PredictScale(camera, x, P, person_height_m, floor_z, initial_box_h, &prior.scale,
               &prior.scale_sigma);
  if (sigma_3d == ScaleSigma::kPaper) prior.scale_sigma = std::sqrt(P(2, 2));
  // A scale that would make the box implausible (the estimate collapsed towards the camera, or
  // ran far off) is not fused into the tracker's.
  const double h = prior.scale * initial_box_h;
  if (!std::isfinite(prior.scale) || !(h >= 8 && h <= 1.5 * camera.height)) prior.scale_sigma = 0;
  return prior;
}

bool PlausibleBox(const PixelBox& box, const CameraModel& camera, const TrackerPrior& prior,
                  double initial_box_h, bool range_sensor) {
  if (!(box.u >= 0 && box.u < camera.width && box.v >= 0 && box.v < camera.height)) return false;
  if (!(box.h >= 8 && box.h <= 1.5 * camera.height)) return false;
  if (prior.valid && std::isfinite(prior.scale) && (prior.scale_sigma > 0 || range_sensor)) {
    const double predicted = prior.scale * initial_box_h;
    if (!(box.h <= 2 * predicted && box.h >= 0.5 * predicted)) return false;
  }
  return true;
}

std::optional<PixelBox> StandingBox(const CameraModel& camera, const Eigen::Vector3d& x,
                                    double floor_z, double person_height_m) {
  if (!std::isfinite(floor_z)) return std::nullopt;
  return BoxFromPodPosition(
      camera, Eigen::Vector3d(x.x(), x.y(), floor_z + kPodHeightFraction * person_height_m),
      person_height_m);
}

bool FeetOnTheFloor(const PixelBox& box, const CameraModel& camera, const Eigen::Vector3d& x,
                    double floor_z, double person_height_m) {
  const auto standing = StandingBox(camera, x, floor_z, person_height_m);
  if (!standing) return true;
  const double floor_row = standing->v + standing->h / 2;
  return std::abs(box.v + box.h / 2 - floor_row) <= 0.5 * standing->h;
}

Measurement CameraMeasurement(double t, const TrackerOutput& out) {
  Measurement m;
  m.t = m.arrival_t = t;
  m.sensor = Sensor::kCamera;
  m.z = out.z;
  m.covariance = out.Q;
  return m;
}

}  // namespace camsonar
