#include "bags/import_bag.h"

#include <geometry_msgs/PointStamped.h>
#include <geometry_msgs/PoseStamped.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Range.h>
#include <std_msgs/Float32MultiArray.h>
#include <std_msgs/Float64MultiArray.h>
#include <tf2_msgs/TFMessage.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>

#include "io/csv.h"
#include "io/input_error.h"
#include "io/input_file.h"
#include "io/mjpeg_avi_writer.h"

namespace camsonar {
namespace {

constexpr int kMaxImageSide = 20000;  // as run.yaml's image_width and image_height

// roscpp sizes a message's arrays by the lengths its bytes claim before it reads them (a corrupt
// 46 kB bag made it zero-fill 3.4 GB: tests/fuzz). Messages are therefore instantiated with
// this allocator, which refuses any one allocation larger than a bound set from the message's
// own serialized size: memory stays in proportion to the input, and a refused allocation is
// std::bad_alloc, reported as a corrupt message.
thread_local std::size_t g_allocation_limit = static_cast<std::size_t>(-1);
template <class T>
struct BoundedAllocator {
  using value_type = T;
  template <class U>
  struct rebind {
    using other = BoundedAllocator<U>;
  };
  BoundedAllocator() = default;
  template <class U>
  BoundedAllocator(const BoundedAllocator<U>&) {}
  T* allocate(std::size_t n) {
    if (n > g_allocation_limit / sizeof(T)) throw std::bad_alloc();
    return std::allocator<T>().allocate(n);
  }
  void deallocate(T* p, std::size_t n) { std::allocator<T>().deallocate(p, n); }
  template <class U>
  bool operator==(const BoundedAllocator<U>&) const {
    return true;
  }
  template <class U>
  bool operator!=(const BoundedAllocator<U>&) const {
    return false;
  }
};
template <>
struct BoundedAllocator<void> {
  using value_type = void;
  template <class U>
  struct rebind {
    using other = BoundedAllocator<U>;
  };
};
using Bounded = BoundedAllocator<void>;

// The message as type Msg<Bounded>, or null when it is another type; its allocations bounded
// by 8 times its serialized size (a float64 array's elements take 8 bytes in memory and in the
// bag; nested messages take more in memory) plus 64 kB.
template <template <class> class Msg>
boost::shared_ptr<Msg<Bounded>> Instantiate(const rosbag::MessageInstance& m) {
  struct Limit {
    explicit Limit(std::size_t n) { g_allocation_limit = n; }
    ~Limit() { g_allocation_limit = static_cast<std::size_t>(-1); }
  } limit(8 * static_cast<std::size_t>(m.size()) + 65536);
  return m.instantiate<Msg<Bounded>>();
}

template <class Text>
std::string Str(const Text& t) {
  return std::string(t.begin(), t.end());
}

struct OpenBag {
  std::string path;
  std::unique_ptr<rosbag::Bag> bag;
  double begin = 0, end = 0;
};

// rosbag allocates what a record's length fields claim before it reads the record (a corrupt
// 4-byte length made it ask for 2.3 GB: tests/fuzz). So before rosbag sees a file, every
// record's header and data lengths are checked against the bytes left in the file, and a
// chunk's uncompressed size against its own data (uncompressed) or 1 GiB (compressed), the
// records inside an uncompressed chunk likewise, and the name=value fields of every record
// header and connection record against their record (roscpp's header parser reads past its
// buffer otherwise: tests/fuzz). Only the framing of the format (v2.0) is walked, nothing is
// interpreted: rosbag parses the bag. The records inside compressed chunks (bz2, lz4) are
// rosbag's alone to check.
// An unsigned little-endian integer of `bytes` bytes (the bag format's lengths and offsets).
std::uint64_t LittleEndian(const char* p, size_t bytes) {
  std::uint64_t x = 0;
  for (size_t i = bytes; i-- > 0;) x = x << 8 | static_cast<unsigned char>(p[i]);
  return x;
}

void CheckBagRecordSizes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "cannot open the bag");
  const std::uint64_t size = std::filesystem::file_size(path);
  char magic[13];
  if (!in.read(magic, 13) || std::string(magic, 13) != "#ROSBAG V2.0\n")
    throw InputError(path, 0, "not a readable ROS 1 bag: no '#ROSBAG V2.0' at its start");
  auto u32 = [&](std::uint64_t at) {
    char b[4];
    in.seekg(static_cast<std::streamoff>(at));
    if (!in.read(b, 4)) throw InputError(path, 0, "truncated bag");
    return LittleEndian(b, 4);
  };
  auto fail = [&](std::uint64_t at, const std::string& what) {
    return InputError(path, 0,
                      "not a readable ROS 1 bag (truncated or corrupt): the record at byte " +
                          std::to_string(at) + " " + what);
  };
  // The fields of a record header: name=value, each after its 4-byte length.
  auto fields = [&](std::uint64_t at, std::uint64_t len) {
    std::map<std::string, std::string> f;
    std::string h(len, '\0');
    in.seekg(static_cast<std::streamoff>(at));
    if (!in.read(h.data(), static_cast<std::streamsize>(len))) throw fail(at, "is cut short");
    std::uint64_t p = 0;
    for (; p + 4 <= len;) {
      const std::uint64_t n = LittleEndian(h.data() + p, 4);
      if (n > len - p - 4) throw fail(at, "has a header field longer than its header");
      const std::string field = h.substr(p + 4, n);
      const size_t eq = field.find('=');
      if (eq != std::string::npos) f[field.substr(0, eq)] = field.substr(eq + 1);
      p += 4 + n;
    }
    // The fields must tile the header: roscpp reads a 4-byte length wherever one is left.
    if (p != len) throw fail(at, "has a header ending inside a field's length");
    return f;
  };
  // Walks records in [begin, end); for each chunk, its inner records when uncompressed.
  auto field = [&](const std::map<std::string, std::string>& f, const char* name, size_t bytes,
                   std::uint64_t at) {
    const auto it = f.find(name);
    if (it == f.end() || it->second.size() != bytes)
      throw fail(at, std::string("has no ") + std::to_string(bytes) + "-byte '" + name + "' field");
    return LittleEndian(it->second.data(), bytes);
  };
  // Where records start: rosbag follows the offsets of the bag header (index_pos), the chunk
  // infos (chunk_pos) and the index records (a message's offset in its chunk), and parses a
  // header wherever they point.
  std::set<std::uint64_t> top_starts;
  struct Chunk {
    bool compressed = false;
    std::set<std::uint64_t> inner;  // record starts, relative to the chunk's data
  };
  std::map<std::uint64_t, Chunk> chunks;
  Chunk* last_chunk = nullptr;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> chunk_refs;  // (record, chunk_pos)
  std::uint64_t index_pos = 0, header_at = 0;
  std::function<void(std::uint64_t, std::uint64_t, Chunk*)> walk =
      [&](std::uint64_t begin, std::uint64_t end, Chunk* in_chunk) {
        for (std::uint64_t at = begin; at < end;) {
          if (end - at < 8) throw fail(at, "is cut short");
          const std::uint64_t header = u32(at);
          if (header > end - at - 8) throw fail(at, "claims a header beyond the end");
          const std::uint64_t data_at = at + 4 + header;
          const std::uint64_t data = u32(data_at);
          if (data > end - data_at - 4) throw fail(at, "claims data beyond the end");
          // Every record's header is name=value fields, and a connection record's data too
          // (ros::Header::parse reads past its buffer on a field longer than what is left).
          const auto f = fields(at + 4, header);
          const auto op_it = f.find("op");
          const int op = op_it != f.end() && op_it->second.size() == 1
                             ? static_cast<unsigned char>(op_it->second[0])
                             : -1;
          if (op == 0x07) fields(data_at + 4, data);
          if (in_chunk) {
            in_chunk->inner.insert(at - begin);
          } else {
            top_starts.insert(at);
            if (op == 0x03) {  // the bag header
              index_pos = field(f, "index_pos", 8, at);
              header_at = at;
            } else if (op == 0x05) {  // a chunk
              const auto c = f.find("compression");
              if (c == f.end()) throw fail(at, "is a chunk without its compression");
              const std::uint64_t unpacked = field(f, "size", 4, at);
              Chunk& chunk = chunks[at];
              last_chunk = &chunk;
              chunk.compressed = c->second != "none";
              if (!chunk.compressed) {
                if (unpacked != data) throw fail(at, "is a chunk whose size is not its data's");
                walk(data_at + 4, data_at + 4 + data, &chunk);
              } else if (unpacked > (std::uint64_t{1} << 30)) {
                throw fail(at, "is a chunk claiming over 1 GiB uncompressed");
              }
            } else if (op == 0x04) {  // the index of the chunk before it
              const std::uint64_t count = field(f, "count", 4, at);
              if (!last_chunk) throw fail(at, "is an index before any chunk");
              if (count * 12 != data) throw fail(at, "is an index whose count is not its data's");
              if (!last_chunk->compressed) {
                std::string entries(data, '\0');
                in.seekg(static_cast<std::streamoff>(data_at + 4));
                if (!in.read(entries.data(), static_cast<std::streamsize>(data)))
                  throw fail(at, "is cut short");
                for (std::uint64_t e = 0; e < count; ++e)
                  if (!last_chunk->inner.count(LittleEndian(entries.data() + 12 * e + 8, 4)))
                    throw fail(at, "is an index pointing between its chunk's records");
              }
            } else if (op == 0x06) {  // a chunk info
              chunk_refs.emplace_back(at, field(f, "chunk_pos", 8, at));
            }
          }
          at = data_at + 4 + data;
        }
      };
  walk(13, size, nullptr);
  if (index_pos != 0 && !top_starts.count(index_pos))
    throw fail(header_at, "is a bag header whose index_pos is not a record");
  for (const auto& [at, pos] : chunk_refs)
    if (!chunks.count(pos)) throw fail(at, "is a chunk info whose chunk_pos is not a chunk");
}

