// The evaluation library on hand-worked cases: truth at a time, the OTB-style scores, occlusion
// spans, the options file's round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <optional>

#include "eval/estimator_metrics.h"
#include "eval/mot.h"
#include "eval/paper_table1.h"
#include "eval/pipeline_options.h"
#include "eval/tracker_metrics.h"
#include "eval/truth.h"
#include "frontend/pixel_prior.h"
#include "frontend/standing_registration.h"
#include "io/input_error.h"
#include "tests/test_util.h"

namespace camsonar {
namespace {

TruthSample Sample(double t, const Eigen::Vector3d& p) {
  TruthSample s;
  s.t = t;
  s.position = p;
  return s;
}

TEST(Truth, InterpolatesInsideAndIsNanOutside) {
  const std::vector<TruthSample> samples = {Sample(0.0, {1, 0, 0}), Sample(1.0, {3, 2, 0})};
  const TruthTrack truth(samples);
  EXPECT_NEAR((truth.At(0.25) - Eigen::Vector3d(1.5, 0.5, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((truth.Velocity(0.5) - Eigen::Vector3d(2, 2, 0)).norm(), 0, 1e-9);
  EXPECT_FALSE(truth.At(1.5).allFinite());
  const auto at = TruthAtTimes(samples, {-1.0, 0.0, 0.5, 1.0 + 5e-7, 2.0});
  EXPECT_EQ(at[0], nullptr);
  EXPECT_EQ(at[1], &samples[0]);
  EXPECT_EQ(at[2], nullptr);  // no sample at 0.5: exact matching does not interpolate
  EXPECT_EQ(at[3], &samples[1]);
  EXPECT_EQ(at[4], nullptr);
}

TEST(EstimatorMetrics, ErrorsAndNeesByHand) {
  const std::vector<TruthSample> samples = {Sample(0, {0, 0, 0}), Sample(2, {0, 0, 0})};
  EstimatorRun run;
  for (double dx : {0.1, -0.3}) {
    StateEstimate e;
    e.t = dx > 0 ? 0.5 : 1.5;
    e.x = StateVector(Eigen::Vector3d(dx, 0, 0));
    e.P = StateMatrix(0.01 * Eigen::Matrix3d::Identity());
    run.track.push_back(e);
  }
  const AxisStats s = EvaluateTrajectory(run, TruthTrack(samples), nullptr);
  EXPECT_EQ(s.n, 2);
  EXPECT_NEAR(s.mae.x(), 0.2, 1e-12);
  EXPECT_NEAR(s.rmse.x(), std::sqrt(0.05), 1e-12);
  EXPECT_NEAR(s.nees, (1.0 + 9.0) / 2, 1e-9);
  EXPECT_TRUE(std::isnan(s.crlb_ratio.x()));
}

// The truth's clock: each truth sample against the estimate held at its time (the first one
// before the track starts, the last one after it ends); a sample without a position is skipped.
TEST(EstimatorMetrics, TruthClockByHand) {
  std::vector<TruthSample> samples;
  for (double t : {0.0, 1.0, 2.0, 3.0, 4.0}) samples.push_back(Sample(t, {t, 0, 0}));
  samples.insert(samples.begin() + 4, Sample(3.5, Eigen::Vector3d::Constant(std::nan(""))));
  EstimatorRun run;
  for (const auto& [t, x] : {std::pair{1.5, 1.0}, std::pair{3.0, 5.0}}) {
    StateEstimate e;
    e.t = t;
    e.x = StateVector(Eigen::Vector3d(x, 0.5, 0));
    e.P = StateMatrix(Eigen::Matrix3d::Identity());
    run.track.push_back(e);
  }
  const AxisStats s = EvaluateTrajectory(run, TruthTrack(samples), nullptr);
  // As emitted: |1 - 1.5| and |5 - 3|. On the truth's clock, t = 0..4 hold the estimates
  // 1, 1, 1, 5, 5: errors 1, 0, 1, 2, 1.
  EXPECT_NEAR(s.mae.x(), 1.25, 1e-12);
  EXPECT_EQ(s.clock_n, 5);
  EXPECT_NEAR(s.clock_mae.x(), 1.0, 1e-12);
  EXPECT_NEAR(s.clock_mae.y(), 0.5, 1e-12);
  EXPECT_NEAR(s.clock_mae.z(), 0.0, 1e-12);
  // An estimate exactly at a sample's time is the one held there.
  std::vector<TruthSample> fed = {Sample(1.0, {0, 0, 0}), Sample(2.0, {0, 0, 0})};
  size_t i = 0;
  TruthClockScore clock([&](TruthSample* out) {
    if (i == fed.size()) return false;
    *out = fed[i++];
    return true;
  });
  clock.AddEstimate(0.5, {4, 0, 0});
  clock.AddEstimate(1.0, {2, 0, 0});
  clock.Finish();
  EXPECT_EQ(clock.n(), 2);
  EXPECT_NEAR(clock.mae().x(), 2.0, 1e-12);
  TruthClockScore none([](TruthSample*) { return false; });
  none.Finish();
  EXPECT_TRUE(std::isnan(none.mae().x()));
}

std::vector<SequenceFrame> Frames(const std::vector<View>& views) {
  std::vector<SequenceFrame> f;
  for (size_t i = 0; i < views.size(); ++i) {
    SequenceFrame s;
    s.t = 0.1 * i;
    s.truth = {100, 100, 40, 80};
    s.view = views[i];
    s.visible = views[i] == View::kClear ? 1.0 : views[i] == View::kPartly ? 0.3 : 0.0;
    f.push_back(s);
  }
  return f;
}

// A look-alike walks beside the target (40 px right); the tracker's box moves onto it for two
// frames, comes back, and goes onto it again: two captures, three captured frames. The lost
// flag's false alarms count only frames whose box is on the target.
TEST(TrackerMetrics, CapturesByAnotherPersonAndLostOnTargetByHand) {
  auto frames = Frames(std::vector<View>(7, View::kClear));
  for (SequenceFrame& f : frames) f.others = {{140, 100, 40, 80}};
  TrackerTrace t;
  t.Add({100, 100, 40, 80}, false);  // initial
  t.Add({100, 100, 40, 80}, true);   // on target, flagged: a false alarm
  t.Add({140, 100, 40, 80}, false);  // on the other
  t.Add({135, 100, 40, 80}, true);   // IoU 0.778 with the other, 0.067 with the target
  t.Add({102, 100, 40, 80}, false);  // back
  t.Add({120, 100, 40, 80}, false);  // halfway: IoU 1/3 with both, neither
  t.Add({140, 100, 40, 80}, false);  // captured again
  const TrackerScore s = ScoreTracker(t, frames, 0);
  EXPECT_EQ(s.captures, 2);
  EXPECT_EQ(s.captured_frames, 3);
  // On target (IoU >= 0.5): frames 0, 1, 4; one of them flagged.
  EXPECT_NEAR(s.lost_flag_on_target, 1.0 / 3, 1e-12);
  EXPECT_NEAR(s.lost_flag_on_clear, 2.0 / 7, 1e-12);
}

// Scored frames: exact, exact, 10 px off, 30 px off, lost (box exact): precision and success
// both score the box reported, whatever the lost flag says; the flag is scored on its own.
TEST(TrackerMetrics, PrecisionSuccessAndLostFlagByHand) {
  const auto frames = Frames(
      {View::kClear, View::kClear, View::kClear, View::kClear, View::kClear, View::kOccluded});
  TrackerTrace t;
  t.Add({100, 100, 40, 80}, false);  // initial box: frame 0
  t.Add({100, 100, 40, 80}, false);
  t.Add({110, 100, 40, 80}, false);
  t.Add({130, 100, 40, 80}, false);
  t.Add({100, 100, 40, 80}, true);
  t.Add({100, 100, 40, 80}, true);
  const TrackerScore s = ScoreTracker(t, frames, 0);
  EXPECT_NEAR(s.precision_20px, 4.0 / 5, 1e-12);
  // IoUs: 1, 1, 30*80/(2*3200-2400)=0.6, 10*80/(6400-800)=1/7, 1 (lost, but the box is right).
  std::vector<double> ious = {1, 1, 0.6, 1.0 / 7, 1};
  double auc = 0;
  for (int th = 0; th <= 20; ++th) {
    int above = 0;
    for (double v : ious) above += v > th * 0.05;
    auc += above / 5.0;
  }
  EXPECT_NEAR(s.success_auc, auc / 21, 1e-12);
  EXPECT_EQ(s.lost_frames, 2);
  EXPECT_NEAR(s.lost_flag_on_clear, 1.0 / 5, 1e-12);
  EXPECT_NEAR(s.lost_flag_recall, 1.0, 1e-12);
}

// Occluded 0.2 s, a 0.1 s glimpse at less than half visibility, occluded again: one occlusion
// with one glimpse, ended at the first frame after it the person shows for good.
TEST(TrackerMetrics, GlimpsesJoinOcclusions) {
  const auto frames = Frames({View::kClear, View::kOccluded, View::kOccluded, View::kPartly,
                              View::kOccluded, View::kClear, View::kClear});
  const std::vector<Absence> a = Absences(frames, 0, frames.size(), View::kOccluded);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0].glimpses, 1);
  EXPECT_EQ(a[0].end, 5u);
  EXPECT_NEAR(a[0].duration, 0.4, 1e-12);
}

TEST(PaperTable1, HoldsThePapersFigures) {
  ASSERT_EQ(PaperTable1().size(), 4u);
  EXPECT_EQ(std::string(PaperTable1()[1].setting), "SO(C+U)");
  EXPECT_DOUBLE_EQ(PaperTable1()[1].mae_m[1], 0.0378);
  EXPECT_NE(FormatPaperTable1().find("SO(U) x 0.1413 y 0.1364 z 0.4366"), std::string::npos);
}

// The effective options, printed as a --config file, read back to the same options.
TEST(PipelineOptions, PrintedOptionsReadBack) {
  testing::TempDir dir;
  testing::WriteText(
      dir.File("c.yaml"),
      "%YAML:1.0\nestimator:\n  motion: constant_velocity\ntracker:\n  cell: 2\n"
      "steering:\n  motion: random_walk\n  reset_after_s: 0\nfixed_lag:\n  reset_after_s: 0\n"
      "ekf:\n  reset_after_s: 0\nfront_end:\n  posture_scale: 1\n  feet_on_floor: 1\n"
      "  standing_registration_s: 45\n");
  const PipelineOptions o = LoadPipelineOptions(dir.File("c.yaml"));
  EXPECT_TRUE(o.front_end.posture_scale);
  EXPECT_TRUE(o.front_end.feet_on_floor);
  EXPECT_FALSE(PipelineOptions().front_end.posture_scale);
  EXPECT_FALSE(PipelineOptions().front_end.feet_on_floor);
  EXPECT_EQ(o.front_end.standing_registration_s, 45);
  EXPECT_EQ(PipelineOptions().front_end.standing_registration_s, 30);
  EXPECT_EQ(o.estimators.estimator.motion.model, MotionModel::kConstantVelocity);
  EXPECT_DOUBLE_EQ(o.estimators.estimator.motion.q,
                   DefaultProcessNoise(MotionModel::kConstantVelocity));
  EXPECT_EQ(o.front_end.tracker.cell, 2);
  const EkfSteeringOptions s = o.EffectiveSteering();
  EXPECT_EQ(s.ekf.motion.model, MotionModel::kRandomWalk);
  EXPECT_DOUBLE_EQ(s.ekf.motion.q, 0.25);
  EXPECT_EQ(s.reset_after_s, 0);
  EXPECT_EQ(o.estimators.fixed_lag_reset_after_s, 0);
  EXPECT_EQ(o.estimators.ekf_reset_after_s, 0);
  EXPECT_EQ(PipelineOptions().estimators.ekf_reset_after_s, 0.5);
  testing::WriteText(dir.File("printed.yaml"), PipelineOptionsYaml(o));
  EXPECT_EQ(PipelineOptionsYaml(LoadPipelineOptions(dir.File("printed.yaml"))),
            PipelineOptionsYaml(o));
  for (const char* bad :
       {"fixed_lag: 3\n", "ekf:\n  reset_after_s: -1\n", "ekf:\n  reset_after_s: nan\n",
        "ekf:\n  reset_after: 1\n", "front_end:\n  standing_registration_s: -1\n",
        "front_end:\n  standing_registration_s: 4000\n"}) {
    testing::WriteText(dir.File("bad.yaml"), std::string("%YAML:1.0\n") + bad);
    EXPECT_THROW(LoadPipelineOptions(dir.File("bad.yaml")), InputError) << bad;
  }
}

// The height's process noise: the estimators' default is the paper's (alike on every axis), the
// steering filter's its own unless its section sets it; a ratio that is not positive is refused.
TEST(PipelineOptions, VerticalNoiseRatioOfTheEstimatorsAndOfTheSteeringFilter) {
  testing::TempDir dir;
  const PipelineOptions defaults;
  EXPECT_DOUBLE_EQ(defaults.estimators.estimator.motion.vertical_q_ratio, 1.0);
  EXPECT_DOUBLE_EQ(defaults.EffectiveSteering().ekf.motion.vertical_q_ratio, 0.04);
  testing::WriteText(dir.File("c.yaml"), "%YAML:1.0\nestimator:\n  vertical_q_ratio: 0.5\n");
  PipelineOptions o = LoadPipelineOptions(dir.File("c.yaml"));
  EXPECT_DOUBLE_EQ(o.estimators.estimator.motion.vertical_q_ratio, 0.5);
  EXPECT_DOUBLE_EQ(o.EffectiveSteering().ekf.motion.vertical_q_ratio, 0.04);
  EXPECT_NE(PipelineOptionsYaml(o).find("vertical_q_ratio: 0.5"), std::string::npos);
  testing::WriteText(dir.File("s.yaml"),
                     "%YAML:1.0\nestimator:\n  vertical_q_ratio: 0.5\n"
                     "steering:\n  vertical_q_ratio: 1\n");
  o = LoadPipelineOptions(dir.File("s.yaml"));
  EXPECT_DOUBLE_EQ(o.estimators.estimator.motion.vertical_q_ratio, 0.5);
  EXPECT_DOUBLE_EQ(o.EffectiveSteering().ekf.motion.vertical_q_ratio, 1.0);
  testing::WriteText(dir.File("printed.yaml"), PipelineOptionsYaml(o));
  EXPECT_EQ(PipelineOptionsYaml(LoadPipelineOptions(dir.File("printed.yaml"))),
            PipelineOptionsYaml(o));
  for (const char* bad : {"0", "-1", "nan", "\"low\""}) {
    for (const char* section : {"estimator", "steering"}) {
      testing::WriteText(dir.File("bad.yaml"), std::string("%YAML:1.0\n") + section +
                                                   ":\n  vertical_q_ratio: " + bad + "\n");
      EXPECT_THROW(LoadPipelineOptions(dir.File("bad.yaml")), InputError) << section << bad;
    }
  }
}

// The height bounds: on by default, from the run's floor and wearer when the run gives the
// receivers' height above the floor, for the estimators and the steering filter alike; off by
// the estimator section (and not a field of the steering section).
TEST(PipelineOptions, HeightBoundsFromTheRunsFloorAndWearer) {
  RunConfig run;
  run.person_height_m = 1.8;
  for (auto& r : run.sonar.receivers) r.z() = 0.1;
  const PipelineOptions defaults;
  EXPECT_TRUE(defaults.estimators.estimator.bound_height);
  EXPECT_FALSE(ForRun(defaults.estimators.estimator, run).height_bounds.active());  // no floor
  run.sonar_height_above_floor_m = 0.9;
  run.initial_position = Eigen::Vector3d(4, 0.5, -0.1);
  const EstimatorOptions e = ForRun(defaults.estimators.estimator, run);
  EXPECT_EQ(e.initial_position, run.initial_position);
  EXPECT_NEAR(e.height_bounds.min_z, 0.1 - 0.9 + kPodLowestFractionOfHeight * 1.8, 1e-12);
  EXPECT_NEAR(e.height_bounds.max_z, 0.1 - 0.9 + kPodHighestFractionOfHeight * 1.8, 1e-12);
  const EstimatorOptions s = ForRun(defaults.EffectiveSteering().ekf, run);
  EXPECT_EQ(s.height_bounds.min_z, e.height_bounds.min_z);

  testing::TempDir dir;
  testing::WriteText(dir.File("c.yaml"), "%YAML:1.0\nestimator:\n  bound_height: 0\n");
  const PipelineOptions off = LoadPipelineOptions(dir.File("c.yaml"));
  EXPECT_FALSE(ForRun(off.estimators.estimator, run).height_bounds.active());
  EXPECT_FALSE(ForRun(off.EffectiveSteering().ekf, run).height_bounds.active());
  EXPECT_NE(PipelineOptionsYaml(off).find("bound_height: 0"), std::string::npos);
  testing::WriteText(dir.File("printed.yaml"), PipelineOptionsYaml(off));
  EXPECT_EQ(PipelineOptionsYaml(LoadPipelineOptions(dir.File("printed.yaml"))),
            PipelineOptionsYaml(off));
  testing::WriteText(dir.File("bad.yaml"), "%YAML:1.0\nsteering:\n  bound_height: 0\n");
  EXPECT_THROW(LoadPipelineOptions(dir.File("bad.yaml")), InputError);
  testing::WriteText(dir.File("bad.yaml"), "%YAML:1.0\nestimator:\n  bound_height: 2\n");
  EXPECT_THROW(LoadPipelineOptions(dir.File("bad.yaml")), InputError);
}

}  // namespace
}  // namespace camsonar

namespace camsonar {
namespace {

// A failed OpenCV update keeps the last box (OTB scores what a tracker reports), and a lost
// frame of ours is scored by the box it reports, not as IoU 0.
TEST(TrackerMetrics, FailedUpdateKeepsTheLastBox) {
  const auto frames = Frames({View::kClear, View::kClear, View::kClear});
  TrackerTrace t;
  t.AddUpdate({100, 100, 40, 80}, true);
  t.AddUpdate({0, 0, 0, 0}, false);  // what cv::Tracker leaves in the rect on failure
  t.AddUpdate({100, 100, 40, 80}, false);
  EXPECT_EQ(t.boxes[1].u, 100);
  EXPECT_EQ(t.boxes[2].w, 40);
  const TrackerScore s = ScoreTracker(t, frames, 0);
  EXPECT_EQ(s.lost_frames, 2);
  EXPECT_NEAR(s.precision_20px, 1.0, 1e-12);
  EXPECT_NEAR(s.success_auc, 20.0 / 21, 1e-12);  // IoU 1 on every frame: above all but 1.0
}

// OTB's x, y and MOT's left, top are 1-based: a box at (1, 1) starts at the first pixel.
TEST(Sequences, OneBasedGroundTruthIsConverted) {
  testing::TempDir dir;
  std::filesystem::create_directories(dir.File("otb/img"));
  for (int k = 1; k <= 2; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "otb/img/%04d.jpg", k);
    cv::imwrite(dir.File(name), cv::Mat(60, 80, CV_8UC3, cv::Scalar(k, 2, 3)));
  }
  testing::WriteText(dir.File("otb/groundtruth_rect.txt"), "1,1,10,20\n11\t21\t30\t40\n");
  const Sequence otb(dir.File("otb"));
  ASSERT_EQ(otb.frames().size(), 2u);
  EXPECT_DOUBLE_EQ(otb.frames()[0].truth.u, 5.0);  // pixels 0..9
  EXPECT_DOUBLE_EQ(otb.frames()[0].truth.v, 10.0);
  EXPECT_DOUBLE_EQ(otb.frames()[1].truth.u, 10 + 15.0);
  testing::WriteText(dir.File("gt.txt"),
                     "1,7,1,1,10,20,1,-1,-1,-1\n2,7,3,1,10,20,0,-1,-1,-1\n4,7,5,1,10,20,1\n");
  const std::vector<MotBox> boxes = ReadMotGroundTruth(dir.File("gt.txt"));
  ASSERT_EQ(boxes.size(), 3u);
  EXPECT_DOUBLE_EQ(boxes[0].box.u, 5.0);
  EXPECT_FALSE(boxes[1].consider);
  const auto tracks = MotTracks(boxes);
  ASSERT_EQ(tracks.at(7).size(), 3u);
}

// A MOT track over a video: consider = 0 is occluded (not scored for precision), a frame with
// no box out of view.
TEST(Sequences, MotConsiderFlagAndGaps) {
  testing::TempDir dir;
  cv::VideoWriter w(dir.File("v.avi"), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10,
                    cv::Size(80, 60));
  ASSERT_TRUE(w.isOpened());
  for (int k = 0; k < 5; ++k) w.write(cv::Mat(60, 80, CV_8UC3, cv::Scalar(40 * k, 9, 9)));
  w.release();
  testing::WriteText(dir.File("gt.txt"),
                     "2,3,11,11,10,20,1\n3,3,12,11,10,20,0\n5,3,14,11,10,20,1\n");
  Sequence seq(dir.File("v.avi"), MotTracks(ReadMotGroundTruth(dir.File("gt.txt"))).at(3));
  ASSERT_EQ(seq.frames().size(), 4u);  // frames 2..5
  EXPECT_EQ(seq.frames()[0].view, View::kClear);
  EXPECT_EQ(seq.frames()[1].view, View::kOccluded);
  EXPECT_EQ(seq.frames()[2].view, View::kOutOfView);
  EXPECT_EQ(seq.frames()[3].view, View::kClear);
  EXPECT_EQ(seq.Read(0).cols, 80);
  EXPECT_EQ(seq.Read(3).rows, 60);
}

// Every class of bad MOT row: file and line named.
TEST(Sequences, MotReaderRejectsBadRows) {
  testing::TempDir dir;
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"1,1,10,10,5,5\n", "expected 7 to 10 values"},
      {"1,1,10,10,5,5,1,0,0,0,9\n", "expected 7 to 10 values"},
      {"1,1,1O,10,5,5,1\n", "is not a number"},
      {"0,1,10,10,5,5,1\n", "frame must be"},
      {"1.5,1,10,10,5,5,1\n", "frame must be"},
      {"1,1,10,10,0,5,1\n", "width and height"},
      {"1,1,10,10,5,1e9,1\n", "width and height"},
      {"1,1,10,nan,5,5,1\n", "not finite"},
      {"1,1,10,10,5,5,2\n", "consider must be"},
      {"1,1,10,10,5,5,1\n1,1,11,10,5,5,1\n", "a second box"},
      {"", "no boxes"},
  };
  for (const auto& [text, message] : bad) {
    testing::WriteText(dir.File("gt.txt"), "2,1,10,10,5,5,1\n" + text);
    try {
      ReadMotGroundTruth(dir.File("gt.txt"));
      if (!text.empty()) ADD_FAILURE() << "accepted " << text;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(message), std::string::npos) << what;
      const bool second_row = text.find('\n') + 1 < text.size();
      if (!text.empty()) {
        EXPECT_NE(what.find(second_row ? "gt.txt:3" : "gt.txt:2"), std::string::npos) << what;
      }
    }
  }
  EXPECT_THROW(ReadMotGroundTruth(dir.File("missing.txt")), InputError);
}

