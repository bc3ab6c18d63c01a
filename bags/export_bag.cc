#include "bags/export_bag.h"

#include <geometry_msgs/PointStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <rosbag/bag.h>
#include <sensor_msgs/RegionOfInterest.h>
#include <std_msgs/Float64MultiArray.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "io/csv.h"
#include "io/input_error.h"
#include "io/output_guard.h"

namespace camsonar {
namespace {
const char* const kEstimators[] = {"ekf", "rts", "batch", "fixed_lag", "fixed_lag_head"};
const std::vector<std::string> kTrackerHeader = {"t",   "u",       "v",  "w",    "h",         "pce",
                                                 "s2d", "sigma2d", "sk", "lost", "redetected"};

ros::Time Stamp(double t, const std::string& path, int line) {
  if (!(t >= 0 && t <= 4e9)) throw InputError(path, line, "time is outside what a ROS time holds");
  return ros::Time(t);
}
// A bag refuses a record time of 0 (a run on its own clock starts there): the earliest it takes.
ros::Time RecordTime(const ros::Time& t) { return std::max(t, ros::TIME_MIN); }
}  // namespace

bool IsCamsonarBag(const std::string& path) {
  return FileStartsWithin(path, "#ROSBAG V2.0", 16) && FileStartsWithin(path, "/camsonar/", 65536);
}

ExportBagSummary ExportTrackAsBag(const ExportBagOptions& o) {
  namespace fs = std::filesystem;
  ExportBagSummary summary;
  bool any = false;
  for (const char* name : kEstimators) any = any || fs::exists(o.track_dir + "/" + name + ".csv");
  if (!any)
    throw InputError(o.track_dir, 0,
                     "holds no trajectory (ekf.csv, rts.csv, batch.csv, fixed_lag.csv, "
                     "fixed_lag_head.csv): is it a camsonar track output?");
  rosbag::Bag bag;
  try {
    bag.open(o.out_file, rosbag::bagmode::Write);
  } catch (const rosbag::BagException& e) {
    throw InputError(o.out_file, 0, std::string("cannot create the bag: ") + e.what());
  }
  for (const char* name : kEstimators) {
    const std::string path = o.track_dir + "/" + name + ".csv";
    if (!fs::exists(path)) continue;
    const std::string topic = std::string("/camsonar/") + name;
    CsvReader csv(path, TrajectoryCsvHeader());
    CsvRow row;
    unsigned seq = 0;
    while (csv.Next(&row)) {
      double v[7];
      for (int i = 0; i < 7; ++i) v[i] = ParseCsvNumber(path, row, i, TrajectoryCsvHeader());
      const ros::Time stamp = Stamp(v[0] + o.time_zero_s, path, row.line);
      geometry_msgs::PointStamped p;
      p.header.seq = seq;
      p.header.stamp = stamp;
      p.header.frame_id = o.frame_id;
      p.point.x = v[1], p.point.y = v[2], p.point.z = v[3];
      geometry_msgs::PoseWithCovarianceStamped c;
      c.header = p.header;
      c.pose.pose.position = p.point;
      c.pose.pose.orientation.w = 1;
      c.pose.covariance.fill(0);
      for (int i = 0; i < 3; ++i) c.pose.covariance[7 * i] = v[4 + i];
      for (int i = 3; i < 6; ++i) c.pose.covariance[7 * i] = 1e9;
      bag.write(topic, RecordTime(stamp), p);
      bag.write(topic + "/with_covariance", RecordTime(stamp), c);
      summary.messages += 2;
      ++seq;
    }
    summary.topics.push_back(topic);
    summary.topics.push_back(topic + "/with_covariance");
  }
  const std::string tracker = o.track_dir + "/tracker.csv";
  if (fs::exists(tracker)) {
    CsvReader csv(tracker, kTrackerHeader);
    CsvRow row;
    unsigned seq = 0;
    while (csv.Next(&row)) {
      const double t = ParseCsvNumber(tracker, row, 0, kTrackerHeader);
      double b[4];
      for (int i = 0; i < 4; ++i) b[i] = ParseCsvNumber(tracker, row, 1 + i, kTrackerHeader, true);
      const double pce = ParseCsvNumber(tracker, row, 5, kTrackerHeader, true);
      const double lost = ParseCsvNumber(tracker, row, 9, kTrackerHeader);
      const ros::Time stamp = Stamp(t + o.time_zero_s, tracker, row.line);
      std_msgs::Float64MultiArray a;
      a.data = {b[0], b[1], b[2], b[3], pce, lost};
      bag.write("/camsonar/tracker", RecordTime(stamp), a);
      sensor_msgs::RegionOfInterest roi;
      auto px = [](double x) {
        return std::isfinite(x) ? static_cast<uint32_t>(std::clamp(std::lround(x), 0L, 100000L))
                                : 0u;
      };
      roi.x_offset = px(b[0] - 0.5 * b[2]);  // tracker.csv gives the box's centre
      roi.y_offset = px(b[1] - 0.5 * b[3]);
      roi.width = px(b[2]);
      roi.height = px(b[3]);
      bag.write("/camsonar/tracker/box", RecordTime(stamp), roi);
      summary.messages += 2;
      ++seq;
    }
    summary.topics.push_back("/camsonar/tracker");
    summary.topics.push_back("/camsonar/tracker/box");
  }
  bag.close();
  return summary;
}

}  // namespace camsonar
