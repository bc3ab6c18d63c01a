// OpenCV's trackers as peers of ours in eval-tracker: KCF, CSRT (cv::Tracker) and MOSSE
// (cv::legacy), behind one interface that reports a box per frame and whether update() failed.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "models/box_model.h"

namespace camsonar {

class PeerTracker {
 public:
  virtual ~PeerTracker() = default;
  virtual const std::string& name() const = 0;
  virtual void Init(const cv::Mat& frame, const cv::Rect& box) = 0;
  // The box update() reports; false when it failed (the box is then whatever it wrote).
  virtual bool Update(const cv::Mat& frame, PixelBox* box) = 0;
};

// opencv_kcf, opencv_csrt, opencv_mosse.
std::vector<std::unique_ptr<PeerTracker>> MakeOpenCvPeers();

}  // namespace camsonar