// Boxes far off the image or of a size no person at the predicted depth has are not fused.
TEST(FrontEnd, ImplausibleBoxesAreNotMeasurements) {
  CameraModel cam;
  TrackerPrior none;
  for (bool range_sensor : {false, true}) {
    EXPECT_TRUE(PlausibleBox({320, 240, 40, 100}, cam, none, 100, range_sensor));
    EXPECT_FALSE(PlausibleBox({-5, 240, 40, 100}, cam, none, 100, range_sensor));
    EXPECT_FALSE(PlausibleBox({320, 500, 40, 100}, cam, none, 100, range_sensor));
    EXPECT_FALSE(PlausibleBox({320, 240, 355, 1550}, cam, none, 100, range_sensor));
    TrackerPrior prior;
    prior.valid = true;
    prior.scale = 1.2;
    prior.scale_sigma = 0.05;
    EXPECT_TRUE(PlausibleBox({320, 240, 40, 150}, cam, prior, 100, range_sensor));
    EXPECT_FALSE(PlausibleBox({320, 240, 100, 430}, cam, prior, 100, range_sensor));
    EXPECT_FALSE(PlausibleBox({320, 240, 10, 50}, cam, prior, 100, range_sensor));
  }
}

// An estimate collapsed towards the camera predicts a person taller than the image, and its scale
// is not fused (scale_sigma 0). A person-sized box is then refused when the sonar can restart the
// estimate, and fused when nothing else measures range.
TEST(FrontEnd, ACollapsedEstimateRefusesPersonSizedBoxesOnlyWithTheSonar) {
  CameraModel cam;
  SetForwardLookingExtrinsics(Eigen::Vector3d(0, 0, 0.1), 0, 0, &cam);
  const double initial_h = 260;
  // x = 0.4 m in front of the camera: the person 1.75 m tall would be over 2000 px.
  const TrackerPrior collapsed =
      PixelPriorFromPosition(cam, Eigen::Vector3d(0.4, 0, 0.05), 0.01 * Eigen::Matrix3d::Identity(),
                             1.75, std::nan(""), initial_h, ScaleSigma::kPropagated);
  ASSERT_TRUE(collapsed.valid);
  EXPECT_GT(collapsed.scale * initial_h, 1.5 * cam.height);
  EXPECT_EQ(collapsed.scale_sigma, 0);
  const PixelBox person{320, 240, 85, 370};
  EXPECT_FALSE(PlausibleBox(person, cam, collapsed, initial_h, /*range_sensor=*/true));
  EXPECT_TRUE(PlausibleBox(person, cam, collapsed, initial_h, /*range_sensor=*/false));
  // A prediction within 1.5 image heights is fused and checked either way; a box near it passes.
  const PixelBox tall{320, 240, 160, 700};
  const TrackerPrior near =
      PixelPriorFromPosition(cam, Eigen::Vector3d(1.4, 0, 0.05), 0.01 * Eigen::Matrix3d::Identity(),
                             1.75, std::nan(""), initial_h, ScaleSigma::kPropagated);
  ASSERT_TRUE(near.valid);
  EXPECT_TRUE(PlausibleBox(tall, cam, near, initial_h, true));
  EXPECT_TRUE(PlausibleBox(tall, cam, near, initial_h, false));
}

