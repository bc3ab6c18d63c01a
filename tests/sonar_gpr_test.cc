#include <gtest/gtest.h>

#include <Eigen/LU>
#include <filesystem>

#include "io/input_error.h"
#include "sim/simulate.h"
#include "sim/sonar_sim.h"
#include "sim/world.h"
#include "sonar/gaussian_process.h"
#include "sonar/sonar_gpr_model.h"
#include "sonar/sonar_localiser.h"
#include "tests/test_util.h"

namespace camsonar {
namespace {

using testing::ReadText;
using testing::TempDir;
using testing::WriteText;

TEST(GaussianProcess, OneDimensionalPosteriorMatchesClosedForm) {
  // Inputs vary along x only; the textbook posterior with a dense inverse:
  // mean = k*^T (K + sn^2 I)^-1 y, var = k** - k*^T (K + sn^2 I)^-1 k*.
  const int n = 7;
  Eigen::MatrixX2d x(n, 2);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    x.row(i) << -2.0 + 0.7 * i, 0.0;
    y(i) = std::sin(x(i, 0)) + 0.05 * std::cos(7.0 * i);
  }
  GpHyperparameters h;
  h.length_x = 0.9;
  h.length_y = 5.0;
  h.signal_var = 0.8;
  h.noise_var = 0.01;
  const GaussianProcess gp(x, y, h);
  auto k = [&](double a, double b) {
    return h.signal_var * std::exp(-0.5 * (a - b) * (a - b) / (h.length_x * h.length_x));
  };
  Eigen::MatrixXd K(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) K(i, j) = k(x(i, 0), x(j, 0)) + (i == j ? h.noise_var : 0.0);
  const Eigen::MatrixXd Kinv = K.inverse();
  for (double q : {-2.5, -0.3, 0.41, 1.9, 3.5}) {
    Eigen::VectorXd ks(n);
    for (int i = 0; i < n; ++i) ks(i) = k(q, x(i, 0));
    const double mean = ks.dot(Kinv * y), var = h.signal_var - ks.dot(Kinv * ks);
    double m, v;
    gp.Predict(Eigen::Vector2d(q, 0), &m, &v);
    EXPECT_NEAR(m, mean, 1e-10);
    EXPECT_NEAR(v, var, 1e-10);
    Eigen::VectorXd bm, bv;
    gp.PredictBatch(Eigen::RowVector2d(q, 0), &bm, &bv);
    EXPECT_NEAR(bm(0), mean, 1e-10);
    EXPECT_NEAR(bv(0), var, 1e-10);
  }
}

// The grid's factored kernel gives what the points one by one give, in the grid's order.
TEST(GaussianProcess, GridPredictionMatchesThePointsOneByOne) {
  const int n = 30;
  Eigen::MatrixX2d x(n, 2);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    x.row(i) << 0.37 * (i % 6), -0.4 + 0.29 * (i / 6);
    y(i) = 0.2 * std::sin(x(i, 0)) + 0.1 * x(i, 1) + 0.01 * std::cos(7.0 * i);
  }
  GpHyperparameters h;
  h.length_x = 0.9;
  h.length_y = 0.6;
  h.signal_var = 0.05;
  h.noise_var = 1e-3;
  const GaussianProcess gp(x, y, h);
  Eigen::VectorXd xs(4), ys(3);
  xs << -0.5, 0.2, 1.1, 2.5;
  ys << -1.0, 0.3, 1.7;
  Eigen::VectorXd mean, var;
  gp.PredictGrid(xs, ys, &mean, &var);
  ASSERT_EQ(mean.size(), 12);
  ASSERT_EQ(var.size(), 12);
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 3; ++b) {
      double m, v;
      gp.Predict(Eigen::Vector2d(xs[a], ys[b]), &m, &v);
      EXPECT_NEAR(mean[a * 3 + b], m, 1e-12) << a << " " << b;
      EXPECT_NEAR(var[a * 3 + b], v, 1e-12) << a << " " << b;
    }
}

