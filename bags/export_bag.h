// A track's results back into a ROS 1 bag, to be seen in rviz or rqt_plot beside the original
// recording: each estimator's trajectory as geometry_msgs/PointStamped on /camsonar/<name> and
// with its covariance as geometry_msgs/PoseWithCovarianceStamped on
// /camsonar/<name>/with_covariance (orientation unknown: identity with variance 1e9), and the
// vision front end's box per frame (tracker.csv, when the track ran it) as
// sensor_msgs/RegionOfInterest on /camsonar/tracker/box and, with its PCE and lost flag, as
// std_msgs/Float64MultiArray [u, v, w, h, pce, lost] on /camsonar/tracker. Stamps and record
// times are the run's time plus time_zero_s (the bag time import-bag subtracted).
#pragma once

#include <string>
#include <vector>

namespace camsonar {

struct ExportBagOptions {
  std::string track_dir;
  std::string out_file;  // written as it is named: the caller renames it into place
  double time_zero_s = 0;
  std::string frame_id = "base_link";
};

struct ExportBagSummary {
  std::vector<std::string> topics;
  long messages = 0;
};

// The bag signature export_bag writes (for the output guard: a bag we wrote may be replaced).
bool IsCamsonarBag(const std::string& path);

ExportBagSummary ExportTrackAsBag(const ExportBagOptions& options);

}  // namespace camsonar
