#include "io/frame_reader.h"

#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "io/input_error.h"

namespace camsonar {

FrameReader::FrameReader(const Run& run) : run_(run) {
  if (run.config.frame_source == FrameSource::kNone)
    throw InputError(run.dir, 0, "the run has no frames");
  if (run.config.frame_source == FrameSource::kVideo) {
    const std::string path = run.dir + "/" + run.config.video_file;
    cap_.open(path, cv::CAP_ANY);
    if (!cap_.isOpened()) throw InputError(path, 0, "cannot open video");
  }
}

cv::Mat FrameReader::Read(size_t i) {
  if (i >= run_.frames.size()) throw std::logic_error("frame index past frames.csv");
  cv::Mat f;
  std::string source;
  if (cap_.isOpened()) {
    if (i < next_) throw std::logic_error("video frames are read forward only");
    source = run_.dir + "/" + run_.config.video_file;
    while (next_ <= i && cap_.read(f)) ++next_;
    if (next_ <= i) f.release();
  } else {
    source = FrameImagePath(run_, run_.frames[i].index);
    f = cv::imread(source, cv::IMREAD_COLOR);
  }
  if (f.empty()) throw InputError(source, 0, "cannot read frame " + std::to_string(i));
  if (f.cols != run_.config.camera.width || f.rows != run_.config.camera.height) {
    throw InputError(source, 0,
                     "frame " + std::to_string(i) + " is " + std::to_string(f.cols) + "x" +
                         std::to_string(f.rows) + ", the camera's " +
                         std::to_string(run_.config.camera.width) + "x" +
                         std::to_string(run_.config.camera.height));
  }
  return f;
}

}  // namespace camsonar
