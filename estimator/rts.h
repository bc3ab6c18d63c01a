// The extended Rauch-Tung-Striebel backward pass over the EKF's steps: the linear-time
// smoothing reference beside the batch smoother.
#pragma once

#include "estimator/ekf.h"

namespace camsonar {

std::vector<StateEstimate> RtsSmooth(const std::vector<Ekf::Step>& steps, const MotionSpec& motion);

}  // namespace camsonar
