#include "eval/peer_trackers.h"

#include <opencv2/tracking.hpp>
#include <opencv2/tracking/tracking_legacy.hpp>

namespace camsonar {
namespace {

class OpenCvPeer : public PeerTracker {
 public:
  OpenCvPeer(std::string name, cv::Ptr<cv::Tracker> t) : name_(std::move(name)), t_(t) {}
  const std::string& name() const override { return name_; }
  void Init(const cv::Mat& frame, const cv::Rect& box) override { t_->init(frame, box); }
  bool Update(const cv::Mat& frame, PixelBox* box) override {
    cv::Rect r;
    const bool ok = t_->update(frame, r);
    *box = {r.x + r.width / 2.0, r.y + r.height / 2.0, static_cast<double>(r.width),
            static_cast<double>(r.height)};
    return ok;
  }

 private:
  std::string name_;
  cv::Ptr<cv::Tracker> t_;
};

class LegacyPeer : public PeerTracker {
 public:
  LegacyPeer(std::string name, cv::Ptr<cv::legacy::Tracker> t) : name_(std::move(name)), t_(t) {}
  const std::string& name() const override { return name_; }
  void Init(const cv::Mat& frame, const cv::Rect& box) override {
    t_->init(frame, cv::Rect2d(box));
  }
  bool Update(const cv::Mat& frame, PixelBox* box) override {
    cv::Rect2d r;
    const bool ok = t_->update(frame, r);
    *box = {r.x + r.width / 2, r.y + r.height / 2, r.width, r.height};
    return ok;
  }

 private:
  std::string name_;
  cv::Ptr<cv::legacy::Tracker> t_;
};

}  // namespace

std::vector<std::unique_ptr<PeerTracker>> MakeOpenCvPeers() {
  std::vector<std::unique_ptr<PeerTracker>> peers;
  peers.push_back(std::make_unique<OpenCvPeer>("opencv_kcf", cv::TrackerKCF::create()));
  peers.push_back(std::make_unique<OpenCvPeer>("opencv_csrt", cv::TrackerCSRT::create()));
  peers.push_back(std::make_unique<LegacyPeer>("opencv_mosse", cv::legacy::TrackerMOSSE::create()));
  return peers;
}

}  // namespace camsonar
