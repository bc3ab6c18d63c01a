// Scoring a tracker's boxes against the truth, as in OTB: precision at 20 px and the success
// curve's area over the frames where the person shows, the lost flag against occluded and clear
// frames, and how fast the person is re-acquired after each full occlusion.
#pragma once

#include <string>
#include <vector>

#include "eval/sequence.h"

namespace camsonar {

// What one tracker reported on each frame from the first scored one (its initial box) on.
struct TrackerTrace {
  std::string name;
  std::vector<PixelBox> boxes;
  std::vector<bool> lost;
  std::vector<double> pce, peak;  // ours only
  double seconds = 0;             // in update calls
  long updates = 0;
  void Add(const PixelBox& box, bool is_lost, double pce_value = 0, double peak_value = 0);
  // An OpenCV tracker's update: a failed one writes no box, so its report is its last box, and
  // the failure is counted as a lost frame.
  void AddUpdate(const PixelBox& box, bool ok);
};

// An absence of the person, as someone watching would count it: a stretch of frames of one kind
// (occluded: a full occlusion; out of view: the person walked out of the image), ended by the
// person showing again, and joined with the next such stretch when the person shows between
// them for less than the 0.5 s a tracker is given to re-acquire and never becomes half visible
// (a glimpse, not an emergence).
struct Absence {
  double start_t = 0;
  size_t end = 0;  // the first frame after it with the person (partly) visible again
  double duration = 0;
  int glimpses = 0;
};
std::vector<Absence> Absences(const std::vector<SequenceFrame>& frames, size_t begin, size_t end,
                              View kind);

struct ReacquireCounts {
  int ended = 0, fast = 0;  // absences ended; re-acquired within 0.5 s
  void Add(double when);
};

struct TrackerScore {
  double precision_20px = 0, success_auc = 0, fps = 0;
  long lost_frames = 0;
  double reacquire_s = 0;  // mean over occlusions re-acquired within 5 s
  ReacquireCounts all, up_to_2s, strict, reentry;
  double lost_flag_recall = 0, lost_flag_on_clear = 0, lost_flag_out_of_view = 0;
  long out_of_view_frames = 0;
  // Clear frames whose box is on the person (IoU >= 0.5) yet flagged lost, over such frames:
  // the lost flag's false alarms, apart from the frames a drifted track rightly flags.
  double lost_flag_on_target = 0;
  // Shown frames whose box overlaps another annotated person (IoU >= 0.5) more than the
  // target, and the number of such runs (look-alike captures); 0 without others' boxes.
  long captured_frames = 0, captures = 0;
  std::vector<Absence> occlusions;
  std::vector<double> reacquire_per_occlusion;  // NaN: not within 5 s
};

// `first`: the index in `frames` of the trace's first (initial) box.
TrackerScore ScoreTracker(const TrackerTrace& trace, const std::vector<SequenceFrame>& frames,
                          size_t first);

// Quantile f of sorted values (NaN when empty).
double SortedQuantile(const std::vector<double>& sorted, double f);

}  // namespace camsonar
