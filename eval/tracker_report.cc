#include "eval/tracker_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include "eval/plot.h"
#include "io/csv.h"

namespace camsonar {

std::string TrackerTableHeader() {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-13s %9s %9s %8s %7s %10s %10s %9s %9s %9s\n", "tracker",
                "prec@20px", "succ_auc", "fps", "lost", "lost_rec", "false_lost", "reacq_s",
                "fast_all", "fast_2s");
  return buf;
}

std::string TrackerTableRow(const std::string& name, const TrackerScore& s) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%-13s %9.3f %9.3f %8.1f %7ld %10.3f %10.3f %9.2f %6d/%-2d %6d/%-2d\n",
                name.c_str(), s.precision_20px, s.success_auc, s.fps, s.lost_frames,
                s.lost_flag_recall, s.lost_flag_on_clear, s.reacquire_s, s.all.fast, s.all.ended,
                s.up_to_2s.fast, s.up_to_2s.ended);
  return buf;
}

void AddTrackerScore(JsonWriter* json, const std::string& name, const TrackerScore& s) {
  json->Begin(name)
      .Number("precision_20px", s.precision_20px)
      .Number("success_auc", s.success_auc)
      .Number("fps", s.fps)
      .Number("lost_frames", s.lost_frames)
      .Number("reacquire_s", s.reacquire_s)
      .Number("occlusions_ended", s.all.ended)
      .Number("reacquired_within_0_5s", s.all.fast)
      .Number("occlusions_up_to_2s", s.up_to_2s.ended)
      .Number("reacquired_within_0_5s_up_to_2s", s.up_to_2s.fast)
      .Number("strict_occlusions_ended", s.strict.ended)
      .Number("strict_reacquired_within_0_5s", s.strict.fast)
      .Number("reentries_into_view", s.reentry.ended)
      .Number("reacquired_within_0_5s_after_reentry", s.reentry.fast)
      .Number("lost_flag_recall", s.lost_flag_recall)
      .Number("lost_flag_on_clear", s.lost_flag_on_clear)
      .Number("out_of_view_frames", s.out_of_view_frames)
      .Number("lost_flag_out_of_view", s.lost_flag_out_of_view)
      .Number("lost_flag_on_target", s.lost_flag_on_target)
      .Number("captured_frames", s.captured_frames)
      .Number("captures", s.captures)
      .End();
}

PceByView CollectPce(const TrackerTrace& ours, const std::vector<SequenceFrame>& frames,
                     size_t first) {
  PceByView p;
  for (size_t k = 1; k < ours.boxes.size(); ++k)
    p.values[static_cast<int>(frames[first + k].view)].push_back(ours.pce[k]);
  return p;
}

std::string AddPceByView(JsonWriter* json, const PceByView& pce, double threshold) {
  json->Begin("pce");
  std::string table =
      "PCE of camsonar's response by visibility (median, 10th and 90th percentile, share below "
      "threshold):\n";
  char buf[256];
  for (int c = 0; c < 4; ++c) {
    std::vector<double> v = pce.values[c];
    std::sort(v.begin(), v.end());
    const double below =
        v.empty()
            ? std::nan("")
            : static_cast<double>(std::lower_bound(v.begin(), v.end(), threshold) - v.begin()) /
                  v.size();
    const char* name = ViewName(static_cast<View>(c));
    json->Begin(name)
        .Number("frames", v.size())
        .Number("median", SortedQuantile(v, 0.5))
        .Number("p10", SortedQuantile(v, 0.1))
        .Number("p90", SortedQuantile(v, 0.9));
    json->Number("below_threshold", below).End();
    std::snprintf(buf, sizeof buf,
                  "  %-14s %5zu frames  median %.3f  p10 %.3f  p90 %.3f  below %.2f: %.3f\n", name,
                  v.size(), SortedQuantile(v, 0.5), SortedQuantile(v, 0.1), SortedQuantile(v, 0.9),
                  threshold, below);
    table += buf;
  }
  json->End();
  return table;
}

void WritePceHistogram(const PceByView& pce, double threshold, const std::string& path) {
  const cv::Scalar colours[3] = {{40, 160, 40}, {0, 140, 230}, {30, 30, 200}};
  std::vector<Series> hist;
  for (int c = 0; c < 3; ++c) {
    const std::vector<double>& values = pce.values[c];
    Series h{ViewName(static_cast<View>(c)), colours[c], {}, {}, {}};
    const int bins = 60;
    std::vector<double> count(bins, 0);
    for (double v : values) count[std::min(bins - 1, static_cast<int>(v / 0.6 * bins))] += 1;
    for (int b = 0; b < bins; ++b) {
      h.t.push_back((b + 0.5) * 0.6 / bins);
      h.y.push_back(values.empty() ? 0 : count[b] / values.size());
    }
    hist.push_back(h);
  }
  hist.push_back({"threshold " + std::to_string(threshold).substr(0, 4),
                  {0, 0, 0},
                  {threshold, threshold},
                  {0, 0.3},
                  {}});
  WritePanels(
      {PlotPanel("PCE of the response map by visibility of the person (fraction of frames per bin)",
                 "share", hist, 1000, 360, "%.2f")},
      path);
}

void WriteTraceCsv(const TrackerTrace& trace, const std::vector<SequenceFrame>& frames,
                   size_t first, const std::string& path) {
  CsvWriter w(path, {"t", "visible", "view", "pce", "peak", "lost", "iou"});
  for (size_t k = 0; k < trace.boxes.size(); ++k) {
    const SequenceFrame& fr = frames[first + k];
    const bool known = std::isfinite(fr.truth.u);
    w.Field(fr.t, 6).Field(known ? fr.visible : 0.0, 4).Field(ViewName(fr.view));
    w.Field(trace.pce[k], 5).Field(trace.peak[k], 5).Field(static_cast<long>(trace.lost[k]));
    w.Field(known ? IoU(trace.boxes[k], fr.truth) : 0.0, 4);
    w.EndRow();
  }
  w.Close();
}

