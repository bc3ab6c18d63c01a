#include "io/mjpeg_avi_writer.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "io/input_error.h"

namespace camsonar {
namespace {

// The header's layout (RIFF, the Microsoft AVI file format): RIFF 'AVI ' { LIST 'hdrl' { avih
// (56 bytes), LIST 'strl' { strh (56), strf (a 40-byte BITMAPINFOHEADER) } }, LIST 'movi' {
// '00dc' chunks }, idx1 }. Offsets of the fields Close fills in:
constexpr size_t kAvihData = 32, kStrhData = 108, kStrfData = 172, kMoviList = 212,
                 kHeaderBytes = 224;
constexpr size_t kMoviType = kMoviList + 8;  // idx1 offsets count from here
constexpr uint32_t kAvifHasIndex = 0x10, kAviifKeyframe = 0x10;
// The stream's time base: rate / kScale is the frame rate; a millisecond's resolution keeps 25
// and 29.97 exact.
constexpr uint32_t kScale = 1000;

void Put32(unsigned char* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<unsigned char>(v >> (8 * i));
}
void Put16(unsigned char* p, uint16_t v) {
  p[0] = static_cast<unsigned char>(v);
  p[1] = static_cast<unsigned char>(v >> 8);
}
void PutTag(unsigned char* p, const char* tag) { std::memcpy(p, tag, 4); }

}  // namespace

MjpegAviWriter::MjpegAviWriter(const std::string& path, double fps, cv::Size size, int quality,
                               uint64_t max_file_bytes)
    : path_(path), size_(size), quality_(quality), max_bytes_(max_file_bytes) {
  if (!(fps > 0 && fps <= 1e6)) throw std::invalid_argument("MJPG video: frame rate out of range");
  if (size.width <= 0 || size.height <= 0 || size.width > 65535 || size.height > 65535)
    throw std::invalid_argument("MJPG video: frame size out of range");
  if (quality < 1 || quality > 100) throw std::invalid_argument("MJPG video: quality not 1..100");
  if (max_file_bytes > kMaxFileBytes || max_file_bytes < kHeaderBytes + 8)
    throw std::invalid_argument("MJPG video: size limit out of range");
  rate_ = static_cast<uint32_t>(std::max(1.0, std::round(fps * kScale)));
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw InputError(path, 0, std::string("cannot create: ") + std::strerror(errno));
  WriteHeader(0, 0, 0, 4);
}

MjpegAviWriter::~MjpegAviWriter() {
  if (file_) std::fclose(file_);
}

void MjpegAviWriter::Fail(const std::string& what) {
  if (file_) std::fclose(file_);
  file_ = nullptr;
  throw InputError(path_, 0, what);
}

void MjpegAviWriter::WriteBytes(const void* data, size_t n) {
  if (std::fwrite(data, 1, n, file_) != n)
    Fail(std::string("write failed: ") + std::strerror(errno));
  bytes_ += n;
}

void MjpegAviWriter::WriteHeader(uint32_t total_frames, uint32_t largest_frame, uint32_t riff_size,
                                 uint32_t movi_size) {
  unsigned char h[kHeaderBytes] = {};
  PutTag(h, "RIFF");
  Put32(h + 4, riff_size);
  PutTag(h + 8, "AVI ");
  PutTag(h + 12, "LIST");
  Put32(h + 16, kMoviList - 20);
  PutTag(h + 20, "hdrl");
  PutTag(h + 24, "avih");
  Put32(h + 28, 56);
  unsigned char* a = h + kAvihData;
  Put32(a + 0, static_cast<uint32_t>(std::round(1e6 * kScale / rate_)));  // µs per frame
  Put32(a + 12, kAvifHasIndex);
  Put32(a + 16, total_frames);
  Put32(a + 24, 1);  // streams
  Put32(a + 28, largest_frame);
  Put32(a + 32, static_cast<uint32_t>(size_.width));
  Put32(a + 36, static_cast<uint32_t>(size_.height));
  PutTag(h + 88, "LIST");
  Put32(h + 92, kMoviList - 96);
  PutTag(h + 96, "strl");
  PutTag(h + 100, "strh");
  Put32(h + 104, 56);
  unsigned char* s = h + kStrhData;
  PutTag(s + 0, "vids");
  PutTag(s + 4, "MJPG");
  Put32(s + 20, kScale);
  Put32(s + 24, rate_);
  Put32(s + 32, total_frames);  // the stream's length, in frames
  Put32(s + 36, largest_frame);
  Put32(s + 40, 0xFFFFFFFFu);  // quality: the default
  Put16(s + 52, static_cast<uint16_t>(size_.width));
  Put16(s + 54, static_cast<uint16_t>(size_.height));
  PutTag(h + 164, "strf");
  Put32(h + 168, 40);
  unsigned char* b = h + kStrfData;
  Put32(b + 0, 40);
  Put32(b + 4, static_cast<uint32_t>(size_.width));
  Put32(b + 8, static_cast<uint32_t>(size_.height));
  Put16(b + 12, 1);   // planes
  Put16(b + 14, 24);  // bits per pixel, decoded
  PutTag(b + 16, "MJPG");
  Put32(b + 20, static_cast<uint32_t>(size_.width) * static_cast<uint32_t>(size_.height) * 3);
  PutTag(h + kMoviList, "LIST");
  Put32(h + kMoviList + 4, movi_size);
  PutTag(h + kMoviType, "movi");
  WriteBytes(h, sizeof h);
}

void MjpegAviWriter::Write(const cv::Mat& bgr) {
  if (!file_) throw std::logic_error("MjpegAviWriter::Write after Close or a failed write");
  if (bgr.type() != CV_8UC3 || bgr.size() != size_)
    throw std::invalid_argument("MJPG video: a frame of " + std::to_string(bgr.cols) + "x" +
                                std::to_string(bgr.rows) + " px in a video of " +
                                std::to_string(size_.width) + "x" + std::to_string(size_.height));
  if (!cv::imencode(".jpg", bgr, jpeg_, {cv::IMWRITE_JPEG_QUALITY, quality_}) || jpeg_.empty())
    Fail("JPEG encoding failed at frame " + std::to_string(index_.size()));
  const uint64_t padded = jpeg_.size() + (jpeg_.size() & 1);
  // This frame's chunk, the index with its entry, and the index's own header must all fit.
  const uint64_t after = bytes_ + 8 + padded + 8 + 16 * (index_.size() + 1);
  if (after > max_bytes_) {
    Fail("frame " + std::to_string(index_.size()) + " would take the video past " +
         std::to_string(max_bytes_) +
         " bytes, the most an AVI 1.0 file holds: write shorter runs, or the frames as images");
  }
  index_.push_back(
      {static_cast<uint32_t>(bytes_ - kMoviType), static_cast<uint32_t>(jpeg_.size())});
  largest_ = std::max(largest_, static_cast<uint32_t>(jpeg_.size()));
  unsigned char chunk[8];
  PutTag(chunk, "00dc");
  Put32(chunk + 4, static_cast<uint32_t>(jpeg_.size()));
  WriteBytes(chunk, sizeof chunk);
  WriteBytes(jpeg_.data(), jpeg_.size());
  if (jpeg_.size() & 1) WriteBytes("", 1);
}

void MjpegAviWriter::Close() {
  if (!file_) throw std::logic_error("MjpegAviWriter::Close twice or after a failed write");
  const uint64_t movi_end = bytes_;
  unsigned char head[8];
  PutTag(head, "idx1");
  Put32(head + 4, static_cast<uint32_t>(16 * index_.size()));
  WriteBytes(head, sizeof head);
  std::vector<unsigned char> entries(16 * index_.size());
  for (size_t i = 0; i < index_.size(); ++i) {
    unsigned char* e = entries.data() + 16 * i;
    PutTag(e, "00dc");
    Put32(e + 4, kAviifKeyframe);
    Put32(e + 8, index_[i].offset);
    Put32(e + 12, index_[i].size);
  }
  if (!entries.empty()) WriteBytes(entries.data(), entries.size());
  const uint64_t total = bytes_;
  if (std::fseek(file_, 0, SEEK_SET) != 0)
    Fail(std::string("seek failed: ") + std::strerror(errno));
  WriteHeader(static_cast<uint32_t>(index_.size()), largest_, static_cast<uint32_t>(total - 8),
              static_cast<uint32_t>(movi_end - kMoviType));
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0)
    throw InputError(path_, 0, std::string("write failed: ") + std::strerror(errno));
}

}  // namespace camsonar