// Opens every bag (InputError naming it when rosbag cannot), sorted by their first message.
std::vector<OpenBag> OpenBags(const std::vector<std::string>& paths) {
  if (paths.empty()) throw std::invalid_argument("give at least one --bag");
  std::vector<OpenBag> out;
  for (const std::string& p : paths) {
    RequireRegularFile(p, "bag file", std::uintmax_t{1} << 40);
    CheckBagRecordSizes(p);
    OpenBag b;
    b.path = p;
    try {
      b.bag = std::make_unique<rosbag::Bag>(p, rosbag::bagmode::Read);
      rosbag::View all(*b.bag);
      if (all.size() == 0) throw InputError(p, 0, "holds no messages");
      b.begin = all.getBeginTime().toSec();
      b.end = all.getEndTime().toSec();
    } catch (const rosbag::BagException& e) {
      throw InputError(p, 0, std::string("not a readable ROS 1 bag: ") + e.what());
    }
    out.push_back(std::move(b));
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const OpenBag& a, const OpenBag& b) { return a.begin < b.begin; });
  return out;
}

// A rigid transform, child frame into parent: p_parent = R p_child + t.
struct Rigid {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Rigid operator*(const Rigid& o) const { return {R * o.R, R * o.t + t}; }
  Rigid Inverse() const { return {R.transpose(), -R.transpose() * t}; }
};