TEST(GaussianProcess, LikelihoodGradientMatchesNumericDifferentiation) {
  const int n = 40;
  Eigen::MatrixX2d x(n, 2);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    x.row(i) << 0.3 * (i % 8), 0.5 * (i / 8);
    y(i) = 0.1 * std::sin(x(i, 0)) * std::cos(0.7 * x(i, 1)) + 0.01 * std::sin(13.0 * i);
  }
  GpHyperparameters h;
  h.length_x = 1.3;
  h.length_y = 0.8;
  h.signal_var = 0.02;
  h.noise_var = 3e-4;
  Eigen::Vector4d g;
  GaussianProcess::LogMarginalLikelihood(x, y, h, &g);
  const Eigen::Vector4d p = h.ToLog();
  for (int k = 0; k < 4; ++k) {
    const double e = 1e-6;
    Eigen::Vector4d pp = p, pm = p;
    pp(k) += e;
    pm(k) -= e;
    const double numeric =
        (GaussianProcess::LogMarginalLikelihood(x, y, GpHyperparameters::FromLog(pp), nullptr) -
         GaussianProcess::LogMarginalLikelihood(x, y, GpHyperparameters::FromLog(pm), nullptr)) /
        (2 * e);
    EXPECT_NEAR(g(k), numeric, 1e-5 * (1 + std::abs(numeric))) << k;
  }
  // The optimiser improves the likelihood.
  const GpHyperparameters best = GaussianProcess::Optimise(x, y, h);
  EXPECT_GT(GaussianProcess::LogMarginalLikelihood(x, y, best, nullptr),
            GaussianProcess::LogMarginalLikelihood(x, y, h, nullptr));
}

// One trained model for the tests below: a small sweep of the indoor scene.
class TrainedModel : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(LoadScene(std::string(CAMSONAR_DATA_DIR) + "/scenes/indoor.yaml"));
    config_ = new RunConfig(RunConfigForScene(*scene_, Eigen::Vector3d(3, 0, 0)));
    const auto sweep = SimulateSweep(*scene_, config_->sonar, 3, 0.6, 8.0, -6.0, 6.0, 0.4, 2);
    SonarTrainingOptions o;
    o.optimise_points = 250;
    o.model_points = 400;
    model_ = new SonarGprModel(SonarGprModel::Train(sweep, config_->sonar, o));
  }
  static void TearDownTestSuite() {
    delete model_;
    delete config_;
    delete scene_;
  }
  // Noise-free readings of the scene's physics at (x_U, y_U): each receiver's expected time,
  // the mean over many readings of the detector's (how late a weak arrival is timed depends on
  // the noise and on how well an emitter faces the robot) with the wearer facing every way, as
  // the model, trained on random headings, predicts it.
  SonarReading CleanReading(const Eigen::Vector2d& p) const {
    Scene clean = *scene_;
    clean.trigger_jitter_s = clean.tof_noise_s = clean.dropout_prob = clean.multipath_prob = 0;
    Rng rng(1, 2);
    SonarReading mean;
    std::array<int, kNumReceivers> heard{};
    mean.tof_s.fill(0);
    for (int k = 0; k < 360; ++k) {
      const SonarReading r = SimulateSonarReading(
          clean, config_->sonar, 0.0, Eigen::Vector3d(p.x(), p.y(), 0.0), k * M_PI / 180, rng);
      for (int i = 0; i < kNumReceivers; ++i)
        if (std::isfinite(r.tof_s[i])) mean.tof_s[i] += r.tof_s[i], ++heard[i];
    }
    for (int i = 0; i < kNumReceivers; ++i)
      mean.tof_s[i] = heard[i] ? mean.tof_s[i] / heard[i] : std::nan("");
    return mean;
  }
  static Scene* scene_;
  static RunConfig* config_;
  static SonarGprModel* model_;
};
Scene* TrainedModel::scene_ = nullptr;
RunConfig* TrainedModel::config_ = nullptr;
SonarGprModel* TrainedModel::model_ = nullptr;

TEST_F(TrainedModel, MapsAgreeWithTheGp) {
  for (const Eigen::Vector2d& p :
       {Eigen::Vector2d(2.03, 0.41), Eigen::Vector2d(5.57, -2.2), Eigen::Vector2d(7.1, 3.3)}) {
    for (int i = 0; i < kNumReceivers; ++i) {
      double m, v, me, ve;
      Eigen::Vector2d g;
      model_->Predict(i, p, &m, &v, &g);
      model_->PredictExact(i, p, &me, &ve);
      EXPECT_NEAR(m, me, 2e-3);
      EXPECT_NEAR(std::sqrt(v), std::sqrt(ve), 2e-3);
      // The map's gradient against differences of the map itself.
      const double e = 1e-5;
      double mx, my, unused;
      model_->Predict(i, p + Eigen::Vector2d(e, 0), &mx, &unused, nullptr);
      model_->Predict(i, p + Eigen::Vector2d(0, e), &my, &unused, nullptr);
      EXPECT_NEAR(g.x(), (mx - m) / e, 1e-3);
      EXPECT_NEAR(g.y(), (my - m) / e, 1e-3);
    }
  }
}

