// eval-tracker's outputs: per-tracker metrics (JSON and a terminal table), the PCE of our
// response by visibility (eq. PCE: does the threshold separate clear from hidden frames?), and
// the per-frame and per-occlusion CSVs of our tracker.
#pragma once

#include <string>
#include <vector>

#include "eval/tracker_metrics.h"
#include "io/json_writer.h"

namespace camsonar {

std::string TrackerTableHeader();
std::string TrackerTableRow(const std::string& name, const TrackerScore& s);
void AddTrackerScore(JsonWriter* json, const std::string& name, const TrackerScore& s);

// Our PCE per view class, from the frame after `first` on.
struct PceByView {
  std::vector<double> values[4];  // indexed by View
};
PceByView CollectPce(const TrackerTrace& ours, const std::vector<SequenceFrame>& frames,
                     size_t first);
// Adds "pce" to the JSON, returns the terminal table.
std::string AddPceByView(JsonWriter* json, const PceByView& pce, double threshold);
// Histograms over [0, 0.6] of the clear, partly and fully hidden classes, with the threshold.
void WritePceHistogram(const PceByView& pce, double threshold, const std::string& path);

// One sequence's scores, every tracker's (ours first), and its terminal table.
struct SequenceScores {
  std::string name;
  long frames = 0;
  std::vector<std::pair<std::string, TrackerScore>> scores;
  std::string table;
};
// summary.csv (sequence, tracker, frames, precision_20px, success_auc, fps, lost_flag_on_clear,
// lost_frames) and summary.json over many sequences, with each tracker's mean; returns the
// terminal table (per-sequence rows, means, and how often ours is at least CSRT's AUC).
std::string WriteTrackerSummary(const std::vector<SequenceScores>& sequences,
                                const std::string& dir);

// camsonar_frames.csv: t, visible, view, pce, peak, lost, iou.
void WriteTraceCsv(const TrackerTrace& trace, const std::vector<SequenceFrame>& frames,
                   size_t first, const std::string& path);
// camsonar_occlusions.csv: start_t, end_t, duration_s, glimpses, reacquire_s.
void WriteOcclusionsCsv(const TrackerScore& s, const std::vector<SequenceFrame>& frames,
                        const std::string& path);

}  // namespace camsonar
