// Where the pod can be: worn by a person who stands on the floor, it is never below the floor
// nor above the wearer's head. The estimators hold the height to that range as an inequality
// constraint on z (docs/estimators.md, "The pod's height bounds"): the EKF projects its estimate
// onto it (the estimate projection of Simon and Chia: the mean conditioned on z at the bound it
// crossed, the covariance kept), the smoothers minimise their cost subject to it (Ceres in an
// active-set loop, the chain solver by projected Gauss-Newton; problems/trajectory_problem.cc).
// Without it a camera measurement that passes the gate while the height is uncertain (after the
// camera was blind: the sonar sees no height) can take the estimate metres below the floor, where
// nothing brings it back.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

namespace camsonar {

struct HeightBounds {
  double min_z = -std::numeric_limits<double>::infinity();  // robot frame, metres
  double max_z = std::numeric_limits<double>::infinity();

  bool active() const { return std::isfinite(min_z) || std::isfinite(max_z); }
  // The nearest height inside the range.
  double Clamp(double z) const { return std::min(std::max(z, min_z), max_z); }
  bool Outside(double z) const { return z < min_z || z > max_z; }
  // Whether a step along -gradient_z from z would leave the range: z on a bound, pushed out.
  bool Blocks(double z, double gradient_z) const {
    return (z <= min_z && gradient_z > 0) || (z >= max_z && gradient_z < 0);
  }
};

}  // namespace camsonar