TEST_F(TrainedModel, LocalisesNoiseFreeReadings) {
  const SonarLocaliser loc(*model_, config_->sonar.speed_of_sound_mps);
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(2.0, 0.0), Eigen::Vector2d(4.5, -1.5),
                                   Eigen::Vector2d(6.5, 2.5), Eigen::Vector2d(3.0, -3.0)}) {
    // The readings the model expects there: the localiser inverts the model.
    SonarReading expected;
    for (int i = 0; i < kNumReceivers; ++i) {
      double mean, var;
      model_->Predict(i, p, &mean, &var, nullptr);
      expected.tof_s[i] = mean / config_->sonar.speed_of_sound_mps;
    }
    const auto exact = loc.Localise(expected);
    ASSERT_TRUE(exact.has_value());
    EXPECT_NEAR(exact->z.x(), p.x(), 0.01) << p.transpose();
    EXPECT_NEAR(exact->z.y(), p.y(), 0.01) << p.transpose();
    EXPECT_EQ(exact->used, 4);
    // The physics' own expected readings: what the model learned from noisy sweeps is known to
    // about a centimetre per receiver (2-9 cm of noise each, two readings every 0.4 m), and at
    // 7 m a centimetre's difference between receivers 0.6 m apart turns the bearing by 0.1 m.
    // So the fix lies within its own covariance's 3 sigma, and near the truth in range.
    const auto fix = loc.Localise(CleanReading(p));
    ASSERT_TRUE(fix.has_value());
    const Eigen::Vector2d e = fix->z - p;
    EXPECT_LT(e.dot(fix->covariance.inverse() * e), 11.8) << p.transpose();  // chi2(2), 99.7%
    EXPECT_NEAR(fix->z.x(), p.x(), 0.2) << p.transpose();
    EXPECT_GT(fix->covariance.determinant(), 0);
    EXPECT_GT(fix->covariance(0, 0), 0);
    EXPECT_EQ(fix->used, 4);
  }
}

// The fix balances the residuals at its own weights: the chi-square with the variances held at
// the fix has zero gradient there and no small move lowers it. (With the variances left free,
// the full negative log posterior's maximum lies tens of centimetres towards where they are
// smaller: LocalisesNoiseFreeReadings' readings the model expects would not be found.)
TEST_F(TrainedModel, FixBalancesTheResidualsAtItsOwnWeights) {
  const SonarLocaliser loc(*model_, config_->sonar.speed_of_sound_mps);
  Rng rng(5, 6);
  int checked = 0;
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(2.0, 0.3), Eigen::Vector2d(4.5, -1.5),
                                   Eigen::Vector2d(6.5, 2.5), Eigen::Vector2d(7.5, -4.0)}) {
    SonarReading r = CleanReading(p);
    for (int i = 0; i < kNumReceivers; ++i) r.tof_s[i] += rng.Normal(0, 2e-5);
    const auto fix = loc.Localise(r);
    if (!fix || fix->used != 4) continue;
    ++checked;
    const double at = loc.WeightedChi2(r, fix->z, fix->z);
    for (int a = 0; a < 2; ++a) {
      Eigen::Vector2d d = Eigen::Vector2d::Zero();
      d(a) = 1e-5;
      const double g =
          (loc.WeightedChi2(r, fix->z + d, fix->z) - loc.WeightedChi2(r, fix->z - d, fix->z)) /
          2e-5;
      EXPECT_LT(std::abs(g), 1e-3) << p.transpose() << " axis " << a;
    }
    for (double a = 0; a < 2 * M_PI; a += M_PI / 4) {
      const Eigen::Vector2d d = 2e-3 * Eigen::Vector2d(std::cos(a), std::sin(a));
      EXPECT_GE(loc.WeightedChi2(r, fix->z + d, fix->z), at - 1e-9) << p.transpose();
    }
    // And the negative log posterior there is no higher than at the truth's grid neighbours
    // far away: the basin is the posterior's.
    EXPECT_LT(loc.NegativeLogPosterior(r, fix->z),
              loc.NegativeLogPosterior(r, p + Eigen::Vector2d(1.5, 1.5)));
  }
  EXPECT_GE(checked, 3);
}

