#include "eval/front_end_metrics.h"

#include <cmath>

#include "eval/truth.h"

namespace camsonar {

FrontEndTruthErrors ScoreFrontEnd(const std::vector<FrontEndStats::Frame>& per_frame,
                                  const std::vector<TruthSample>& truth) {
  FrontEndTruthErrors e;
  std::vector<double> times;
  for (const FrontEndStats::Frame& f : per_frame) times.push_back(f.t);
  const std::vector<const TruthSample*> at = TruthAtTimes(truth, times);
  for (size_t i = 1; i < per_frame.size(); ++i) {
    const TrackerOutput& out = per_frame[i].out;
    if (out.lost || !at[i] || !(at[i]->visible > 0.9)) continue;
    const PixelBox& tb = at[i]->box;
    e.scale_error += std::abs(out.box.h / tb.h - 1.0);
    e.centre_error_px += std::hypot(out.box.u - tb.u, out.box.v - tb.v);
    ++e.scored_frames;
  }
  if (e.scored_frames > 0) {
    e.scale_error /= e.scored_frames;
    e.centre_error_px /= e.scored_frames;
  }
  return e;
}

}  // namespace camsonar
