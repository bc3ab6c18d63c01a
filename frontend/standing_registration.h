// The tracker's box registered against a standing wearer's. The correlation filter learns its
// template from the box eq. (initial) places on the first frame, and keeps that placement
// relative to the person for as long as it tracks them: a box set 20 px too high on the first
// frame stays a twelfth of its height too high for the whole run, which the camera turns into a
// constant height error of that fraction of the person's height. On a shaking camera the first
// frame's pitch sets that offset (docs/vision.md, "The box's vertical registration"). Where the
// floor is known, a standing wearer's box at the estimated (x, y) says where the box's centre
// belongs; the median of the tracked box's deviation from it over a window is the template's
// offset, robust to the minority of frames in which the wearer sits or crouches.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <utility>

#include "models/box_model.h"
#include "models/camera_model.h"

namespace camsonar {

// The vertical deviation of a tracked box from a standing wearer's at the position x (robot
// frame; only x and y are used), as a fraction of the tracked box's height: positive when the
// box is lower in the image. NaN where the floor (floor_z) is not known or the standing box
// does not project.
double StandingDeviation(const PixelBox& box, const CameraModel& camera, const Eigen::Vector3d& x,
                         double floor_z, double person_height_m);

// The running median of the deviations seen over the last window_s seconds: the box's offset
// (fraction of its height) to take off each tracked box's centre. 0 until min_samples are in;
// after a gap longer than the window (the person lost), the last offset until they are again:
// the template, and so its offset, is the same.
class StandingRegistration {
 public:
  explicit StandingRegistration(double window_s, int min_samples = 25)
      : window_s_(window_s), min_samples_(min_samples) {}
  void Add(double t, double deviation);
  double offset() const { return offset_; }

 private:
  static constexpr size_t kMaxSamples = 4096;
  double window_s_;
  int min_samples_;
  std::deque<std::pair<double, double>> seen_;  // (t, deviation), oldest first
  double offset_ = 0;
};

}  // namespace camsonar
