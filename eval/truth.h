// Ground truth at a time: interpolated (for estimates, which come at measurement times) or
// matched exactly (for frames and sonar readings, which truth.csv is sampled at).
#pragma once

#include <Eigen/Core>
#include <deque>
#include <memory>
#include <vector>

#include "io/run.h"

namespace camsonar {

// Linear interpolation of the true position; NaN outside the truth's time span.
class TruthTrack {
 public:
  explicit TruthTrack(const std::vector<TruthSample>& samples) : s_(samples) {}
  bool empty() const { return s_.empty(); }
  const std::vector<TruthSample>& samples() const { return s_; }
  Eigen::Vector3d At(double t) const;
  // Central difference over +-20 ms.
  Eigen::Vector3d Velocity(double t) const;

 private:
  const std::vector<TruthSample>& s_;
};

// The same interpolation over truth.csv read as it is needed, for logs too long to hold: At()
// and Velocity() read ahead as far as they must, Forget() drops what lies before a time no
// later query will go back to (one sample before it is kept to interpolate from).
class TruthStream {
 public:
  explicit TruthStream(const std::string& path);  // "" gives no truth
  bool empty() const { return !reader_; }
  Eigen::Vector3d At(double t);  // NaN outside the truth's span, as TruthTrack
  Eigen::Vector3d Velocity(double t);
  void Forget(double before_t);
  long samples_read() const { return read_; }
  // Reads the rest (the file's checks all apply), so samples_read() counts them all.
  void ReadToEnd();

 private:
  void ReadUntil(double t);
  std::unique_ptr<TruthCsvReader> reader_;
  std::deque<TruthSample> buffer_;
  bool at_end_ = false;
  long read_ = 0;
};

// For each of `times` (ascending), the truth sample taken within 1 us of it, or null.
std::vector<const TruthSample*> TruthAtTimes(const std::vector<TruthSample>& truth,
                                             const std::vector<double>& times);

// The frames' times of a run.
std::vector<double> FrameTimes(const Run& run);

}  // namespace camsonar