// f = 500 px, 0.1 m above the receiver line, pitched down by `pitch` radians.
CameraModel CameraAboveTheSonar(double pitch) {
  CameraModel cam;
  cam.fx = cam.fy = 500;
  cam.cx = 320;
  cam.cy = 240;
  SetForwardLookingExtrinsics(Eigen::Vector3d(0, 0, 0.1), pitch, 0, &cam);
  return cam;
}

// A wearer of 1.75 m standing 3.5 m ahead, the floor 0.85 m below the sonar, and their box.
class StandingWearer : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(standing.has_value()); }
  const CameraModel cam = CameraAboveTheSonar(0.07);
  const double height = 1.75, floor_z = -0.85;
  const Eigen::Vector3d pod = Eigen::Vector3d(3.5, 0.3, floor_z + 0.875);
  const std::optional<PixelBox> standing = BoxFromPodPosition(cam, pod, height);
};

// A box floating above the person, or slid down the floor, does not stand on the floor below
// the predicted position; one on the person does, wherever the predicted height has gone.
TEST_F(StandingWearer, BoxesMustStandOnTheFloor) {
  EXPECT_TRUE(FeetOnTheFloor(*standing, cam, pod, floor_z, height));
  // The estimate's height pulled up by the box does not change the verdict.
  EXPECT_TRUE(FeetOnTheFloor(*standing, cam, pod + Eigen::Vector3d(0, 0, 0.8), floor_z, height));
  for (double shift : {-0.6, 0.6}) {  // in box heights: floating, slid down
    PixelBox moved = *standing;
    moved.v += shift * standing->h;
    EXPECT_FALSE(FeetOnTheFloor(moved, cam, pod, floor_z, height)) << shift;
    moved.v = standing->v + 0.4 * shift * standing->h;
    EXPECT_TRUE(FeetOnTheFloor(moved, cam, pod, floor_z, height)) << shift;
  }
  // A seated person's box, half as tall with the feet on the floor, stands on it.
  PixelBox seated = *standing;
  seated.h /= 2;
  seated.v += seated.h / 2;
  EXPECT_TRUE(FeetOnTheFloor(seated, cam, pod, floor_z, height));
  // Without the floor there is nothing to check.
  PixelBox far_off = *standing;
  far_off.v -= 300;
  EXPECT_TRUE(FeetOnTheFloor(far_off, cam, pod, std::nan(""), height));
  EXPECT_FALSE(FeetOnTheFloor(far_off, cam, pod, floor_z, height));
}

