#include "eval/truth.h"

#include <algorithm>
#include <cmath>

namespace camsonar {

Eigen::Vector3d TruthTrack::At(double t) const {
  if (s_.empty() || t < s_.front().t - 1e-9 || t > s_.back().t + 1e-9)
    return Eigen::Vector3d::Constant(std::nan(""));
  auto it = std::lower_bound(s_.begin(), s_.end(), t,
                             [](const TruthSample& a, double v) { return a.t < v; });
  if (it == s_.end()) return s_.back().position;
  if (std::abs(it->t - t) < 1e-9 || it == s_.begin()) return it->position;
  const TruthSample& b = *it;
  const TruthSample& a = *(it - 1);
  const double f = (t - a.t) / (b.t - a.t);
  return (1 - f) * a.position + f * b.position;
}

Eigen::Vector3d TruthTrack::Velocity(double t) const {
  return (At(t + 0.02) - At(t - 0.02)) / 0.04;
}

std::vector<const TruthSample*> TruthAtTimes(const std::vector<TruthSample>& truth,
                                             const std::vector<double>& times) {
  std::vector<const TruthSample*> out(times.size(), nullptr);
  size_t j = 0;
  for (size_t i = 0; i < times.size(); ++i) {
    while (j < truth.size() && truth[j].t < times[i] - 1e-6) ++j;
    if (j < truth.size() && std::abs(truth[j].t - times[i]) < 1e-6) out[i] = &truth[j];
  }
  return out;
}

std::vector<double> FrameTimes(const Run& run) {
  std::vector<double> t;
  t.reserve(run.frames.size());
  for (const FrameStamp& f : run.frames) t.push_back(f.t);
  return t;
}

}  // namespace camsonar
