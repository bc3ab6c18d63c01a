// The vision front end against the truth, on frames it tracked while the person was clearly
// visible (more than 90% of the person): mean |h / h_true - 1| of the box height and the mean
// centre error in pixels.
#pragma once

#include <vector>

#include "frontend/front_end.h"
#include "io/run.h"

namespace camsonar {

struct FrontEndTruthErrors {
  double scale_error = 0, centre_error_px = 0;
  long scored_frames = 0;
};

// `per_frame` as RunFrontEnds leaves it (the first entry, the initial box, is not scored).
FrontEndTruthErrors ScoreFrontEnd(const std::vector<FrontEndStats::Frame>& per_frame,
                                  const std::vector<TruthSample>& truth);

}  // namespace camsonar
