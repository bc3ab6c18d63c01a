#include "estimator/rts.h"

#include "estimator/measurement_update.h"

namespace camsonar {

std::vector<StateEstimate> RtsSmooth(const std::vector<Ekf::Step>& steps, const MotionSpec& motion,
                                     const HeightBounds& bounds) {
  std::vector<StateEstimate> out(steps.size());
  if (steps.empty()) return out;
  out.back() = {steps.back().t, steps.back().x, steps.back().P};
  for (size_t k = steps.size() - 1; k-- > 0;) {
    const Ekf::Step &s = steps[k], &next = steps[k + 1];
    if (next.restarted) {  // a new chain begins at next: nothing after it reaches back
      out[k] = {s.t, s.x, s.P};
      continue;
    }
    const StateMatrix F = motion.Transition(next.t - s.t);
    // C = P_k F^T P_pred(k+1)^-1
    const StateMatrix C = s.P * F.transpose() * next.P_pred.inverse();
    out[k].t = s.t;
    out[k].x = s.x + C * (out[k + 1].x - next.x_pred);
    out[k].P = s.P + C * (out[k + 1].P - next.P_pred) * C.transpose();
    out[k].P = 0.5 * (out[k].P + out[k].P.transpose());
  }
  for (StateEstimate& e : out) ApplyHeightBounds(bounds, &e.x, e.P);
  return out;
}

}  // namespace camsonar