// The box's deviation from a standing wearer's is in its own heights, positive when lower; the
// estimate's height does not enter, and without the floor there is none.
TEST_F(StandingWearer, StandingDeviationIsTheBoxsOffsetFromAStandingWearersBox) {
  EXPECT_NEAR(StandingDeviation(*standing, cam, pod, floor_z, height), 0, 1e-9);
  PixelBox low = *standing;
  low.v += 0.1 * low.h;
  EXPECT_NEAR(StandingDeviation(low, cam, pod, floor_z, height), 0.1, 1e-9);
  EXPECT_NEAR(StandingDeviation(low, cam, pod + Eigen::Vector3d(0, 0, 0.6), floor_z, height), 0.1,
              1e-9);
  // A template twice the size, set as far too high in pixels, is half as far in its heights.
  PixelBox big_high = *standing;
  big_high.h *= 2;
  big_high.v -= 0.1 * standing->h;
  EXPECT_NEAR(StandingDeviation(big_high, cam, pod, floor_z, height), -0.05, 1e-9);
  EXPECT_TRUE(std::isnan(StandingDeviation(*standing, cam, pod, std::nan(""), height)));
  // A position behind the camera has no standing box.
  EXPECT_TRUE(std::isnan(StandingDeviation(*standing, cam, -pod, floor_z, height)));
}

