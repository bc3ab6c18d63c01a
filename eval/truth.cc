#include "eval/truth.h"

#include <algorithm>
#include <cmath>

namespace camsonar {

namespace {
template <typename Samples>
Eigen::Vector3d Interpolate(const Samples& s, double t) {
  if (s.empty() || t < s.front().t - 1e-9 || t > s.back().t + 1e-9)
    return Eigen::Vector3d::Constant(std::nan(""));
  auto it = std::lower_bound(s.begin(), s.end(), t,
                             [](const TruthSample& a, double v) { return a.t < v; });
  if (it == s.end()) return s.back().position;
  if (std::abs(it->t - t) < 1e-9 || it == s.begin()) return it->position;
  const TruthSample& b = *it;
  const TruthSample& a = *(it - 1);
  const double f = (t - a.t) / (b.t - a.t);
  return (1 - f) * a.position + f * b.position;
}
}  // namespace

Eigen::Vector3d TruthTrack::At(double t) const { return Interpolate(s_, t); }

TruthStream::TruthStream(const std::string& path) {
  if (!path.empty()) reader_ = std::make_unique<TruthCsvReader>(path);
}

void TruthStream::ReadUntil(double t) {
  // Past t by more than the interpolation's tolerance, so At(t) sees the sample after it.
  while (!at_end_ && (buffer_.empty() || buffer_.back().t <= t + 1e-9)) {
    TruthSample s;
    if (!reader_->Next(&s)) {
      at_end_ = true;
      break;
    }
    buffer_.push_back(s);
    ++read_;
  }
}

Eigen::Vector3d TruthStream::At(double t) {
  if (!reader_) return Eigen::Vector3d::Constant(std::nan(""));
  ReadUntil(t);
  return Interpolate(buffer_, t);
}

Eigen::Vector3d TruthStream::Velocity(double t) { return (At(t + 0.02) - At(t - 0.02)) / 0.04; }

void TruthStream::Forget(double before_t) {
  while (buffer_.size() > 1 && buffer_[1].t < before_t) buffer_.pop_front();
}

void TruthStream::ReadToEnd() {
  if (!reader_) return;
  ReadUntil(1e300);
  buffer_.clear();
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
