// The MJPG AVI writer (io/mjpeg_avi_writer.h): what it writes reads back through FFmpeg and
// OpenCV's own reader, frame for frame; every frame is libjpeg's JPEG of it, whole; bad arguments,
// a file that cannot be created and a file that would grow past its limit are errors.
#include "io/mjpeg_avi_writer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "io/input_error.h"
#include "tests/test_util.h"

namespace camsonar {
namespace {

using testing::TempDir;

// A frame with texture everywhere, the bottom-right corner included, different for each i: the
// JPEG's entropy-coded length varies from frame to frame.
cv::Mat Frame(int i, cv::Size size) {
  cv::Mat f(size, CV_8UC3);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      f.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uchar>(40 + 150 * x / size.width),
                    static_cast<uchar>(60 + 120 * y / size.height),
                    static_cast<uchar>(128 + 50 * std::sin(0.2 * (x + 2 * y) + 0.5 * i)));
  cv::Mat noise(size, CV_8UC3);
  cv::RNG rng(1000 + i);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 16);
  f += noise;
  cv::circle(f, {size.width - 9 - i % 5, size.height - 9}, 5, cv::Scalar(230, 230, 230), -1);
  return f;
}

TEST(MjpegAviWriter, ReadsBackThroughFfmpegAndOpenCvFrameForFrame) {
  TempDir dir;
  const cv::Size size(160, 96);
  const int n = 40, quality = 60;
  std::vector<cv::Mat> frames;
  {
    MjpegAviWriter w(dir.File("v.avi"), 25.0, size, quality);
    for (int i = 0; i < n; ++i) {
      frames.push_back(Frame(i, size));
      w.Write(frames.back());
    }
    EXPECT_EQ(w.frames(), n);
    w.Close();
  }
  for (const int api : {cv::CAP_FFMPEG, cv::CAP_OPENCV_MJPEG}) {
    SCOPED_TRACE(api == cv::CAP_FFMPEG ? "FFmpeg" : "OpenCV MJPEG");
    cv::VideoCapture cap(dir.File("v.avi"), api);
    ASSERT_TRUE(cap.isOpened());
    EXPECT_EQ(cap.get(cv::CAP_PROP_FRAME_COUNT), n);
    EXPECT_NEAR(cap.get(cv::CAP_PROP_FPS), 25.0, 1e-9);
    EXPECT_EQ(cap.get(cv::CAP_PROP_FRAME_WIDTH), size.width);
    EXPECT_EQ(cap.get(cv::CAP_PROP_FRAME_HEIGHT), size.height);
    cv::Mat got;
    int i = 0;
    for (; cap.read(got); ++i) {
      ASSERT_LT(i, n);
      std::vector<uchar> jpeg;
      ASSERT_TRUE(cv::imencode(".jpg", frames[i], jpeg, {cv::IMWRITE_JPEG_QUALITY, quality}));
      const cv::Mat expected = cv::imdecode(jpeg, cv::IMREAD_COLOR);
      // OpenCV's reader decodes with libjpeg: the same pixels. FFmpeg's decoder rounds its
      // inverse DCT, upsamples chroma and converts colour its own way (3 grey levels apart on
      // average here): its frame is as near the original as libjpeg's.
      if (api == cv::CAP_OPENCV_MJPEG) {
        EXPECT_EQ(cv::norm(got, expected, cv::NORM_INF), 0) << "frame " << i;
      } else {
        const double per_value = 3.0 * got.total();
        EXPECT_LT(cv::norm(got, frames[i], cv::NORM_L1) / per_value,
                  cv::norm(expected, frames[i], cv::NORM_L1) / per_value + 2.0)
            << "frame " << i;
      }
    }
    EXPECT_EQ(i, n);
  }
}

