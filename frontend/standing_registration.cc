#include "frontend/standing_registration.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "frontend/pixel_prior.h"

namespace camsonar {

double StandingDeviation(const PixelBox& box, const CameraModel& camera, const Eigen::Vector3d& x,
                         double floor_z, double person_height_m) {
  const auto standing = StandingBox(camera, x, floor_z, person_height_m);
  if (!standing || !(box.h > 0)) return std::nan("");
  return (box.v - standing->v) / box.h;
}

void StandingRegistration::Add(double t, double deviation) {
  if (!std::isfinite(deviation)) return;
  seen_.emplace_back(t, deviation);
  // Bounded whatever the window and the frame rate: the median is taken on every frame.
  while (!seen_.empty() && (seen_.front().first < t - window_s_ || seen_.size() > kMaxSamples))
    seen_.pop_front();
  if (static_cast<int>(seen_.size()) < min_samples_) return;
  std::vector<double> d;
  d.reserve(seen_.size());
  for (const auto& s : seen_) d.push_back(s.second);
  const auto mid = d.begin() + d.size() / 2;
  std::nth_element(d.begin(), mid, d.end());
  offset_ = *mid;
}

}  // namespace camsonar