// The offset is the median over the window: nothing until enough frames are in, a sit shorter
// than half the window does not move it, a longer one does, and the memory is bounded.
TEST(FrontEnd, StandingRegistrationIsTheMedianOverItsWindow) {
  StandingRegistration r(60, 25);
  const double dt = 0.04;  // 25 Hz
  double t = 0;
  for (int i = 0; i < 24; ++i, t += dt) r.Add(t, -0.08);
  EXPECT_EQ(r.offset(), 0);
  r.Add(t, std::nan(""));  // a frame without a standing box counts for nothing
  EXPECT_EQ(r.offset(), 0);
  r.Add(t, -0.08);
  t += dt;
  EXPECT_DOUBLE_EQ(r.offset(), -0.08);
  // 40 s standing, alternately 1 cm either side; then a 20 s sit, the box 0.25 heights lower.
  for (int i = 0; i < 1000; ++i, t += dt) r.Add(t, -0.08 + (i % 2 ? 0.01 : -0.01));
  EXPECT_NEAR(r.offset(), -0.08, 0.0100001);
  for (int i = 0; i < 500; ++i, t += dt) {
    r.Add(t, 0.17);
    ASSERT_NEAR(r.offset(), -0.08, 0.0100001) << i;
  }
  // Sitting on, it takes over once it fills most of the window.
  for (int i = 0; i < 1000; ++i, t += dt) r.Add(t, 0.17);
  EXPECT_DOUBLE_EQ(r.offset(), 0.17);
  // An hour's window at 100 Hz keeps only the newest samples.
  StandingRegistration hour(3600, 25);
  for (int i = 0; i < 6000; ++i) hour.Add(i * 0.01, 0.0);
  for (int i = 6000; i < 10500; ++i) hour.Add(i * 0.01, 1.0);
  EXPECT_DOUBLE_EQ(hour.offset(), 1.0);
}