TEST_F(TrainedModel, MissingEchoesUseTheRestOrGiveNothing) {
  const SonarLocaliser loc(*model_, config_->sonar.speed_of_sound_mps);
  SonarReading r = CleanReading({3.5, 0.5});
  r.tof_s[1] = std::nan("");
  SonarLocaliserStats stats;
  auto fix = loc.Localise(r, &stats);
  ASSERT_TRUE(fix.has_value());
  EXPECT_EQ(fix->used, 3);
  EXPECT_NEAR(fix->z.x(), 3.5, 0.05);
  r.tof_s[3] = std::nan("");
  fix = loc.Localise(r, &stats);
  ASSERT_TRUE(fix.has_value());
  EXPECT_EQ(fix->used, 2);
  r.tof_s[0] = std::nan("");
  EXPECT_FALSE(loc.Localise(r, &stats).has_value());
  EXPECT_EQ(stats.too_few_echoes, 1);
  EXPECT_EQ(stats.fixes, 2);
}

TEST_F(TrainedModel, LateMultipathEchoIsDroppedAndCounted) {
  const SonarLocaliser loc(*model_, config_->sonar.speed_of_sound_mps);
  for (int bad = 0; bad < kNumReceivers; ++bad) {
    SonarReading r = CleanReading({4.0, -0.7});
    r.tof_s[bad] += 0.8 / config_->sonar.speed_of_sound_mps;  // 0.8 m of extra path
    SonarLocaliserStats stats;
    const auto fix = loc.Localise(r, &stats);
    ASSERT_TRUE(fix.has_value()) << bad;
    EXPECT_EQ(fix->dropped, 1);
    EXPECT_EQ(stats.dropped_outliers, 1);
    EXPECT_EQ(fix->used, 3);
    EXPECT_NEAR(fix->z.x(), 4.0, 0.05);
    EXPECT_NEAR(fix->z.y(), -0.7, 0.15);
  }
  // Two late echoes of four: the early pair is the consistent one, but a pair cannot be checked.
  SonarReading r = CleanReading({4.0, -0.7});
  r.tof_s[0] += 0.6 / config_->sonar.speed_of_sound_mps;
  r.tof_s[2] += 1.1 / config_->sonar.speed_of_sound_mps;
  SonarLocaliserStats stats;
  EXPECT_FALSE(loc.Localise(r, &stats).has_value());
  EXPECT_EQ(stats.unverified, 1);
}

TEST_F(TrainedModel, NeverEmitsNanOrIndefiniteCovariance) {
  const SonarLocaliser loc(*model_, config_->sonar.speed_of_sound_mps);
  Rng rng(9, 9);
  for (int k = 0; k < 300; ++k) {
    SonarReading r;
    for (double& tof : r.tof_s) tof = rng.Bernoulli(0.2) ? std::nan("") : rng.Uniform(1e-4, 0.03);
    if (const auto fix = loc.Localise(r)) {
      EXPECT_TRUE(fix->z.allFinite());
      EXPECT_TRUE(fix->covariance.allFinite());
      EXPECT_GT(fix->covariance(0, 0), 0);
      EXPECT_GT(fix->covariance.determinant(), 0);
    }
  }
}