// The newest transform of each tf edge (child -> parent), static or not, and lookups between
// any two frames of the tree through their common ancestor.
class TfTree {
 public:
  // False (and nothing kept) for a transform that is not a finite rotation and translation.
  bool Set(const std::string& parent, const std::string& child, const Rigid& T) {
    if (parent.empty() || child.empty() || parent == child) return false;
    if (!T.R.allFinite() || !T.t.allFinite()) return false;
    edges_[child] = {parent, T};
    return true;
  }
  bool Lookup(const std::string& target, const std::string& source, Rigid* out) const {
    // T_root_target and T_root_source by walking up from each; at most 1000 hops (a loop).
    auto up = [&](const std::string& f, std::map<std::string, Rigid>* chain) {
      Rigid T;  // frame f in the current ancestor
      std::string at = f;
      (*chain)[at] = T;
      for (int hop = 0; hop < 1000; ++hop) {
        auto it = edges_.find(at);
        if (it == edges_.end()) return;
        T = it->second.second * T;
        at = it->second.first;
        if (chain->count(at)) return;  // a loop in a corrupt tree
        (*chain)[at] = T;
      }
    };
    std::map<std::string, Rigid> from_target, from_source;
    up(target, &from_target);
    up(source, &from_source);
    // The common ancestor nearest the source.
    std::string at = source;
    for (int hop = 0; hop < 1000; ++hop) {
      auto t = from_target.find(at);
      if (t != from_target.end()) {
        // source in `at`, then `at` in target.
        *out = t->second.Inverse() * from_source.at(at);
        return true;
      }
      auto it = edges_.find(at);
      if (it == edges_.end()) return false;
      at = it->second.first;
    }
    return false;
  }

 private:
  std::map<std::string, std::pair<std::string, Rigid>> edges_;
};

template <class TransformMsg>
Rigid FromTransform(const TransformMsg& tr) {
  Rigid T;
  const Eigen::Quaterniond q(tr.rotation.w, tr.rotation.x, tr.rotation.y, tr.rotation.z);
  const double n = q.norm();
  if (!(n > 0.5 && n < 1.5)) {  // not a unit quaternion: refused by TfTree::Set
    T.R = Eigen::Matrix3d::Constant(std::nan(""));
    return T;
  }
  T.R = q.normalized().toRotationMatrix();
  T.t = Eigen::Vector3d(tr.translation.x, tr.translation.y, tr.translation.z);
  return T;
}

// The image of a sensor_msgs/Image as 8-bit BGR. Throws std::invalid_argument saying why not.
template <class ImageMsg>
cv::Mat ToBgr(const ImageMsg& im) {
  // encoding -> channels, and the conversion to BGR (-1: none). OpenCV names a Bayer pattern
  // by its second row, as cv_bridge maps them.
  static const std::map<std::string, std::pair<int, int>> kEncodings = {
      {"bgr8", {3, -1}},
      {"rgb8", {3, cv::COLOR_RGB2BGR}},
      {"bgra8", {4, cv::COLOR_BGRA2BGR}},
      {"rgba8", {4, cv::COLOR_RGBA2BGR}},
      {"mono8", {1, cv::COLOR_GRAY2BGR}},
      {"8UC1", {1, cv::COLOR_GRAY2BGR}},
      {"bayer_rggb8", {1, cv::COLOR_BayerBG2BGR}},
      {"bayer_bggr8", {1, cv::COLOR_BayerRG2BGR}},
      {"bayer_gbrg8", {1, cv::COLOR_BayerGR2BGR}},
      {"bayer_grbg8", {1, cv::COLOR_BayerGB2BGR}}};
  const std::string enc = Str(im.encoding);
  const auto it = kEncodings.find(enc);
  if (it == kEncodings.end()) {
    throw std::invalid_argument("image encoding " + Excerpt(enc) +
                                " is not one camsonar reads (rgb8, bgr8, rgba8, bgra8, mono8, "
                                "bayer_rggb8/bggr8/gbrg8/grbg8; or publish CompressedImage)");
  }
  const auto [channels, code] = it->second;
  if (im.width < 16 || im.height < 16 || im.width > kMaxImageSide || im.height > kMaxImageSide)
    throw std::invalid_argument("image of " + std::to_string(im.width) + "x" +
                                std::to_string(im.height) + " px (16 to 20000 per side)");
  const size_t row = static_cast<size_t>(im.width) * channels;
  if (im.step < row || im.data.size() < static_cast<size_t>(im.step) * im.height)
    throw std::invalid_argument("image data shorter than its step x height");
  const cv::Mat view(static_cast<int>(im.height), static_cast<int>(im.width), CV_8UC(channels),
                     const_cast<uint8_t*>(im.data.data()), im.step);
  cv::Mat bgr;
  if (code < 0) {
    bgr = view.clone();
  } else {
    cv::cvtColor(view, bgr, code);
  }
  return bgr;
}

