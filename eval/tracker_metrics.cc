#include "eval/tracker_metrics.h"

#include <algorithm>
#include <cmath>

namespace camsonar {
namespace {

// Hidden behind something while in view (out of view is not an occlusion).
bool Hidden(const SequenceFrame& f) { return f.view == View::kOccluded; }
bool Shown(const SequenceFrame& f) { return f.view == View::kClear || f.view == View::kPartly; }

}  // namespace

void TrackerTrace::Add(const PixelBox& box, bool is_lost, double pce_value, double peak_value) {
  boxes.push_back(box);
  lost.push_back(is_lost);
  pce.push_back(pce_value);
  peak.push_back(peak_value);
}

void TrackerTrace::AddUpdate(const PixelBox& box, bool ok) {
  Add(ok || boxes.empty() ? box : boxes.back(), !ok);
}

void ReacquireCounts::Add(double when) {
  ++ended;
  fast += std::isfinite(when) && when <= 0.5;
}

std::vector<Absence> Absences(const std::vector<SequenceFrame>& frames, size_t begin, size_t end,
                              View kind) {
  std::vector<Absence> out;
  auto gone = [&](size_t k) { return frames[k].view == kind; };
  size_t i = begin;
  while (i < end) {
    if (!gone(i)) {
      ++i;
      continue;
    }
    Absence a;
    a.start_t = frames[i].t;
    for (;;) {
      while (i < end && gone(i)) ++i;
      if (i >= end || !Shown(frames[i])) break;  // ran out, or turned into the other absence
      a.end = i;
      size_t j = i;  // is what follows a glimpse?
      while (j < end && Shown(frames[j]) && frames[j].visible < 0.5 &&
             frames[j].t - frames[i].t < 0.5)
        ++j;
      if (j < end && gone(j)) {
        ++a.glimpses;
        i = j;
        continue;
      }
      out.push_back(a);
      out.back().duration = frames[a.end].t - a.start_t;
      break;
    }
  }
  return out;
}

TrackerScore ScoreTracker(const TrackerTrace& r, const std::vector<SequenceFrame>& frames,
                          size_t first) {
  TrackerScore out;
  const size_t end = first + r.boxes.size();
  const std::vector<Absence> occlusions = Absences(frames, first, end, View::kOccluded);
  const std::vector<Absence> reentries = Absences(frames, first, end, View::kOutOfView);
  std::vector<size_t> strict_ends;  // every frame where a hidden person shows again
  for (size_t i = first + 1; i < end; ++i)
    if (Hidden(frames[i - 1]) && Shown(frames[i])) strict_ends.push_back(i);
  long eval = 0, within = 0, hidden = 0, hidden_flagged = 0, clear = 0, clear_flagged = 0, lost = 0,
       away = 0, away_flagged = 0, on_target = 0, on_target_flagged = 0, captured = 0, captures = 0;
  bool was_captured = false;
  std::vector<double> ious;
  for (size_t k = 0; k < r.boxes.size(); ++k) {
    const SequenceFrame& f = frames[first + k];
    lost += r.lost[k];
    if (f.view == View::kOccluded) {
      ++hidden;
      hidden_flagged += r.lost[k];
      continue;
    }
    if (f.view == View::kOutOfView) {
      ++away;
      away_flagged += r.lost[k];
      continue;
    }
    const double iou = IoU(r.boxes[k], f.truth);
    if (f.view == View::kClear) {
      ++clear;
      clear_flagged += r.lost[k];
      if (iou >= 0.5) {
        ++on_target;
        on_target_flagged += r.lost[k];
      }
    }
    double on_other = 0;
    for (const PixelBox& o : f.others) on_other = std::max(on_other, IoU(r.boxes[k], o));
    const bool now_captured = on_other >= 0.5 && on_other > iou;
    captured += now_captured;
    captures += now_captured && !was_captured;
    was_captured = now_captured;
    ++eval;
    const double d = std::hypot(r.boxes[k].u - f.truth.u, r.boxes[k].v - f.truth.v);
    within += d <= 20;
    ious.push_back(iou);  // the box reported, as OTB scores it
  }
  double auc = 0;
  for (int th = 0; th <= 20; ++th) {
    long above = 0;
    for (double v : ious) above += v > th * 0.05;
    auc += ious.empty() ? 0 : static_cast<double>(above) / ious.size();
  }
  auc /= 21;
  // Re-acquisition: from the end of each full occlusion to IoU >= 0.5 again (not lost).
  auto reacquire_time = [&](size_t k) {
    for (size_t m = k; m < r.boxes.size() && frames[first + m].t - frames[first + k].t < 5.0; ++m) {
      if (!r.lost[m] && IoU(r.boxes[m], frames[first + m].truth) >= 0.5)
        return frames[first + m].t - frames[first + k].t;
    }
    return std::nan("");
  };
  ReacquireCounts all, short_ones, strict, reentry;
  std::vector<double> reacq;
  for (const Absence& a : reentries) reentry.Add(reacquire_time(a.end - first));
  for (const Absence& oc : occlusions) {
    const double when = reacquire_time(oc.end - first);
    reacq.push_back(when);
    all.Add(when);
    if (oc.duration <= 2.0) short_ones.Add(when);
  }
  for (size_t e : strict_ends) strict.Add(reacquire_time(e - first));
  double reacq_mean = 0;
  int reacq_n = 0;
  for (double v : reacq) {
    if (std::isfinite(v)) {
      reacq_mean += v;
      ++reacq_n;
    }
  }
  reacq_mean = reacq_n ? reacq_mean / reacq_n : std::nan("");
  out.occlusions = occlusions;
  out.reacquire_per_occlusion = reacq;
  out.precision_20px = eval ? static_cast<double>(within) / eval : 0;
  out.success_auc = auc;
  out.fps = r.seconds > 0 ? r.updates / r.seconds : 0;
  out.lost_frames = lost;
  out.reacquire_s = reacq_mean;
  out.all = all;
  out.up_to_2s = short_ones;
  out.strict = strict;
  out.reentry = reentry;
  out.lost_flag_recall = hidden ? static_cast<double>(hidden_flagged) / hidden : std::nan("");
  out.lost_flag_on_clear = clear ? static_cast<double>(clear_flagged) / clear : std::nan("");
  out.out_of_view_frames = away;
  out.lost_flag_on_target =
      on_target ? static_cast<double>(on_target_flagged) / on_target : std::nan("");
  out.captured_frames = captured;
  out.captures = captures;
  out.lost_flag_out_of_view = away ? static_cast<double>(away_flagged) / away : std::nan("");
  return out;
}

double SortedQuantile(const std::vector<double>& v, double f) {
  return v.empty() ? std::nan("") : v[static_cast<size_t>(f * (v.size() - 1))];
}

}  // namespace camsonar