TEST_F(TrainedModel, ModelFileRoundTripsAndCorruptFilesAreRejected) {
  TempDir dir;
  model_->Save(dir.File("m.yaml"), "test");
  const SonarGprModel loaded = SonarGprModel::Load(dir.File("m.yaml"));
  for (int i = 0; i < kNumReceivers; ++i) {
    double a, va, b, vb;
    Eigen::Vector2d ga, gb;
    model_->Predict(i, {3.3, 1.1}, &a, &va, &ga);
    loaded.Predict(i, {3.3, 1.1}, &b, &vb, &gb);
    EXPECT_NEAR(a, b, 1e-12);
    EXPECT_NEAR(va, vb, 1e-12);
    for (const Eigen::Vector2d& p : {Eigen::Vector2d(3.3, 1.1), Eigen::Vector2d(0.7, 5.5)}) {
      EXPECT_NEAR(model_->NoiseVariance(i, p), loaded.NoiseVariance(i, p), 1e-12);
      EXPECT_NEAR(model_->HeardProbability(i, p), loaded.HeardProbability(i, p), 1e-12);
    }
  }
  const std::array<double, kNumReceivers> variances{0.01, 0.02, 0.03, 0.04};
  EXPECT_NEAR(loaded.CommonVariance(variances, 0b1110), model_->common_correlation() * 0.02, 1e-12);
  EXPECT_NO_THROW(loaded.CheckGeometry(config_->sonar, "run.yaml"));
  SonarArray other = config_->sonar;
  other.receivers[0].y() -= 0.05;
  EXPECT_THROW(loaded.CheckGeometry(other, "run.yaml"), InputError);

  const std::string good = ReadText(dir.File("m.yaml"));
  auto expect_bad = [&](const std::string& text, const std::string& what) {
    WriteText(dir.File("bad.yaml"), text);
    try {
      SonarGprModel::Load(dir.File("bad.yaml"));
      ADD_FAILURE() << "accepted: " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    }
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  expect_bad(replaced("format: camsonar-sonar-gpr", "format: something-else"), "'format'");
  expect_bad(replaced("length_x:", "length_q:"), "length_x': missing");
  expect_bad(replaced("noise_var:", "noise_var: -1.0\n      old_noise_var:"), "noise_var");
  expect_bad(good.substr(0, good.size() / 2), "");
  expect_bad("%YAML:1.0\n---\nformat: [\n", "");
  expect_bad(replaced("common_correlation:", "common_correlation: 1.5\nold_correlation:"),
             "common_correlation");
  expect_bad(replaced("log_mean:", "log_middle:"), "receivers[0].noise.log_mean': missing");
  expect_bad(replaced("log_mean:", "log_mean: 80\n         old_log_mean:"),
             "receivers[0].noise.log_mean");
  expect_bad(replaced("heard: [", "heard: [ 0.5,"), "receivers[0].heard");
  expect_bad(replaced("heard: [", "heard: [ 1.5,"), "receivers[0].heard");
  expect_bad(replaced("version: 2", "version: 3"), "version");
  EXPECT_THROW(SonarGprModel::Load(dir.File("missing.yaml")), InputError);
  // A version 1 file (before the noise and heard models): one noise variance per receiver,
  // every place heard, the shared variance a fixed number.
  WriteText(dir.File("v1.yaml"), replaced("version: 2", "version: 1"));
  const SonarGprModel v1 = SonarGprModel::Load(dir.File("v1.yaml"));
  for (int i = 0; i < kNumReceivers; ++i) {
    EXPECT_EQ(v1.NoiseVariance(i, {7, 3}), v1.gp(i).hyperparameters().noise_var);
    EXPECT_EQ(v1.HeardProbability(i, {0.7, 5.5}), 1.0);
    EXPECT_EQ(v1.NoiseVariance(i, {2, 0}), v1.gp(i).hyperparameters().noise_var);
  }
  EXPECT_EQ(v1.CommonVariance(variances, 0b1111), 0.0);  // this file's common_variance_m2
}

// The noise model and the heard map follow the physics they were trained on: a weak arrival
// (far, off the beam) jitters more than a strong one, and outside the beam nothing is heard.
TEST_F(TrainedModel, NoiseGrowsOffTheBeamAndNothingIsHeardOutsideIt) {
  for (int i = 0; i < kNumReceivers; ++i) {
    const double near = model_->NoiseVariance(i, {2.0, 0.0});
    EXPECT_GT(model_->NoiseVariance(i, {7.5, 0.0}), 2 * near) << i;
    EXPECT_GT(model_->NoiseVariance(i, {3.0, 3.0}), 2 * near) << i;
    EXPECT_GT(model_->HeardProbability(i, {3.0, 0.0}), 0.85) << i;
    EXPECT_LT(model_->HeardProbability(i, {0.7, 5.5}), 0.05) << i;  // 80 degrees off the axis
  }
  EXPECT_GT(model_->common_correlation(), 0.2);  // how well an emitter faces: all four share it
}

// A pod behind a van's corner: one receiver hears only the floor's late echo (the van stands
// 0.3 m off the ground); the localiser leaves it out and fixes from the other three.
TEST(SonarEvaluation, LocaliserCopesWithAReceiverBlockedBehindAVan) {
  Scene scene = LoadScene(std::string(CAMSONAR_DATA_DIR) + "/scenes/indoor.yaml");
  scene.dropout_prob = scene.multipath_prob = 0;
  const RunConfig config = RunConfigForScene(scene, Eigen::Vector3d(4, 0, 0));
  const SonarGprModel model =
      SonarGprModel::Load(std::string(CAMSONAR_DATA_DIR) + "/sonar/default_model.yaml");
  const SonarLocaliser gpr(model, config.sonar.speed_of_sound_mps);
  const double ground = GroundZ(scene);
  AcousticWorld van;
  van.floor_echo = true;
  van.floor_z = ground;
  van.panels.push_back(
      {Eigen::Vector2d(2.0, 0.245), Eigen::Vector2d(2.0, 3.0), ground + 0.3, ground + 1.8});
  Rng rng(5, 5);
  int fixes = 0, dropped = 0, blocked = 0;
  double error = 0;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d pod(4.0, 0.3, -0.05);
    const SonarReading open = SimulateSonarReading(scene, config.sonar, 0, pod, 0.1 * k, rng);
    const SonarReading r = SimulateSonarReading(scene, config.sonar, 0, pod, 0.1 * k, rng, {&van});
    blocked += r.tof_s[3] > open.tof_s[3] + 0.2 / config.sonar.speed_of_sound_mps;
    const auto fix = gpr.Localise(r);
    if (!fix) continue;
    ++fixes;
    dropped += fix->dropped;
    error += (fix->z - SonarMeasurementModel<double>(pod - config.sonar.Origin())).norm();
  }
  EXPECT_EQ(blocked, 50);  // the late floor echo every time
  EXPECT_GE(fixes, 45);
  EXPECT_GE(dropped, 40);  // recognised as late and left out
  EXPECT_LT(error / fixes, 0.15);
}