template <class CompressedMsg>
cv::Mat DecodeCompressed(const CompressedMsg& im) {
  std::string format = Str(im.format);
  std::transform(format.begin(), format.end(), format.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (format.find("jpeg") == std::string::npos && format.find("jpg") == std::string::npos &&
      format.find("png") == std::string::npos)
    throw std::invalid_argument("compressed format " + Excerpt(Str(im.format)) +
                                " is not jpeg or png");
  if (im.data.empty()) throw std::invalid_argument("compressed image is empty");
  const cv::Mat bytes(1, static_cast<int>(std::min<size_t>(im.data.size(), INT32_MAX)), CV_8U,
                      const_cast<uint8_t*>(im.data.data()));
  cv::Mat bgr = cv::imdecode(bytes, cv::IMREAD_COLOR);
  if (bgr.empty()) throw std::invalid_argument("compressed image cannot be decoded");
  if (bgr.cols < 16 || bgr.rows < 16 || bgr.cols > kMaxImageSide || bgr.rows > kMaxImageSide)
    throw std::invalid_argument("image of " + std::to_string(bgr.cols) + "x" +
                                std::to_string(bgr.rows) + " px (16 to 20000 per side)");
  return bgr;
}

// What each configured topic must be.
enum class Role { kImage, kCompressedImage, kCameraInfo, kTf, kSonarArray, kSonarRange, kTruth };

struct TopicUse {
  Role role;
  int receiver = -1;  // kSonarRange
  long messages = 0;  // so far, for messages naming "message N"
};

bool IsType(const std::string& type, std::initializer_list<const char*> types) {
  for (const char* t : types)
    if (type == t) return true;
  return false;
}

// Four Range messages into one reading: a reading opens with the first range after the last
// one closed, takes the other receivers' ranges stamped within the window of its first, and
// closes on a range outside the window or a receiver heard twice (docs/rosbag.md).
class RangePairer {
 public:
  explicit RangePairer(double window) : window_(window) {}
  // The reading this one closed, if any.
  bool Add(int receiver, double t, double tof, SonarReading* closed) {
    bool out = false;
    if (open_ && (t - first_t_ > window_ || t < first_t_ || seen_[receiver])) {
      *closed = pending_;
      out = true;
      open_ = false;
    }
    if (!open_) {
      pending_ = SonarReading();
      pending_.t = t;
      pending_.tof_s.fill(std::nan(""));
      seen_.fill(false);
      first_t_ = t;
      open_ = true;
    }
    pending_.tof_s[receiver] = tof;
    seen_[receiver] = true;
    return out;
  }
  bool Flush(SonarReading* closed) {
    if (!open_) return false;
    *closed = pending_;
    open_ = false;
    return true;
  }

 private:
  double window_;
  bool open_ = false;
  double first_t_ = 0;
  SonarReading pending_;
  std::array<bool, kNumReceivers> seen_{};
};

// Everything written while the bags are read: frames one at a time, rows as they come.
class RunWriter {
 public:
  RunWriter(const std::string& dir, BagTopics::FrameFormat frames)
      : dir_(dir),
        format_(frames),
        frames_csv_(dir + "/frames.csv", {"index", "t"}),
        sonar_csv_(dir + "/sonar.csv", {"t", "tof_1", "tof_2", "tof_3", "tof_4"}) {
    if (format_ != BagTopics::FrameFormat::kVideo)
      std::filesystem::create_directories(dir + "/frames");
  }
  // Throws std::invalid_argument for a frame whose size differs from the first.
  void Frame(double t, const cv::Mat& bgr) {
    if (frames_ == 0) {
      size_ = bgr.size();
      if (format_ == BagTopics::FrameFormat::kVideo)
        video_.emplace(dir_ + "/frames.avi", 30, size_, 90);
    } else if (bgr.size() != size_) {
      throw std::invalid_argument("frame of " + std::to_string(bgr.cols) + "x" +
                                  std::to_string(bgr.rows) + " px after frames of " +
                                  std::to_string(size_.width) + "x" + std::to_string(size_.height));
    }
    if (video_) {
      video_->Write(bgr);
    } else {
      const bool png = format_ == BagTopics::FrameFormat::kPng;
      char name[32];
      std::snprintf(name, sizeof name, png ? "/frames/%06ld.png" : "/frames/%06ld.jpg", frames_);
      const std::string path = dir_ + name;
      const std::vector<int> params = png ? std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, 1}
                                          : std::vector<int>{cv::IMWRITE_JPEG_QUALITY, 95};
      if (!cv::imwrite(path, bgr, params)) throw InputError(path, 0, "cannot write the frame");
    }
    frames_csv_.Field(frames_).Field(t, 6);
    frames_csv_.EndRow();
    ++frames_;
  }
  void Sonar(const SonarReading& r) {
    sonar_csv_.Field(r.t, 6);
    for (double tof : r.tof_s) sonar_csv_.Field(tof, 9);
    sonar_csv_.EndRow();
  }
  void Close() {
    if (video_) video_->Close();
    frames_csv_.Close();
    sonar_csv_.Close();
  }
  long frames() const { return frames_; }
  cv::Size size() const { return size_; }

 private:
  std::string dir_;
  BagTopics::FrameFormat format_;
  CsvWriter frames_csv_, sonar_csv_;
  std::optional<MjpegAviWriter> video_;
  cv::Size size_;
  long frames_ = 0;
};

