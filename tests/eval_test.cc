// The evaluation library on hand-worked cases: truth at a time, the OTB-style scores, occlusion
// spans, the options file's round trip.
#include <gtest/gtest.h>

#include <cmath>

#include "eval/estimator_metrics.h"
#include "eval/paper_table1.h"
#include "eval/pipeline_options.h"
#include "eval/tracker_metrics.h"
#include "eval/truth.h"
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

// Four scored frames: exact, 10 px off, 30 px off, lost (box exact): precision@20 counts the
// box whatever the flag says (3 of 4), success counts a lost frame as IoU 0.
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
  // IoUs: 1, 1, 30*80/(2*3200-2400)=0.6, 10*80/(6400-800)=1/7, 0 (lost).
  std::vector<double> ious = {1, 1, 0.6, 1.0 / 7, 0};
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
  testing::WriteText(dir.File("c.yaml"),
                     "%YAML:1.0\nestimator:\n  motion: constant_velocity\ntracker:\n  cell: 2\n"
                     "steering:\n  motion: random_walk\n  reset_after_s: 0\n");
  const PipelineOptions o = LoadPipelineOptions(dir.File("c.yaml"));
  EXPECT_EQ(o.estimators.estimator.motion.model, MotionModel::kConstantVelocity);
  EXPECT_DOUBLE_EQ(o.estimators.estimator.motion.q,
                   DefaultProcessNoise(MotionModel::kConstantVelocity));
  EXPECT_EQ(o.front_end.tracker.cell, 2);
  const EkfSteeringOptions s = o.EffectiveSteering();
  EXPECT_EQ(s.ekf.motion.model, MotionModel::kRandomWalk);
  EXPECT_DOUBLE_EQ(s.ekf.motion.q, 0.25);
  EXPECT_EQ(s.reset_after_s, 0);
  testing::WriteText(dir.File("printed.yaml"), PipelineOptionsYaml(o));
  EXPECT_EQ(PipelineOptionsYaml(LoadPipelineOptions(dir.File("printed.yaml"))),
            PipelineOptionsYaml(o));
  testing::WriteText(dir.File("bad.yaml"), "%YAML:1.0\nfixed_lag: 3\n");
  EXPECT_THROW(LoadPipelineOptions(dir.File("bad.yaml")), InputError);
}

}  // namespace
}  // namespace camsonar