TEST(SonarEvaluation, GprBeatsTrilaterationWithConsistentCovariance) {
  // A short rendered-free run: the indoor walk's sonar readings with truth.
  const Scene scene = LoadScene(std::string(CAMSONAR_DATA_DIR) + "/scenes/indoor.yaml");
  const RunConfig config = RunConfigForScene(scene, Eigen::Vector3d(3, 0, 0));
  const SonarGprModel model =
      SonarGprModel::Load(std::string(CAMSONAR_DATA_DIR) + "/sonar/default_model.yaml");
  const SonarLocaliser gpr(model, config.sonar.speed_of_sound_mps);
  const GeometricRangeModel straight(model.receiver_offsets(), model.geometric_sigma_m(),
                                     model.region());
  const SonarLocaliser tri(straight, config.sonar.speed_of_sound_mps);
  const World world(scene, 300, 21, false);
  Rng rng(21, 3);
  Eigen::Vector2d gpr_abs = Eigen::Vector2d::Zero(), tri_abs = Eigen::Vector2d::Zero();
  double nees = 0;
  int n = 0;
  for (double t = 0.1; t < 300; t += 0.2) {
    const Eigen::Vector3d pod = world.PodInRobot(t);
    const SonarReading r =
        SimulateSonarReading(scene, config.sonar, t, pod, world.HeadingInRobot(t), rng);
    const auto a = gpr.Localise(r), b = tri.Localise(r);
    if (!a || !b) continue;
    const Eigen::Vector2d truth = SonarMeasurementModel<double>(pod - config.sonar.Origin());
    gpr_abs += (a->z - truth).cwiseAbs();
    tri_abs += (b->z - truth).cwiseAbs();
    nees += (a->z - truth).dot(a->covariance.inverse() * (a->z - truth));
    ++n;
  }
  ASSERT_GT(n, 1000);
  EXPECT_LT(gpr_abs.x(), tri_abs.x());
  EXPECT_LT(gpr_abs.y(), tri_abs.y());
  EXPECT_GT(nees / n, 1.5);
  EXPECT_LT(nees / n, 2.5);
}

}  // namespace
}  // namespace camsonar