std::string Where(const std::string& topic, long index) {
  return "topic '" + topic + "', message " + std::to_string(index);
}

}  // namespace

ImportBagSummary ImportBags(const ImportBagOptions& o) {
  const BagTopics& tp = o.topics;
  std::vector<OpenBag> bags = OpenBags(o.bags);
  RunConfig config;
  if (!tp.run_yaml.empty()) config = ReadRunConfig(tp.run_yaml);
  if (tp.camera_frame.empty() && tp.run_yaml.empty())
    throw InputError(o.topics_path, 0,
                     "no camera pose: name frames.camera (tf) or a run_yaml with the extrinsics");
  if (tp.camera_info_topic.empty() && tp.run_yaml.empty())
    throw InputError(o.topics_path, 0,
                     "no camera intrinsics: name camera_info or a run_yaml with the intrinsics");

  // The configured topics, each checked against the type every bag records it with.
  std::map<std::string, TopicUse> uses;
  std::map<std::string, std::string> seen_type;  // topic -> type in the bags
  for (OpenBag& b : bags) {
    rosbag::View all(*b.bag);
    for (const rosbag::ConnectionInfo* c : all.getConnections())
      seen_type.emplace(c->topic, c->datatype);
  }
  auto bag_names = [&]() {
    std::string s;
    for (const OpenBag& b : bags) s += (s.empty() ? "" : ", ") + b.path;
    return s;
  };
  auto need = [&](const std::string& topic, std::initializer_list<const char*> types,
                  const std::string& what) -> std::string {
    auto it = seen_type.find(topic);
    if (it == seen_type.end())
      throw InputError(bags.front().path, 0,
                       "topic '" + topic + "' (" + what + ") is not in " + bag_names() +
                           " (camsonar import-bag --list shows what is)");
    if (!IsType(it->second, types)) {
      std::string list;
      for (const char* t : types) list += (list.empty() ? "" : " or ") + std::string(t);
      throw InputError(bags.front().path, 0,
                       "topic '" + topic + "' is " + it->second + ", " + what + " must be " + list);
    }
    return it->second;
  };
  auto assign = [&](const std::string& topic, Role role, int receiver = -1) {
    if (uses.count(topic))
      throw InputError(o.topics_path, 0, "topic '" + topic + "' is named for two roles");
    uses[topic] = {role, receiver};
  };
  {
    const std::string type =
        need(tp.image_topic, {"sensor_msgs/Image", "sensor_msgs/CompressedImage"}, "image");
    assign(tp.image_topic, type == "sensor_msgs/Image" ? Role::kImage : Role::kCompressedImage);
  }
  if (!tp.camera_info_topic.empty()) {
    need(tp.camera_info_topic, {"sensor_msgs/CameraInfo"}, "camera_info");
    assign(tp.camera_info_topic, Role::kCameraInfo);
  }
  if (!tp.camera_frame.empty() || !tp.truth_frame.empty()) {
    bool any = false;
    for (const char* t : {"/tf", "/tf_static"}) {
      if (seen_type.count(t)) {
        need(t, {"tf2_msgs/TFMessage"}, "tf");
        assign(t, Role::kTf);
        any = true;
      }
    }
    if (!any)
      throw InputError(
          bags.front().path, 0,
          "neither /tf nor /tf_static is in " + bag_names() + ", and topics.yaml names tf frames");
  }
  if (!tp.sonar_topic.empty()) {
    need(tp.sonar_topic, {"std_msgs/Float64MultiArray", "std_msgs/Float32MultiArray"}, "sonar");
    assign(tp.sonar_topic, Role::kSonarArray);
  }
  for (size_t i = 0; i < tp.sonar_range_topics.size(); ++i) {
    need(tp.sonar_range_topics[i], {"sensor_msgs/Range"}, "sonar range");
    assign(tp.sonar_range_topics[i], Role::kSonarRange, static_cast<int>(i));
  }
  if (!tp.truth_topic.empty()) {
    need(tp.truth_topic, {"geometry_msgs/PointStamped", "geometry_msgs/PoseStamped"}, "truth");
    assign(tp.truth_topic, Role::kTruth);
  }

  const double begin = bags.front().begin;
  double end = begin;
  for (const OpenBag& b : bags) end = std::max(end, b.end);
  const double from = begin + std::max(0.0, o.start_s);
  const double until = std::min(end, begin + o.end_s);
  ImportBagSummary summary;
  summary.time_zero_s = std::isnan(tp.time_zero_s) ? std::floor(from) : tp.time_zero_s;
  const double t0 = summary.time_zero_s;

  RunWriter writer(o.out_dir, tp.write_frames_as);
  CsvWriter truth_csv(o.out_dir + "/truth.csv",
                      {"t", "x", "y", "z", "u", "v", "w", "h", "visible"});
  const bool have_truth = !tp.truth_topic.empty() || !tp.truth_frame.empty();
  TfTree tf;
  bool have_intrinsics = false;
  RangePairer pairer(tp.pair_window_s);
  double last_frame_t = -1e300, last_sonar_t = -1e300, last_truth_t = -1e300;
  Eigen::Vector3d first_truth = Eigen::Vector3d::Constant(std::nan(""));
  long dropped_ranges = 0, camera_info_changes = 0;
  auto run_time = [&](double stamp, const std::string& where, const std::string& bag) {
    const double t = stamp - t0;
    if (!(t >= 0) || t > kMaxTimeS)
      throw InputError(bag, 0,
                       where + ": stamp " + std::to_string(stamp) + " is before time zero " +
                           std::to_string(t0) + " (set time_zero_s in topics.yaml)");
    return t;
  };
  auto sonar_out = [&](const SonarReading& r, const std::string& where, const std::string& bag) {
    if (!(r.t > last_sonar_t))
      throw InputError(bag, 0, where + ": sonar stamps go backwards or repeat");
    last_sonar_t = r.t;
    writer.Sonar(r);
    ++summary.sonar_readings;
  };
  auto truth_out = [&](double t, const Eigen::Vector3d& p, const std::string& where,
                       const std::string& bag) {
    if (!p.allFinite() || p.cwiseAbs().maxCoeff() > kMaxPositionM)
      throw InputError(bag, 0, where + ": truth position is not finite or beyond 1000 m");
    if (!(t > last_truth_t))
      throw InputError(bag, 0, where + ": truth stamps go backwards or repeat");
    last_truth_t = t;
    if (!first_truth.allFinite()) first_truth = p;
    truth_csv.Field(t, 6).Field(p.x(), 6).Field(p.y(), 6).Field(p.z(), 6);
    for (int i = 0; i < 5; ++i) truth_csv.Field(std::nan(""), 3);
    truth_csv.EndRow();
    ++summary.truth_samples;
  };

  std::vector<std::string> topics;
  for (const auto& [t, u] : uses) topics.push_back(t);
  for (OpenBag& b : bags) {
    rosbag::View view(*b.bag, rosbag::TopicQuery(topics), ros::Time(from), ros::Time(until));
    try {
      for (const rosbag::MessageInstance& m : view) {
        TopicUse& use = uses.at(m.getTopic());
        const std::string where = Where(m.getTopic(), ++use.messages);
        const double receive = m.getTime().toSec();
        if (o.progress && use.role == Role::kImage)
          o.progress((receive - from) / std::max(1e-9, until - from));
        try {
          switch (use.role) {
            case Role::kImage:
            case Role::kCompressedImage: {
              double stamp = receive;
              cv::Mat bgr;
              if (use.role == Role::kImage) {
                const auto im = Instantiate<sensor_msgs::Image_>(m);
                if (!im) throw std::invalid_argument("not a sensor_msgs/Image");
                if (!tp.image_receive_time) stamp = im->header.stamp.toSec();
                bgr = ToBgr(*im);
              } else {
                const auto im = Instantiate<sensor_msgs::CompressedImage_>(m);
                if (!im) throw std::invalid_argument("not a sensor_msgs/CompressedImage");
                if (!tp.image_receive_time) stamp = im->header.stamp.toSec();
                bgr = DecodeCompressed(*im);
              }
              const double t = run_time(stamp, where, b.path);
              if (!(t > last_frame_t))
                throw std::invalid_argument("frame stamps go backwards or repeat");
              last_frame_t = t;
              writer.Frame(t, bgr);
              break;
            }
            case Role::kCameraInfo: {
              const auto ci = Instantiate<sensor_msgs::CameraInfo_>(m);
              if (!ci) throw std::invalid_argument("not a sensor_msgs/CameraInfo");
              CameraModel k = config.camera;
              k.width = static_cast<int>(ci->width);
              k.height = static_cast<int>(ci->height);
              k.fx = ci->K[0], k.fy = ci->K[4], k.cx = ci->K[2], k.cy = ci->K[5];
              if (!(k.width >= 16 && k.width <= kMaxImageSide && k.height >= 16 &&
                    k.height <= kMaxImageSide && k.fx >= 1 && k.fx <= 1e5 && k.fy >= 1 &&
                    k.fy <= 1e5 && k.cx >= 0 && k.cx <= k.width && k.cy >= 0 && k.cy <= k.height))
                throw std::invalid_argument("CameraInfo size or K out of range");
              k.distortion.fill(0);
              if (!ci->D.empty()) {
                if (Str(ci->distortion_model) != "plumb_bob" || ci->D.size() != 5)
                  throw std::invalid_argument(
                      "distortion model " + Excerpt(Str(ci->distortion_model)) + " with " +
                      std::to_string(ci->D.size()) + " coefficients: only plumb_bob (5) is read");
                for (int i = 0; i < 5; ++i) {
                  if (!std::isfinite(ci->D[i]) || std::abs(ci->D[i]) > 100)
                    throw std::invalid_argument("distortion coefficient not in [-100, 100]");
                  k.distortion[i] = ci->D[i];
                }
              }
              if (have_intrinsics && (k.fx != config.camera.fx || k.fy != config.camera.fy ||
                                      k.cx != config.camera.cx || k.cy != config.camera.cy ||
                                      k.distortion != config.camera.distortion))
                ++camera_info_changes;
              if (!have_intrinsics) config.camera = k;
              have_intrinsics = true;
              break;
            }
            case Role::kTf: {
              const auto tfm = Instantiate<tf2_msgs::TFMessage_>(m);
              if (!tfm) throw std::invalid_argument("not a tf2_msgs/TFMessage");
              for (const auto& ts : tfm->transforms) {
                std::string parent = Str(ts.header.frame_id), child = Str(ts.child_frame_id);
                if (!parent.empty() && parent[0] == '/') parent.erase(0, 1);
                if (!child.empty() && child[0] == '/') child.erase(0, 1);
                if (!tf.Set(parent, child, FromTransform(ts.transform)))
                  throw std::invalid_argument("transform " + Excerpt(parent) + " -> " +
                                              Excerpt(child) + " is not a rigid transform");
                if (!tp.truth_frame.empty() && child == tp.truth_frame) {
                  Rigid T;
                  if (tf.Lookup(tp.robot_frame, tp.truth_frame, &T))
                    truth_out(run_time(ts.header.stamp.toSec(), where, b.path), T.t, where, b.path);
                }
              }
              break;
            }
            case Role::kSonarArray: {
              std::vector<double> data;
              if (const auto a = Instantiate<std_msgs::Float64MultiArray_>(m)) {
                data.assign(a->data.begin(), a->data.end());
              } else if (const auto f = Instantiate<std_msgs::Float32MultiArray_>(m)) {
                data.assign(f->data.begin(), f->data.end());
              } else {
                throw std::invalid_argument("not a Float64MultiArray or Float32MultiArray");
              }
              if (data.size() != static_cast<size_t>(kNumReceivers))
                throw std::invalid_argument("sonar array of " + std::to_string(data.size()) +
                                            " values, expected 4 times of flight");
              SonarReading r;
              r.t = run_time(receive, where, b.path);
              for (int i = 0; i < kNumReceivers; ++i) {
                if (!std::isnan(data[i]) && !(data[i] > 0 && data[i] <= kMaxTofS))
                  throw std::invalid_argument("time of flight " + std::to_string(data[i]) +
                                              " s is not in (0, 0.1] or NaN");
                r.tof_s[i] = data[i];
              }
              sonar_out(r, where, b.path);
              break;
            }
            case Role::kSonarRange: {
              const auto range = Instantiate<sensor_msgs::Range_>(m);
              if (!range) throw std::invalid_argument("not a sensor_msgs/Range");
              const double t = run_time(range->header.stamp.toSec(), where, b.path);
              double tof = std::nan("");
              const double r = range->range;
              if (std::isfinite(r) && r >= range->min_range && r <= range->max_range && r > 0) {
                tof = r / config.sonar.speed_of_sound_mps;
                if (tof > kMaxTofS) tof = std::nan("");
              } else {
                ++dropped_ranges;
              }
              SonarReading closed;
              if (pairer.Add(use.receiver, t, tof, &closed)) sonar_out(closed, where, b.path);
              break;
            }
            case Role::kTruth: {
              Eigen::Vector3d p;
              double stamp;
              if (const auto ps = Instantiate<geometry_msgs::PointStamped_>(m)) {
                p << ps->point.x, ps->point.y, ps->point.z;
                stamp = ps->header.stamp.toSec();
              } else if (const auto pose = Instantiate<geometry_msgs::PoseStamped_>(m)) {
                p << pose->pose.position.x, pose->pose.position.y, pose->pose.position.z;
                stamp = pose->header.stamp.toSec();
              } else {
                throw std::invalid_argument("not a PointStamped or PoseStamped");
              }
              truth_out(run_time(stamp, where, b.path), p, where, b.path);
              break;
            }
          }
        } catch (const std::invalid_argument& e) {
          throw InputError(b.path, 0, where + ": " + e.what());
        } catch (const std::bad_alloc&) {
          // roscpp sizes a message's arrays by the lengths the bytes claim before it reads
          // them (a corrupt one asked for 3.4 GB: tests/fuzz); where that cannot be had, the
          // message is corrupt input like any other.
          throw InputError(b.path, 0, where + ": the message claims more memory than there is");
        } catch (const std::length_error&) {
          throw InputError(b.path, 0, where + ": the message claims an impossible length");
        }
      }
    } catch (const rosbag::BagException& e) {
      throw InputError(b.path, 0,
                       std::string("cannot read on (corrupt or truncated?): ") + e.what());
    } catch (const ros::Exception& e) {
      throw InputError(b.path, 0, std::string("cannot decode a message: ") + e.what());
    }
  }
  {
    SonarReading closed;
    if (pairer.Flush(&closed)) sonar_out(closed, "the last sonar range", bags.back().path);
  }
  writer.Close();
  truth_csv.Close();
  if (!have_truth) std::filesystem::remove(o.out_dir + "/truth.csv");
  if (writer.frames() == 0)
    throw InputError(bags.front().path, 0,
                     "no frames on topic '" + tp.image_topic + "' in the imported span");
  if (!tp.camera_info_topic.empty() && !have_intrinsics)
    throw InputError(bags.front().path, 0,
                     "no CameraInfo on topic '" + tp.camera_info_topic + "' in " + bag_names());
  if (config.camera.width != writer.size().width || config.camera.height != writer.size().height)
    throw InputError(bags.front().path, 0,
                     "frames are " + std::to_string(writer.size().width) + "x" +
                         std::to_string(writer.size().height) +
                         " px, the camera's intrinsics say " + std::to_string(config.camera.width) +
                         "x" + std::to_string(config.camera.height));
  if (!tp.camera_frame.empty()) {
    Rigid T;  // the camera frame in the robot frame
    if (!tf.Lookup(tp.robot_frame, tp.camera_frame, &T))
      throw InputError(bags.front().path, 0,
                       "no tf path between frames '" + tp.robot_frame + "' and '" +
                           tp.camera_frame + "' in " + bag_names());
    const Rigid cam_robot = T.Inverse();  // p_cam = R p_robot + t
    config.camera.R_cam_robot = cam_robot.R;
    config.camera.t_cam_robot = cam_robot.t;
  }
  if (have_truth && summary.truth_samples == 0)
    throw InputError(bags.front().path, 0,
                     "no truth: " +
                         (tp.truth_topic.empty() ? "tf frame '" + tp.truth_frame + "'"
                                                 : "topic '" + tp.truth_topic + "'") +
                         " gives no sample in the imported span");
  if (first_truth.allFinite() && !tp.initial_position_from_run_yaml)
    config.initial_position = first_truth;
  summary.frames = writer.frames();
  summary.duration_s = std::max(last_frame_t, 0.0);
  if (summary.duration_s > 0) {
    config.camera_rate_hz = std::clamp((summary.frames - 1) / summary.duration_s, 0.1, 1000.0);
    if (summary.sonar_readings > 1)
      config.sonar_rate_hz = std::clamp(summary.sonar_readings / summary.duration_s, 0.1, 1000.0);
  }
  config.frame_source = tp.write_frames_as == BagTopics::FrameFormat::kVideo ? FrameSource::kVideo
                                                                             : FrameSource::kImages;
  config.video_file = "frames.avi";
  config.image_pattern =
      tp.write_frames_as == BagTopics::FrameFormat::kPng ? "frames/%06d.png" : "frames/%06d.jpg";
  config.time_zero_s = t0;
  config.description = "imported by camsonar from " + bag_names() + "; run time 0 = bag time " +
                       std::to_string(t0) + " s";
  if (!o.command_line.empty()) config.description += "; command: " + o.command_line;
  WriteRunConfig(config, o.out_dir + "/run.yaml");
  if (dropped_ranges > 0)
    summary.notes.push_back(std::to_string(dropped_ranges) +
                            " sonar ranges outside [min_range, max_range] or not finite: no echo");
  if (camera_info_changes > 0)
    summary.notes.push_back(std::to_string(camera_info_changes) +
                            " CameraInfo messages differ from the first: the first is used");
  return summary;
}

std::string ListBags(const std::vector<std::string>& paths) {
  std::vector<OpenBag> bags = OpenBags(paths);
  std::string out;
  char buf[512];
  for (OpenBag& b : bags) {
    rosbag::View all(*b.bag);
    std::snprintf(buf, sizeof buf, "%s\n  start %.6f  end %.6f  duration %.3f s  messages %u\n",
                  b.path.c_str(), b.begin, b.end, b.end - b.begin, all.size());
    out += buf;
    std::map<std::string, std::pair<std::string, long>> topics;
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      rosbag::View one(*b.bag, rosbag::TopicQuery(c->topic));
      topics[c->topic] = {c->datatype, static_cast<long>(one.size())};
    }
    for (const auto& [topic, tc] : topics) {
      const double span = b.end - b.begin;
      std::snprintf(buf, sizeof buf, "  %-40s %-32s %8ld msgs  %8.2f Hz\n", topic.c_str(),
                    tc.first.c_str(), tc.second, span > 0 ? tc.second / span : 0.0);
      out += buf;
    }
  }
  return out;
}

}  // namespace camsonar