void WriteOcclusionsCsv(const TrackerScore& s, const std::vector<SequenceFrame>& frames,
                        const std::string& path) {
  CsvWriter w(path, {"start_t", "end_t", "duration_s", "glimpses", "reacquire_s"});
  for (size_t e = 0; e < s.occlusions.size(); ++e) {
    const Absence& a = s.occlusions[e];
    w.Field(a.start_t, 4).Field(frames[a.end].t, 4).Field(a.duration, 4);
    w.Field(static_cast<long>(a.glimpses)).Field(s.reacquire_per_occlusion[e], 4);
    w.EndRow();
  }
  w.Close();
}

std::string WriteTrackerSummary(const std::vector<SequenceScores>& sequences,
                                const std::string& dir) {
  CsvWriter csv(dir + "/summary.csv", {"sequence", "tracker", "frames", "precision_20px",
                                       "success_auc", "fps", "lost_flag_on_clear", "lost_frames",
                                       "lost_flag_on_target", "captures", "captured_frames"});
  struct Mean {
    double precision = 0, auc = 0, fps = 0, lost_clear = 0, on_target = 0;
    int n = 0, lost_clear_n = 0, on_target_n = 0;
    long captures = 0, captured = 0;
  };
  std::vector<std::string> names;
  std::map<std::string, Mean> means;
  char buf[256];
  std::string table;
  std::snprintf(buf, sizeof buf, "%-12s %-13s %6s %9s %9s %8s %10s %6s %11s %8s %8s\n", "sequence",
                "tracker", "frames", "prec@20px", "succ_auc", "fps", "lost_clear", "lost",
                "lost_on_tgt", "captures", "captured");
  table += buf;
  int ours_ge_csrt = 0, with_csrt = 0;
  for (const SequenceScores& q : sequences) {
    double ours_auc = std::nan(""), csrt_auc = std::nan("");
    for (const auto& [name, s] : q.scores) {
      if (!means.count(name)) names.push_back(name);
      Mean& m = means[name];
      m.precision += s.precision_20px;
      m.auc += s.success_auc;
      m.fps += s.fps;
      ++m.n;
      if (std::isfinite(s.lost_flag_on_clear)) {
        m.lost_clear += s.lost_flag_on_clear;
        ++m.lost_clear_n;
      }
      if (std::isfinite(s.lost_flag_on_target)) {
        m.on_target += s.lost_flag_on_target;
        ++m.on_target_n;
      }
      m.captures += s.captures;
      m.captured += s.captured_frames;
      if (&name == &q.scores.front().first) ours_auc = s.success_auc;
      if (name == "opencv_csrt") csrt_auc = s.success_auc;
      csv.Field(q.name).Field(name).Field(q.frames).Field(s.precision_20px, 4);
      csv.Field(s.success_auc, 4).Field(s.fps, 1).Field(s.lost_flag_on_clear, 4);
      csv.Field(s.lost_frames).Field(s.lost_flag_on_target, 4).Field(s.captures);
      csv.Field(s.captured_frames).EndRow();
      std::snprintf(buf, sizeof buf,
                    "%-12s %-13s %6ld %9.3f %9.3f %8.1f %10.3f %6ld %11.3f %8ld %8ld\n",
                    q.name.c_str(), name.c_str(), q.frames, s.precision_20px, s.success_auc, s.fps,
                    s.lost_flag_on_clear, s.lost_frames, s.lost_flag_on_target, s.captures,
                    s.captured_frames);
      table += buf;
    }
    if (std::isfinite(csrt_auc)) {
      ++with_csrt;
      ours_ge_csrt += ours_auc >= csrt_auc;
    }
  }
  csv.Close();
  JsonWriter json;
  json.Begin().Number("sequences", sequences.size()).Begin("mean");
  table += "mean over " + std::to_string(sequences.size()) + " sequences:\n";
  for (const std::string& name : names) {
    const Mean& m = means[name];
    const double lost = m.lost_clear_n ? m.lost_clear / m.lost_clear_n : std::nan("");
    const double on_target = m.on_target_n ? m.on_target / m.on_target_n : std::nan("");
    json.Begin(name)
        .Number("precision_20px", m.precision / m.n)
        .Number("success_auc", m.auc / m.n)
        .Number("fps", m.fps / m.n)
        .Number("lost_flag_on_clear", lost)
        .Number("lost_flag_on_target", on_target)
        .Number("captures", m.captures)
        .Number("captured_frames", m.captured)
        .End();
    std::snprintf(buf, sizeof buf,
                  "%-12s %-13s %6s %9.3f %9.3f %8.1f %10.3f %6s %11.3f %8ld %8ld\n", "mean",
                  name.c_str(), "", m.precision / m.n, m.auc / m.n, m.fps / m.n, lost, "",
                  on_target, m.captures, m.captured);
    table += buf;
  }
  json.End();
  if (with_csrt > 0) {
    json.Number("ours_auc_at_least_csrt", ours_ge_csrt);
    table += "camsonar's success AUC >= CSRT's on " + std::to_string(ours_ge_csrt) + " of " +
             std::to_string(with_csrt) + " sequences\n";
  }
  json.End();
  std::ofstream(dir + "/summary.json") << json.str() << "\n";
  return table;
}

}  // namespace camsonar
