#include "eval/tracker_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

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

}  // namespace camsonar
