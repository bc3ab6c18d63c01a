// A tracking sequence with its truth box on every frame: one of our runs (truth.csv) or an OTB
// sequence (img/0001.jpg..., groundtruth_rect.txt). Frames are read in order.
#pragma once

#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "eval/mot.h"
#include "io/frame_reader.h"
#include "io/run.h"

namespace camsonar {

// How much of the person a frame shows. A person hidden by something in front is occluded; one
// mostly beyond the image's edge (or not projectable) is out of view, which is not an occlusion.
enum class View { kClear, kPartly, kOccluded, kOutOfView };
const char* ViewName(View v);  // clear, partly_hidden, fully_hidden, out_of_view

struct SequenceFrame {
  double t = 0;
  PixelBox truth;  // NaN when not projectable, or absent
  double visible = 1;
  View view = View::kClear;
  // Other annotated people in this frame (MOT ground truth): a box that sits on one of them
  // rather than on the target counts as a capture by a look-alike.
  std::vector<PixelBox> others;
};

// Area shared by two boxes, px^2, and their intersection over union.
double Overlap(const PixelBox& a, const PixelBox& b);
double IoU(const PixelBox& a, const PixelBox& b);

// Clear: more than 90% of the person visible; occluded: less than 5% visible while at least half
// of the truth box lies inside the image; out of view: less than 5% visible otherwise.
View Classify(const PixelBox& b, double visible, int width, int height);

class Sequence {
 public:
  // A directory with groundtruth_rect.txt is read as OTB, any other as one of our runs.
  explicit Sequence(const std::string& dir);
  // One MOTChallenge track (eval/mot.h) in `video`: the frames from its first box to its last.
  // A frame whose box has consider = 0 counts as occluded, one without a box (or with its
  // centre outside the image) as out of view. `everyone` (all tracks of the file, optional)
  // gives each frame the other people's boxes.
  Sequence(const std::string& video, const std::vector<MotBox>& track,
           const std::map<long, std::vector<MotBox>>* everyone = nullptr);
  const std::string& name() const { return name_; }
  const std::vector<SequenceFrame>& frames() const { return frames_; }
  const Run* run() const { return run_.get(); }  // null for OTB
  bool ours() const { return run_ != nullptr; }
  const CameraModel& camera() const { return camera_; }
  // Frame i, of the sequence's size; InputError naming the image otherwise.
  cv::Mat Read(size_t i);

 private:
  void LoadOtb(const std::string& dir);
  std::string name_;
  std::unique_ptr<Run> run_;
  cv::VideoCapture video_;
  long video_offset_ = 0, video_next_ = 0;  // MOT: video frame of frames_[0]; next to decode
  std::unique_ptr<FrameReader> reader_;
  std::vector<SequenceFrame> frames_;
  std::vector<std::string> otb_images_;
  CameraModel camera_;
};

}  // namespace camsonar
