#include "eval/streaming_track.h"

#include <algorithm>
#include <chrono>
#include <deque>
#include <filesystem>
#include <limits>
#include <memory>

#include "estimator/crlb.h"
#include "estimator/ekf.h"
#include "estimator/fixed_lag_smoother.h"
#include "eval/truth.h"
#include "io/measurement_log.h"

namespace camsonar {
namespace {
using Clock = std::chrono::steady_clock;

// Every stride-th of what is added, the stride doubling whenever `cap` are kept: an even
// thinning of a sequence of unknown length in bounded memory.
template <typename T>
class Thinned {
 public:
  explicit Thinned(size_t cap) : cap_(std::max<size_t>(cap, 2)) {}
  void Add(const T& v) {
    if (count_++ % stride_ != 0) return;
    kept_.push_back(v);
    if (kept_.size() < cap_) return;
    size_t j = 0;
    for (size_t i = 0; i < kept_.size(); i += 2) kept_[j++] = kept_[i];
    kept_.resize(j);
    stride_ *= 2;
  }
  const std::vector<T>& kept() const { return kept_; }

 private:
  size_t cap_, stride_ = 1, count_ = 0;
  std::vector<T> kept_;
};

// One estimator's output: written, scored against the truth, thinned for the plots.
struct Output {
  Output(const std::string& dir, const std::string& n, bool smooth, size_t plot_points)
      : name(n), smoothing(smooth), writer(dir, n), plot(plot_points) {}
  std::string name;
  bool smoothing;
  TrajectoryWriter writer;
  TrajectoryScore score;
  long estimates = 0;
  double last_t = -std::numeric_limits<double>::infinity();  // outputs come in time order
  std::deque<double> awaiting_bound;  // times of scored estimates whose bound is not out yet
  Thinned<std::pair<StateEstimate, Eigen::Vector3d>> plot;
  // The truth's clock reads truth.csv on its own, in step with this output's estimates.
  std::unique_ptr<TruthCsvReader> clock_truth;
  std::unique_ptr<TruthClockScore> clock;
  void ScoreOnTruthClock(const std::string& truth_path) {
    clock_truth = std::make_unique<TruthCsvReader>(truth_path);
    clock =
        std::make_unique<TruthClockScore>([this](TruthSample* s) { return clock_truth->Next(s); });
  }
};

StepTimes Summarise(std::vector<double> seconds) {
  StepTimes s;
  s.steps = static_cast<long>(seconds.size());
  if (seconds.empty()) return s;
  std::sort(seconds.begin(), seconds.end());
  auto quantile = [&](double q) {
    return 1e3 * seconds[std::min(seconds.size() - 1, static_cast<size_t>(q * seconds.size()))];
  };
  s.median_ms = quantile(0.5);
  s.p99_ms = quantile(0.99);
  return s;
}

}  // namespace

bool CanStream(const EstimatorRunOptions& o) {
  for (EstimatorKind k : o.which)
    if (k != EstimatorKind::kEkf && k != EstimatorKind::kFixedLag) return false;
  return !o.which.empty();
}

StreamingTrackResult StreamTrack(const StreamingTrackOptions& o, const SensorSuite& sensors) {
  const EstimatorRunOptions& ro = o.estimators;
  const EstimatorOptions& eo = ro.estimator;
  const bool want_ekf = ro.which.count(EstimatorKind::kEkf) > 0;
  const bool want_fl = ro.which.count(EstimatorKind::kFixedLag) > 0;
  StreamingTrackResult result;

  MeasurementLogReader reader(o.measurements);
  const std::uintmax_t log_bytes = std::filesystem::file_size(o.measurements);
  TruthStream truth(o.truth);
  MeasurementLogWriter log_copy(o.out_dir + "/measurements.csv");

  // Each stream asks the truth for non-decreasing times; what lies before all of them (less
  // the velocity's 20 ms) is never asked for again.
  double bound_asked = -std::numeric_limits<double>::infinity();
  std::vector<std::unique_ptr<Output>> outputs;
  Output* ekf_out = nullptr;
  Output* lagged_out = nullptr;
  Output* head_out = nullptr;
  if (want_ekf) {
    outputs.push_back(std::make_unique<Output>(o.out_dir, "ekf", false, o.plot_points));
    ekf_out = outputs.back().get();
  }
  if (want_fl) {
    outputs.push_back(std::make_unique<Output>(o.out_dir, "fixed_lag", true, o.plot_points));
    lagged_out = outputs.back().get();
    outputs.push_back(std::make_unique<Output>(o.out_dir, "fixed_lag_head", false, o.plot_points));
    head_out = outputs.back().get();
  }
  if (!truth.empty())
    for (auto& out : outputs) out->ScoreOnTruthClock(o.truth);
  auto emit = [&](Output* out, const StateEstimate& e) {
    out->writer.Add(e);
    ++out->estimates;
    out->last_t = e.t;
    if (truth.empty()) return;
    out->clock->AddEstimate(e.t, e.x.head<3>());
    const Eigen::Vector3d p = truth.At(e.t);
    out->score.Add(e, p);
    if (p.allFinite()) out->awaiting_bound.push_back(e.t);
    out->plot.Add({e, p});
  };

  std::unique_ptr<CramerRaoBoundStream> bounds;
  if (!truth.empty()) {
    const double lookahead = std::max(o.bound_lookahead_s, ro.lag_s + 1.0);
    bounds = std::make_unique<CramerRaoBoundStream>(
        sensors, eo,
        [&](double t) {
          bound_asked = t;
          return TrueStateAt(truth, t, eo, eo.initial_position);
        },
        lookahead);
    bounds->on_bound = [&](double t, const StateMatrix& filtering, const StateMatrix& smoothing) {
      for (auto& out : outputs) {
        std::deque<double>& q = out->awaiting_bound;
        while (!q.empty() && q.front() < t) q.pop_front();  // no bound at that time
        while (!q.empty() && q.front() == t) {
          out->score.AddBound((out->smoothing ? smoothing : filtering).diagonal().head<3>());
          q.pop_front();
        }
      }
    };
  }

  std::unique_ptr<Ekf> ekf;
  double ekf_seconds = 0, fl_seconds = 0;
  if (want_ekf) {
    ekf = std::make_unique<Ekf>(sensors, eo);
    ekf->set_reset_after_s(ro.ekf_reset_after_s);
    ekf->on_final = [&](const StateEstimate& e) { emit(ekf_out, e); };
  }
  std::unique_ptr<FixedLagSmoother> fl;
  if (want_fl) {
    fl = std::make_unique<FixedLagSmoother>(sensors, eo, ro.lag_s, ro.fixed_lag_solve);
    fl->set_reset_after_s(ro.fixed_lag_reset_after_s);
    fl->set_record_step_times(false);
    fl->on_lagged = [&](const StateEstimate& e) { emit(lagged_out, e); };
    fl->on_head = [&](const StateEstimate& e) { emit(head_out, e); };
  }

  // The fixed-lag step times of the log's first 10 minutes, and of the last 10 so far.
  std::vector<double> first_steps;
  std::deque<std::pair<double, double>> last_steps;  // (log time, seconds)
  double first_t = std::numeric_limits<double>::quiet_NaN(), newest_t = -1e300;
  Measurement m;
  long rows = 0;
  while (reader.Next(&m)) {
    ++rows;
    log_copy.Add(m);
    if (std::isnan(first_t)) first_t = m.t;
    newest_t = std::max(newest_t, m.t);
    if (ekf) {
      const auto t0 = Clock::now();
      ekf->Add(m);
      ekf_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    }
    if (fl) {
      const auto t0 = Clock::now();
      fl->Add(m);
      const double s = std::chrono::duration<double>(Clock::now() - t0).count();
      fl_seconds += s;
      if (m.t < first_t + 600) first_steps.push_back(s);
      last_steps.emplace_back(m.t, s);
      while (last_steps.front().first < newest_t - 600) last_steps.pop_front();
    }
    if (bounds) bounds->Add(m);
    if (!truth.empty()) {
      double oldest = bounds ? bound_asked : newest_t;
      for (const auto& out : outputs) oldest = std::min(oldest, out->last_t);
      truth.Forget(oldest - 0.05);
    }
    if (o.progress && rows % 4096 == 0)
      o.progress(static_cast<double>(reader.bytes_read()) / std::max<std::uintmax_t>(1, log_bytes),
                 m.t);
  }
  if (ekf) ekf->Finish();
  if (fl) fl->Finish();
  if (bounds) bounds->Finish();
  if (o.progress) o.progress(1.0, newest_t);
  log_copy.Close();
  truth.ReadToEnd();  // every row checked and counted, as the in-memory path reads them all

  result.measurements = rows;
  result.truth_samples = truth.samples_read();
  if (bounds) result.bound_left_out = bounds->left_out();
  for (auto& out : outputs) {
    out->writer.Close();
    EstimatorSummary s;
    s.name = out->name;
    s.estimates = out->estimates;
    s.smoothing = out->smoothing;
    if (out.get() == ekf_out) {
      s.counts = ekf->counts();
      s.seconds = ekf_seconds;
    } else {
      s.counts = fl->counts();
      s.seconds = fl_seconds;
    }
    result.estimators.push_back(s);
    AxisStats stats;
    if (!truth.empty()) {
      stats = out->score.Result();
      out->clock->Finish();
      stats.clock_mae = out->clock->mae();
      stats.clock_n = out->clock->n();
    }
    result.stats.push_back(stats);
  }
  if (fl) {
    result.fixed_lag_first_10min = Summarise(first_steps);
    std::vector<double> last;
    for (const auto& [t, s] : last_steps) last.push_back(s);
    result.fixed_lag_last_10min = Summarise(last);
    result.fixed_lag_max_window = fl->max_window_size();
  }

  if (o.plots && !truth.empty()) {
    std::vector<EstimatorRun> runs;
    std::vector<std::vector<Eigen::Vector3d>> truth_at;
    std::vector<TruthSample> truth_line;
    for (auto& out : outputs) {
      EstimatorRun r;
      r.name = out->name;
      std::vector<Eigen::Vector3d> at;
      for (const auto& [e, p] : out->plot.kept()) {
        r.track.push_back(e);
        at.push_back(p);
        if (out == outputs.front() && p.allFinite()) {
          TruthSample s;
          s.t = e.t;
          s.position = p;
          truth_line.push_back(s);
        }
      }
      runs.push_back(std::move(r));
      truth_at.push_back(std::move(at));
    }
    WriteTrackPlots(runs, truth_at, truth_line, o.out_dir);
  }
  return result;
}

}  // namespace camsonar
