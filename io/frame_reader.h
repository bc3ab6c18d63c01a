// The frames of a run, read in order: from its video or its image sequence (docs/run-format.md).
// Every frame is checked to be an image of the run's camera size.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <string>

#include "io/run.h"

namespace camsonar {

class FrameReader {
 public:
  // InputError when the run has no frames or its video cannot be opened.
  explicit FrameReader(const Run& run);
  // Frame i of run.frames, BGR. Frames are read forward: a video skips to i, and one before the
  // last frame read cannot be read again (std::logic_error). InputError when it cannot be read.
  cv::Mat Read(size_t i);

 private:
  const Run& run_;
  cv::VideoCapture cap_;
  size_t next_ = 0;  // the video's next frame
};

}  // namespace camsonar
