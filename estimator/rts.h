// The extended Rauch-Tung-Striebel backward pass over the EKF's steps: the linear-time
// smoothing reference beside the batch smoother.
#pragma once

#include "estimator/ekf.h"

namespace camsonar {

// With height bounds, the smoothed estimates are projected onto them as the filter projects its
// own (ApplyHeightBounds): the backward pass can carry a height past a bound the filter held.
std::vector<StateEstimate> RtsSmooth(const std::vector<Ekf::Step>& steps, const MotionSpec& motion,
                                     const HeightBounds& bounds = {});

}  // namespace camsonar
