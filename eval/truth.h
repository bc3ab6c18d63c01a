// Ground truth at a time: interpolated (for estimates, which come at measurement times) or
// matched exactly (for frames and sonar readings, which truth.csv is sampled at).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "io/run.h"

namespace camsonar {

// Linear interpolation of the true position; NaN outside the truth's time span.
class TruthTrack {
 public:
  explicit TruthTrack(const std::vector<TruthSample>& samples) : s_(samples) {}
  bool empty() const { return s_.empty(); }
  Eigen::Vector3d At(double t) const;
  // Central difference over +-20 ms.
  Eigen::Vector3d Velocity(double t) const;

 private:
  const std::vector<TruthSample>& s_;
};

// For each of `times` (ascending), the truth sample taken within 1 us of it, or null.
std::vector<const TruthSample*> TruthAtTimes(const std::vector<TruthSample>& truth,
                                             const std::vector<double>& times);

// The frames' times of a run.
std::vector<double> FrameTimes(const Run& run);

}  // namespace camsonar
