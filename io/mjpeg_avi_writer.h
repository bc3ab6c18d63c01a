// A Motion-JPEG AVI (frames.avi, docs/run-format.md), written a frame at a time: each frame a
// baseline JFIF JPEG from libjpeg-turbo (cv::imencode), in one RIFF 'AVI ' with an idx1 index,
// which FFmpeg, OpenCV and players read as any MJPG AVI.
//
// Why not cv::VideoWriter's own MJPEG encoder (CAP_OPENCV_MJPEG): in OpenCV 4.6 it loses the last
// four bytes of a frame whose entropy-coded data end on a 32-bit boundary (opencv/opencv#24171,
// fixed in 4.9), so some frames end early and their last block decodes wrong. libjpeg-turbo gives
// the same bytes whichever SIMD code it picks on x86-64 (tests/mjpeg_avi_writer_test.cc), so a
// run's video does not depend on the machine that wrote it, and it encodes about twice as fast.
#pragma once

#include <cstdint>
#include <cstdio>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace camsonar {

class MjpegAviWriter {
 public:
  // The most bytes an AVI 1.0 file holds: its RIFF chunk's 32-bit size.
  static constexpr uint64_t kMaxFileBytes = 0xFFFFFFFFull;

  // `fps` in (0, 1e6]; `quality` 1..100 (libjpeg's scale); `max_file_bytes` at most
  // kMaxFileBytes (smaller only for tests). Throws std::invalid_argument for bad arguments and
  // InputError naming `path` when the file cannot be created.
  MjpegAviWriter(const std::string& path, double fps, cv::Size size, int quality,
                 uint64_t max_file_bytes = kMaxFileBytes);
  // Closes the file without its index if Close was not called (after an error).
  ~MjpegAviWriter();
  MjpegAviWriter(const MjpegAviWriter&) = delete;
  MjpegAviWriter& operator=(const MjpegAviWriter&) = delete;

  // An 8-bit BGR frame of the writer's size (std::invalid_argument otherwise). InputError when
  // the disk write fails or the frame would take the file past max_file_bytes.
  void Write(const cv::Mat& bgr);
  // Writes the index and the final header fields; InputError when the disk write fails.
  void Close();

  long frames() const { return static_cast<long>(index_.size()); }

 private:
  struct IndexEntry {
    uint32_t offset;  // of the chunk's header, from the 'movi' list's type field
    uint32_t size;    // of the JPEG, without the pad byte
  };
  void WriteBytes(const void* data, size_t n);
  void WriteHeader(uint32_t total_frames, uint32_t largest_frame, uint32_t riff_size,
                   uint32_t movi_size);
  [[noreturn]] void Fail(const std::string& what);

  std::string path_;
  std::FILE* file_ = nullptr;
  cv::Size size_;
  int quality_;
  uint32_t rate_ = 0;  // frames per kScale seconds (the .cc's time base)
  uint64_t max_bytes_;
  uint64_t bytes_ = 0;  // written so far
  uint32_t largest_ = 0;
  std::vector<IndexEntry> index_;
  std::vector<unsigned char> jpeg_;
};

}  // namespace camsonar