// eq. (scale_3d) with the floor known: a seated wearer (the pod come down) is predicted a shorter
// box, the pod's pixel is where it was, and the height's uncertainty widens the scale's spread.
TEST(FrontEnd, PriorScaleFollowsThePodsHeightWhenTheFloorIsKnown) {
  const CameraModel cam = CameraAboveTheSonar(0);
  const double height = 1.75, floor_z = -0.85, initial_h = 200;
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
  P(2, 2) = 0.05 * 0.05;
  const Eigen::Vector3d standing(3, 0.2, floor_z + 0.875), seated(3, 0.2, floor_z + 0.45);
  const double nan = std::nan("");
  const TrackerPrior stand =
      PixelPriorFromPosition(cam, standing, P, height, floor_z, initial_h, ScaleSigma::kPropagated);
  const TrackerPrior stand_paper =
      PixelPriorFromPosition(cam, standing, P, height, nan, initial_h, ScaleSigma::kPropagated);
  const TrackerPrior sit =
      PixelPriorFromPosition(cam, seated, P, height, floor_z, initial_h, ScaleSigma::kPropagated);
  const TrackerPrior sit_paper =
      PixelPriorFromPosition(cam, seated, P, height, nan, initial_h, ScaleSigma::kPropagated);
  ASSERT_TRUE(stand.valid && sit.valid && sit_paper.valid);
  EXPECT_NEAR(stand.scale, stand_paper.scale, 1e-12);  // standing: the person's height
  // Seated: the box of a 0.9 m tall person at the same place, in both the scale and its centre.
  const auto seated_box = BoxFromPodPosition(cam, seated, 0.9);
  ASSERT_TRUE(seated_box.has_value());
  EXPECT_NEAR(sit.scale * initial_h, seated_box->h, 1e-9);
  EXPECT_NEAR(sit.scale / sit_paper.scale, 0.9 / height, 0.01);
  EXPECT_NEAR(sit.uv.y(), sit_paper.uv.y(), 1e-12);
  // z's 5 cm moves the visible height by 10 cm: about 6% of the scale, against next to nothing
  // with the standing height.
  EXPECT_NEAR(sit.scale_sigma / sit.scale, 0.1 / 0.9, 0.01);
  EXPECT_LT(sit_paper.scale_sigma / sit_paper.scale, 0.01);
}

}  // namespace
}  // namespace camsonar
