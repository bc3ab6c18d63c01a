#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <vector>

#include "io/input_error.h"
#include "tests/test_util.h"
#include "vision/features.h"
#include "vision/kcf_tracker.h"

namespace camsonar {
namespace {

TEST(ColorNames, TableIsTheVerifiedW2crs) {
  // The build verified the SHA-256 of the extracted bytes; here, the values the tracker reads.
  const float* t = ColorNamesTable();
  EXPECT_FLOAT_EQ(t[0], 0.45975f);
  EXPECT_FLOAT_EQ(t[1], 0.014802f);
  EXPECT_FLOAT_EQ(t[2], 0.044289f);
  EXPECT_FLOAT_EQ(t[3], -0.028193f);
  EXPECT_FLOAT_EQ(t[32767 * 10 + 0], 0.0087778f);
  EXPECT_FLOAT_EQ(t[32767 * 10 + 1], -0.015645f);
  EXPECT_EQ(ColorNamesRow(255, 255, 255), 32767);
  EXPECT_EQ(ColorNamesRow(8, 16, 24), 1 + 32 * 2 + 1024 * 3);
  // Each row is a distribution over the 11 colour names less one: its 10 values are finite.
  for (int r = 0; r < 32768; r += 97)
    for (int c = 0; c < 10; ++c) EXPECT_TRUE(std::isfinite(t[r * 10 + c]));
}

TEST(ColorNames, CellMeansOfAUniformPatch) {
  const cv::Mat patch(8, 8, CV_8UC3, cv::Scalar(40, 90, 200));  // BGR
  const auto cn = ComputeColorNames(patch, 4);
  ASSERT_EQ(cn.size(), 10u);
  const float* row = ColorNamesTable() + ColorNamesRow(200, 90, 40) * 10;
  for (int d = 0; d < 10; ++d) EXPECT_NEAR(cn[d].at<float>(1, 1), row[d], 1e-6);
  // Reduced: the first 2 columns, or a projection.
  const auto first = ReduceColorNames(cn, cv::Mat());
  ASSERT_EQ(first.size(), 2u);
  EXPECT_NEAR(first[1].at<float>(0, 1), row[1], 1e-6);
  cv::Mat p = cv::Mat::zeros(10, 2, CV_32F);
  p.at<float>(3, 0) = 1;
  p.at<float>(4, 1) = 0.5f;
  p.at<float>(5, 1) = -2;
  const auto projected = ReduceColorNames(cn, p);
  EXPECT_NEAR(projected[0].at<float>(1, 0), row[3], 1e-6);
  EXPECT_NEAR(projected[1].at<float>(1, 0), 0.5f * row[4] - 2 * row[5], 1e-6);
}

TEST(Fhog, HandComputedCellOfAHorizontalRamp) {
  // Intensity rising 10 per pixel along x: every gradient is (20, 0), angle 0, so all of a
  // cell's 16 pixels put magnitude 20 into signed bin 0: h = 320. All cells alike, so each of
  // the four 2x2-block normalisers is 1 / sqrt(4 * 320^2) = 1/640, h * n = 0.5, truncated to
  // 0.2; signed and unsigned bin 0 are 0.5 * 4 * 0.2 = 0.4, the texture features 0.2357 * 0.2.
  cv::Mat patch(16, 16, CV_8UC3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      patch.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uchar>(40 + 10 * x), 40 + 10 * x, 40 + 10 * x);
  const auto f = ComputeFhog(patch, 4);
  ASSERT_EQ(f.size(), 31u);
  const int cy = 1, cx = 1;  // interior cell: no border pixels
  EXPECT_NEAR(f[0].at<float>(cy, cx), 0.4f, 1e-5);
  EXPECT_NEAR(f[18].at<float>(cy, cx), 0.4f, 1e-5);
  for (int o = 1; o < 18; ++o) EXPECT_NEAR(f[o].at<float>(cy, cx), 0.0f, 1e-6) << o;
  for (int o = 19; o < 27; ++o) EXPECT_NEAR(f[o].at<float>(cy, cx), 0.0f, 1e-6) << o;
  for (int i = 27; i < 31; ++i) EXPECT_NEAR(f[i].at<float>(cy, cx), 0.2357f * 0.2f, 1e-5);
}

// The textured 40 x 80 px target, drawn at `scale`.
cv::Mat Target(double scale) {
  cv::Mat target(static_cast<int>(80 * scale), static_cast<int>(40 * scale), CV_8UC3);
  for (int y = 0; y < target.rows; ++y)
    for (int x = 0; x < target.cols; ++x) {
      const double u = x / scale, v = y / scale;
      target.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uchar>(120 + 100 * std::sin(u / 3.0)),
                    static_cast<uchar>(60 + 120 * ((static_cast<int>(v / 10)) % 2)), 200);
    }
  return target;
}

// A textured target on a smooth background, movable with sub-pixel precision.
cv::Mat Scene(double cx, double cy, double scale = 1.0, bool occluded = false) {
  cv::Mat img(240, 320, CV_8UC3);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(80 + x / 8, 90, 100 + y / 8);
  const cv::Mat target = Target(scale);
  const cv::Mat M =
      (cv::Mat_<double>(2, 3) << 1, 0, cx - target.cols / 2.0, 0, 1, cy - target.rows / 2.0);
  cv::Mat mask(target.size(), CV_8U, cv::Scalar(255)), warped_mask;
  cv::Mat warped;
  cv::warpAffine(target, warped, M, img.size(), cv::INTER_LINEAR);
  cv::warpAffine(mask, warped_mask, M, img.size(), cv::INTER_LINEAR);
  warped.copyTo(img, warped_mask);
  if (occluded)
    cv::rectangle(img, cv::Rect(static_cast<int>(cx) - 60, static_cast<int>(cy) - 70, 120, 140),
                  cv::Scalar(90, 90, 90), cv::FILLED);
  return img;
}

TEST(KcfTracker, FindsAShiftedPatternToSubPixelAccuracy) {
  CameraModel cam;
  KcfTracker t(TrackerOptions(), cam);
  t.Init(Scene(160, 120), {160, 120, 40, 80});
  // One frame's peak is pulled toward the window's centre by the cosine window; a few frames on
  // the shifted pattern settle on it.
  TrackerOutput out;
  for (int i = 0; i < 4; ++i) out = t.Update(Scene(163.4, 118.3));
  EXPECT_FALSE(out.lost);
  EXPECT_NEAR(out.z.x(), 163.4, 0.7);  // sub-pixel: cells are 6.25 px here
  EXPECT_NEAR(out.z.y(), 118.3, 0.7);
  EXPECT_GT(out.pce, 0.2);
}

TEST(KcfTracker, EveryColorNamesReductionTracks) {
  CameraModel cam;
  for (ColorNamesReduction r : {ColorNamesReduction::kFirstColumns, ColorNamesReduction::kPcaAtInit,
                                ColorNamesReduction::kAdaptivePca}) {
    TrackerOptions o;
    o.color_names_reduction = r;
    KcfTracker t(o, cam);
    t.Init(Scene(160, 120), {160, 120, 40, 80});
    TrackerOutput out;
    for (int i = 0; i < 4; ++i) out = t.Update(Scene(162.5, 119));
    EXPECT_FALSE(out.lost) << static_cast<int>(r);
    EXPECT_NEAR(out.z.x(), 162.5, 1.0) << static_cast<int>(r);
    EXPECT_NEAR(out.z.y(), 119, 1.0) << static_cast<int>(r);
  }
}

TEST(TrackerOptions, LoadsTheColorNamesReductionAndRefusesAnUnknownOne) {
  const std::string dir = ::testing::TempDir();
  {
    std::ofstream(dir + "/adaptive.yaml") << "%YAML:1.0\ncolor_names_reduction: adaptive_pca\n"
                                             "color_names_pca_rate: 0.3\n";
    const TrackerOptions o = TrackerOptions::Load(dir + "/adaptive.yaml");
    EXPECT_EQ(o.color_names_reduction, ColorNamesReduction::kAdaptivePca);
    EXPECT_DOUBLE_EQ(o.color_names_pca_rate, 0.3);
    EXPECT_TRUE(o.pce_reference_learned);
  }
  std::ofstream(dir + "/every_frame.yaml") << "%YAML:1.0\npce_reference_learned: 0\n";
  EXPECT_FALSE(TrackerOptions::Load(dir + "/every_frame.yaml").pce_reference_learned);
  std::ofstream(dir + "/bad_bool.yaml") << "%YAML:1.0\npce_reference_learned: 2\n";
  EXPECT_THROW(TrackerOptions::Load(dir + "/bad_bool.yaml"), InputError);
  std::ofstream(dir + "/bad.yaml") << "%YAML:1.0\ncolor_names_reduction: svd\n";
  EXPECT_THROW(TrackerOptions::Load(dir + "/bad.yaml"), InputError);
  std::ofstream(dir + "/bad_rate.yaml") << "%YAML:1.0\ncolor_names_pca_rate: 2\n";
  EXPECT_THROW(TrackerOptions::Load(dir + "/bad_rate.yaml"), InputError);
}

TEST(KcfTracker, ResizedPatternGivesTheRightScale) {
  CameraModel cam;
  KcfTracker t(TrackerOptions(), cam);
  t.Init(Scene(160, 120), {160, 120, 40, 80});
  TrackerOutput out;
  for (double s : {1.02, 1.04, 1.06, 1.08}) out = t.Update(Scene(160, 120, s));
  EXPECT_FALSE(out.lost);
  EXPECT_NEAR(out.s2d, 1.08, 0.03);
  EXPECT_GT(out.sigma2d, 0);
}

// Boxes that would size buffers (60,000 px), overflow or reach OpenCV's assertions are refused
// with a message; a prior that is not finite is ignored.
TEST(KcfTracker, RefusesHostileBoxesAndIgnoresABrokenPrior) {
  CameraModel cam;
  const cv::Mat frame = Scene(160, 120);
  const double nan = std::nan("");
  for (const PixelBox& bad :
       {PixelBox{160, 120, 60000, 60000}, PixelBox{1e300, 120, 40, 80},
        PixelBox{160, 120, 1e300, 80}, PixelBox{-500, 120, 40, 80}, PixelBox{160, 1000, 40, 80},
        PixelBox{nan, 120, 40, 80}, PixelBox{160, 120, 0, 80}, PixelBox{160, 120, 40, -3}}) {
    KcfTracker t(TrackerOptions(), cam);
    EXPECT_THROW(t.Init(frame, bad), std::invalid_argument) << bad.u << " " << bad.w;
  }
  KcfTracker t(TrackerOptions(), cam);
  EXPECT_THROW(t.Init(cv::Mat(), {160, 120, 40, 80}), std::invalid_argument);
  t.Init(frame, {160, 120, 40, 80});
  TrackerPrior broken;
  broken.valid = true;
  broken.uv = Eigen::Vector2d(nan, 1e300);
  broken.scale = nan;
  broken.scale_sigma = 0.1;
  const TrackerOutput o = t.Update(Scene(162, 121), &broken);
  EXPECT_FALSE(o.lost);
  EXPECT_NEAR(o.z.x(), 162, 1.0);
  EXPECT_TRUE(std::isfinite(o.box.w) && std::isfinite(o.box.h));
}

TEST(KcfTracker, OccludedFramesAreLostAndDoNotUpdateTheModel) {
  CameraModel cam;
  KcfTracker t(TrackerOptions(), cam);
  t.Init(Scene(160, 120), {160, 120, 40, 80});
  for (int i = 0; i < 10; ++i) {
    const TrackerOutput o = t.Update(Scene(160, 120, 1.0, true));
    EXPECT_TRUE(o.lost) << i;
    EXPECT_LT(o.pce, 0.2);
  }
  // Had the model learnt the occluder, it would not find the target again at once.
  TrackerOutput back;
  for (int i = 0; i < 4; ++i) back = t.Update(Scene(162, 121));
  EXPECT_FALSE(back.lost);
  EXPECT_NEAR(back.z.x(), 162, 1.0);
  EXPECT_NEAR(back.z.y(), 121, 1.0);
}

// The target of Scene on a checked background, the bottom `hidden` fraction of its box behind a
// grey occluder.
cv::Mat PartlyHidden(double hidden) {
  cv::Mat img(240, 320, CV_8UC3);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      img.at<cv::Vec3b>(y, x) =
          cv::Vec3b(80 + x / 8, 90 + 40 * ((x / 13 + y / 17) % 2), 100 + y / 8);
  Target(1.0).copyTo(img(cv::Rect(140, 80, 40, 80)));
  const int h = static_cast<int>(80 * hidden);
  if (h > 0) cv::rectangle(img, cv::Rect(130, 160 - h, 60, h), cv::Scalar(90, 90, 90), cv::FILLED);
  return img;
}

// Five clear frames, 25 with the target 36% hidden, then one 45% hidden: the PCE of the last
// clear frame, of the last partly hidden one, whether any partly hidden frame was lost, and the
// frame hidden further.
struct HidingSequence {
  double clear = 0, partly = 0;
  bool partly_lost = false;
  TrackerOutput further;
};
HidingSequence RunHidingSequence(const TrackerOptions& o, const TrackerPrior* prior) {
  KcfTracker t(o, CameraModel());
  t.Init(PartlyHidden(0), {160, 120, 40, 80});
  HidingSequence r;
  for (int i = 0; i < 5; ++i) r.clear = t.Update(PartlyHidden(0), prior).pce;
  for (int i = 0; i < 25; ++i) {
    const TrackerOutput out = t.Update(PartlyHidden(0.36), prior);
    r.partly_lost = r.partly_lost || out.lost;
    r.partly = out.pce;
  }
  r.further = t.Update(PartlyHidden(0.45), prior);
  return r;
}

// eq. (PCE) with relative thresholds: frames tracked but not learned from (a target partly
// hidden for a long time) do not lower the reference while there is a prior, so a frame hidden
// further is still lost. Without a prior the reference follows every tracked frame: nothing
// else would re-find a walker whose view has faded.
// pce_reference_learned: 0 restores the old rule, with a prior too.
TEST(KcfTracker, WithAPriorFramesNotLearnedFromDoNotLowerTheLostThreshold) {
  TrackerPrior prior;
  prior.valid = true;
  prior.uv = Eigen::Vector2d(160, 120);
  prior.covariance = 25 * Eigen::Matrix2d::Identity();
  TrackerOptions o;
  o.people_detector = false;
  TrackerOptions every_frame = o;
  every_frame.pce_reference_learned = false;
  EXPECT_FALSE(RunHidingSequence(every_frame, &prior).further.lost);
  for (const bool with_prior : {true, false}) {
    const HidingSequence r = RunHidingSequence(o, with_prior ? &prior : nullptr);
    EXPECT_FALSE(r.partly_lost) << with_prior;
    if (with_prior) {
      // Tracked, not learned from: between the lost (0.5) and learning (0.6) ratios of the
      // clear frames' PCE. The frame hidden further would pass half of theirs.
      EXPECT_GT(r.partly, 0.5 * r.clear);
      EXPECT_LT(r.partly, 0.6 * r.clear);
      EXPECT_LT(r.further.pce, 0.5 * r.clear);
      EXPECT_GT(r.further.pce, 0.5 * r.partly);
    }
    EXPECT_EQ(r.further.lost, with_prior)
        << r.further.pce << " clear " << r.clear << " partly " << r.partly;
  }
}

TEST(KcfTracker, PriorGateRefusesAFarDistractor) {
  CameraModel cam;
  KcfTracker t(TrackerOptions(), cam);
  t.Init(Scene(100, 120), {100, 120, 40, 80});
  // The same pattern appears 30 px right, but the prior says the person is still at 100.
  TrackerPrior prior;
  prior.valid = true;
  prior.uv = Eigen::Vector2d(100, 120);
  prior.covariance = 16 * Eigen::Matrix2d::Identity();
  const TrackerOutput o = t.Update(Scene(130, 120), &prior);
  EXPECT_TRUE(o.lost || std::abs(o.z.x() - 100) < 15);
}

// A target moving steadily: the window on the last position pulls each frame's peak towards
// it (the cosine window), so the box trails the target; centred on the last position plus the
// smoothed velocity (prior_velocity_smoothing), it trails less.
TEST(KcfTracker, VelocityPredictionWithAPriorTrailsLess) {
  CameraModel cam;
  auto trail = [&](double smoothing) {
    TrackerOptions o;
    o.prior_velocity_smoothing = smoothing;
    KcfTracker t(o, cam);
    t.Init(Scene(60, 120), {60, 120, 40, 80});
    double sum = 0;
    int n = 0;
    for (int k = 1; k <= 40; ++k) {
      const double x = 60 + 5.0 * k;
      TrackerPrior prior;  // wide: it says where to look, not where the peak is
      prior.valid = true;
      prior.uv = Eigen::Vector2d(x, 120);
      prior.covariance = 900 * Eigen::Matrix2d::Identity();
      const TrackerOutput out = t.Update(Scene(x, 120), &prior);
      EXPECT_FALSE(out.lost) << k;
      if (k > 10) sum += x - out.z.x(), ++n;
    }
    return sum / n;
  };
  const double without = trail(0), with = trail(0.5);
  EXPECT_GT(without, 0.8);  // px behind the target (1.2 measured at 5 px a frame)
  EXPECT_LT(std::abs(with), 0.3 * without);
}

// The patch's memory layout must not matter: a view into a larger image gives the same
// features as its copy (the extractor reads contiguous memory).
TEST(Fhog, AViewGivesTheSameFeaturesAsItsCopy) {
  cv::Mat image(64, 96, CV_8UC3);
  cv::randu(image, 0, 255);
  const cv::Mat view = image(cv::Rect(9, 5, 40, 48));
  ASSERT_FALSE(view.isContinuous());
  const std::vector<cv::Mat> a = ComputeFhog(view, 4), b = ComputeFhog(view.clone(), 4);
  ASSERT_EQ(a.size(), b.size());
  for (size_t c = 0; c < a.size(); ++c) EXPECT_EQ(cv::norm(a[c], b[c], cv::NORM_INF), 0) << c;
  // One cell, and one pixel row of cells, are valid patches too.
  EXPECT_EQ(ComputeFhog(image(cv::Rect(0, 0, 4, 4)).clone(), 4)[0].size(), cv::Size(1, 1));
  EXPECT_EQ(ComputeFhog(image(cv::Rect(0, 0, 96, 4)).clone(), 4)[0].size(), cv::Size(24, 1));
}

// Re-detection without a prior on real footage: PETS 2009 S2L1 as Debian's opencv-doc ships it
// (or $CAMSONAR_VTEST; skipped otherwise). The walker of frame 1 (boxes annotated by hand) is
// tracked to frame 4, hidden for six grey frames and shows again in frame 11, 70 px (1.7 box
// widths) further left, beyond the one window the search is limited to here: only the people
// detector's candidate, verified by the filter and by Color Names, can find him.
TEST(KcfTracker, PeopleDetectorRefindsAWalkerWithoutAPrior) {
  const std::string video = testing::VtestVideo();
  if (!std::filesystem::exists(video)) GTEST_SKIP() << testing::NoVtestMessage(video);
  cv::VideoCapture cap(video);
  ASSERT_TRUE(cap.isOpened());
  std::vector<cv::Mat> frames(11);
  for (cv::Mat& f : frames) ASSERT_TRUE(cap.read(f));
  const cv::Mat grey(frames[0].size(), CV_8UC3, cv::Scalar(128, 128, 128));
  const PixelBox first{653, 282, 42, 81}, later{591, 282, 40, 84};
  for (const bool detector : {true, false}) {
    TrackerOptions o;
    o.redetect_grid = 1;
    o.people_detector = detector;
    KcfTracker t(o, CameraModel());
    t.Init(frames[0], first);
    for (int k = 1; k < 3; ++k) EXPECT_FALSE(t.Update(frames[k]).lost) << k;
    for (int k = 0; k < 5; ++k) EXPECT_TRUE(t.Update(grey).lost) << k;
    const TrackerOutput out = t.Update(frames[7]);
    const double error = std::hypot(out.box.u - later.u, out.box.v - later.v);
    if (detector) {
      EXPECT_FALSE(out.lost);
      EXPECT_TRUE(out.redetected);
      EXPECT_LT(error, 10) << out.box.u << " " << out.box.v;
    } else {
      EXPECT_TRUE(out.lost || error > 20) << out.box.u << " " << out.box.v;
    }
  }
}

// While a loss lasts the walker walks on: the detector's region grows with the lost frames
// (people_radius_growth) and finds the walker where a fixed region no longer reaches.
TEST(KcfTracker, GrowingSearchRefindsAWalkerThatWalkedOnWhileLost) {
  const std::string video = testing::VtestVideo();
  if (!std::filesystem::exists(video)) GTEST_SKIP() << testing::NoVtestMessage(video);
  cv::VideoCapture cap(video);
  ASSERT_TRUE(cap.isOpened());
  const int kShown = 3, kLast = 16;
  std::vector<cv::Mat> frames(kLast + 1);
  for (cv::Mat& f : frames) ASSERT_TRUE(cap.read(f));
  const cv::Mat grey(frames[0].size(), CV_8UC3, cv::Scalar(128, 128, 128));
  const PixelBox first{653, 282, 42, 81};
  // Where the walker is in the last frame: MOTChallenge's box of PETS09-S2L1 person 19 in frame
  // 17 (1-based), centre (498.3, 276.6), 3.4 box widths from where it was in frame 3.
  const PixelBox seen{498.3, 276.6, 34.7, 85.2};
  TrackerOptions o;
  o.redetect_grid = 1;
  TrackerOutput left;
  for (const double growth : {0.25, 0.0}) {
    o.people_radius_growth = growth;
    KcfTracker t(o, CameraModel());
    t.Init(frames[0], first);
    for (int k = 1; k < kShown; ++k) left = t.Update(frames[k]);
    for (int k = kShown; k < kLast; ++k) EXPECT_TRUE(t.Update(grey).lost) << k;
    const TrackerOutput out = t.Update(frames[kLast]);
    const double error = std::hypot(out.box.u - seen.u, out.box.v - seen.v);
    if (growth > 0) {
      EXPECT_FALSE(out.lost);
      EXPECT_LT(error, 10) << out.box.u << " " << out.box.v;
    } else {
      EXPECT_TRUE(out.lost || error > 20) << out.box.u << " " << out.box.v;
    }
  }
  // The walker left the fixed region: more than 2 box widths and half a width from where the
  // track last saw it.
  EXPECT_GT(std::abs(seen.u - left.box.u), 2.5 * first.w);
}

// Without a prior, a peak centred off the image is a lost frame, not the person: the window
// there is mostly the image's replicated border.
TEST(KcfTracker, APeakOffTheImageIsLostWithoutAPrior) {
  cv::Mat frame(240, 320, CV_8UC3, cv::Scalar(90, 110, 70));
  cv::Mat person = frame.clone();
  cv::rectangle(person, cv::Rect(150, 40, 20, 60), cv::Scalar(30, 30, 200), cv::FILLED);
  TrackerOptions o;
  o.people_detector = false;
  KcfTracker t(o, CameraModel());
  t.Init(person, {160, 70, 20, 60});
  // The person moves down until it is cut by the bottom edge and its centre leaves the image.
  bool lost_off_image = false;
  for (int dy = 10; dy <= 200; dy += 10) {
    cv::Mat f = frame.clone();
    cv::rectangle(f, cv::Rect(150, 40 + dy, 20, 60), cv::Scalar(30, 30, 200), cv::FILLED);
    const TrackerOutput out = t.Update(f);
    if (out.box.v >= f.rows || out.box.v < 0) {
      EXPECT_TRUE(out.lost) << dy;
    }
    if (70 + dy >= f.rows + 15 && out.lost) lost_off_image = true;
  }
  EXPECT_TRUE(lost_off_image);
}

TEST(Pce, SinglePeakIsOneAndFlatIsOneOverN) {
  // eqs. (PCE, Ey) on response maps, as the tracker computes them.
  cv::Mat r = cv::Mat::zeros(16, 16, CV_32F);
  r.at<float>(3, 4) = 2.5f;
  double peak;
  cv::minMaxLoc(r, nullptr, &peak);
  EXPECT_DOUBLE_EQ(peak * peak / cv::norm(r, cv::NORM_L2SQR), 1.0);
  r.setTo(0.7f);
  cv::minMaxLoc(r, nullptr, &peak);
  EXPECT_NEAR(peak * peak / cv::norm(r, cv::NORM_L2SQR), 1.0 / 256, 1e-9);
}

// An installed binary finds the table without the build tree: CAMSONAR_COLOR_NAMES first, and a
// file of the wrong size is passed over.
TEST(ColorNames, TableFoundAtRunTimeFromTheEnvironment) {
  const std::string built = FindColorNamesTable();
  ASSERT_FALSE(built.empty());
  testing::TempDir dir;
  std::filesystem::copy_file(built, dir.File("w2crs.bin"));
  setenv("CAMSONAR_COLOR_NAMES", dir.File("w2crs.bin").c_str(), 1);
  EXPECT_EQ(FindColorNamesTable(), dir.File("w2crs.bin"));
  std::filesystem::resize_file(dir.File("w2crs.bin"), 1000);
  EXPECT_EQ(FindColorNamesTable(), built);
  EXPECT_EQ(ColorNamesTableCandidates().front(), dir.File("w2crs.bin"));
  unsetenv("CAMSONAR_COLOR_NAMES");
}

}  // namespace
}  // namespace camsonar