// Each frame's chunk is the JPEG libjpeg makes of it, whole (it ends with the EOI marker), at
// the place the index says; 29.97 fps is kept.
TEST(MjpegAviWriter, IndexPointsAtWholeJpegs) {
  TempDir dir;
  const cv::Size size(64, 48);
  MjpegAviWriter w(dir.File("v.avi"), 29.97, size, 90);
  for (int i = 0; i < 5; ++i) w.Write(Frame(i, size));
  w.Close();
  const std::string bytes = testing::ReadText(dir.File("v.avi"));
  auto u32 = [&](size_t at) {
    uint32_t v = 0;
    for (int k = 3; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(bytes.at(at + k));
    return v;
  };
  ASSERT_EQ(bytes.substr(0, 4), "RIFF");
  EXPECT_EQ(u32(4) + 8, bytes.size());
  const size_t movi = bytes.find("movi");
  const size_t idx1 = bytes.rfind("idx1");
  ASSERT_NE(movi, std::string::npos);
  ASSERT_NE(idx1, std::string::npos);
  ASSERT_EQ(u32(idx1 + 4), 5u * 16);
  for (int i = 0; i < 5; ++i) {
    const size_t e = idx1 + 8 + 16 * i;
    const size_t chunk = movi + u32(e + 8), len = u32(e + 12);
    ASSERT_EQ(bytes.substr(chunk, 4), "00dc");
    ASSERT_EQ(u32(chunk + 4), len);
    std::vector<uchar> jpeg;
    ASSERT_TRUE(cv::imencode(".jpg", Frame(i, size), jpeg, {cv::IMWRITE_JPEG_QUALITY, 90}));
    EXPECT_EQ(bytes.substr(chunk + 8, len), std::string(jpeg.begin(), jpeg.end())) << i;
    EXPECT_EQ(bytes.substr(chunk + 8 + len - 2, 2), "\xFF\xD9") << i;
  }
  cv::VideoCapture cap(dir.File("v.avi"), cv::CAP_FFMPEG);
  ASSERT_TRUE(cap.isOpened());
  EXPECT_NEAR(cap.get(cv::CAP_PROP_FPS), 29.97, 1e-9);
}

TEST(MjpegAviWriter, BadArgumentsAndFramesAreRefused) {
  TempDir dir;
  const cv::Size size(64, 48);
  EXPECT_THROW(MjpegAviWriter(dir.File("a.avi"), 0, size, 90), std::invalid_argument);
  EXPECT_THROW(MjpegAviWriter(dir.File("a.avi"), std::nan(""), size, 90), std::invalid_argument);
  EXPECT_THROW(MjpegAviWriter(dir.File("a.avi"), 25, cv::Size(0, 48), 90), std::invalid_argument);
  EXPECT_THROW(MjpegAviWriter(dir.File("a.avi"), 25, size, 0), std::invalid_argument);
  EXPECT_THROW(MjpegAviWriter(dir.File("a.avi"), 25, size, 101), std::invalid_argument);
  MjpegAviWriter w(dir.File("a.avi"), 25, size, 90);
  EXPECT_THROW(w.Write(cv::Mat(48, 63, CV_8UC3, cv::Scalar::all(0))), std::invalid_argument);
  EXPECT_THROW(w.Write(cv::Mat(48, 64, CV_8UC1, cv::Scalar::all(0))), std::invalid_argument);
  w.Write(Frame(0, size));
  w.Close();
  EXPECT_THROW(w.Write(Frame(1, size)), std::logic_error);
}

TEST(MjpegAviWriter, UncreatableFileNamesItself) {
  TempDir dir;
  try {
    MjpegAviWriter w(dir.File("missing/v.avi"), 25, cv::Size(64, 48), 90);
    FAIL() << "created a file in a missing folder";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir.File("missing/v.avi"));
    EXPECT_NE(std::string(e.what()).find("cannot create"), std::string::npos) << e.what();
  }
}

// A frame that would take the file past its limit (the 4 GiB of AVI 1.0, here a few kB) is an
// error naming the file, and nothing past the limit is written.
TEST(MjpegAviWriter, StopsAtItsSizeLimit) {
  TempDir dir;
  const cv::Size size(64, 48);
  const uint64_t limit = 6000;
  MjpegAviWriter w(dir.File("v.avi"), 25, size, 90, limit);
  int written = 0;
  try {
    for (; written < 100; ++written) w.Write(Frame(written, size));
    FAIL() << "100 frames fitted in " << limit << " bytes";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir.File("v.avi"));
    EXPECT_NE(std::string(e.what()).find("the most an AVI 1.0 file holds"), std::string::npos)
        << e.what();
  }
  EXPECT_GT(written, 0);
  EXPECT_LE(std::filesystem::file_size(dir.File("v.avi")), limit);
}

}  // namespace
}  // namespace camsonar
