// The estimators against closed forms on a linear-Gaussian model: with linear sensors and a
// linear motion model, the EKF is the Kalman filter, RTS and batch are the exact smoother, and
// marginalisation in the fixed-lag smoother loses nothing, so every output can be checked
// against a dense solve of the joint Gaussian.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <map>
#include <set>

#include "estimator/batch_smoother.h"
#include "estimator/crlb.h"
#include "estimator/ekf.h"
#include "estimator/ekf_steering_filter.h"
#include "estimator/estimator_runs.h"
#include "estimator/fixed_lag_smoother.h"
#include "estimator/measurement_update.h"
#include "estimator/rts.h"
#include "sim/random.h"

namespace camsonar {
namespace {

SensorSuite LinearSensors() {
  LinearProjection a{(Eigen::Matrix<double, 2, 3>() << 1, 0, 0.2, 0, 1, 0).finished(),
                     Eigen::Vector2d(0.5, -1)};
  LinearProjection b{(Eigen::Matrix<double, 2, 3>() << 0.3, 0, 1, 0, 0.5, 0.4).finished(),
                     Eigen::Vector2d::Zero()};
  return SensorSuite(std::make_unique<ModelSensor<LinearProjection>>(a),
                     std::make_unique<ModelSensor<LinearProjection>>(b));
}

struct Scenario {
  EstimatorOptions options;
  std::vector<Measurement> log;  // in time order
};

// Random-walk (or constant-velocity) truth with both sensors at irregular times, some shared.
Scenario MakeScenario(MotionModel model, int n, uint64_t seed) {
  Scenario s;
  s.options.motion = {model, model == MotionModel::kRandomWalk ? 0.3 : 0.2};
  s.options.initial_position = Eigen::Vector3d(1, 2, 0.5);
  s.options.gate_probability = 0;  // no gating in the closed-form comparisons
  const SensorSuite sensors = LinearSensors();
  Rng rng(seed, 1);
  Eigen::Vector3d x = s.options.initial_position;
  double t = 0;
  for (int k = 0; k < n; ++k) {
    const double dt = (k % 5 == 4) ? 0.0 : rng.Uniform(0.02, 0.3);
    t += dt;
    for (int i = 0; i < 3; ++i) x(i) += std::sqrt(0.3 * dt) * rng.Normal();
    Measurement m;
    m.t = m.arrival_t = t;
    m.sensor = (k % 3 == 0) ? Sensor::kSonar : Sensor::kCamera;
    Eigen::Vector2d h;
    sensors.For(m.sensor).Predict(x, &h, nullptr);
    m.covariance << 0.04 + 0.01 * (k % 4), 0.01, 0.01, 0.05;
    m.z = h + Eigen::Vector2d(rng.Normal(0, 0.2), rng.Normal(0, 0.2));
    s.log.push_back(m);
  }
  return s;
}

// The joint Gaussian over the states (one per distinct time) given the first `count` measurements
// of the log with t <= until, solved densely: its mean and the diagonal covariance blocks.
struct Dense {
  std::vector<double> t;
  Eigen::VectorXd mean;
  Eigen::MatrixXd cov;
};
// `height_at`: states (by index) whose z is held at `height` (an equality constraint, by the
// KKT system), the height bound where it acts; the covariance is the unconstrained one, as the
// estimators report it.
Dense DenseSolve(const Scenario& s, const SensorSuite& sensors, double until,
                 size_t count = SIZE_MAX, const std::set<int>& height_at = {}, double height = 0) {
  std::map<double, std::vector<Measurement>> by_time;
  for (size_t i = 0; i < s.log.size() && i < count; ++i)
    if (s.log[i].t <= until + 1e-12) by_time[s.log[i].t].push_back(s.log[i]);
  Dense d;
  for (auto& kv : by_time) d.t.push_back(kv.first);
  const int D = s.options.motion.dim(), n = static_cast<int>(d.t.size());
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(D * n, D * n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(D * n);
  const Eigen::MatrixXd P0inv = Eigen::MatrixXd(InitialCovariance(s.options)).inverse();
  H.topLeftCorner(D, D) += P0inv;
  b.head(D) += P0inv * Eigen::VectorXd(InitialState(s.options));
  int k = 0;
  for (auto& [t, ms] : by_time) {
    for (const Measurement& m : ms) {
      Eigen::Vector2d h0;
      Eigen::Matrix<double, 2, 3> A;
      sensors.For(m.sensor).Predict(Eigen::Vector3d::Zero(), &h0, &A);  // z = A p + h0
      Eigen::MatrixXd Hk = Eigen::MatrixXd::Zero(2, D);
      Hk.leftCols(3) = A;
      const Eigen::Matrix2d Ri = m.covariance.inverse();
      H.block(D * k, D * k, D, D) += Hk.transpose() * Ri * Hk;
      b.segment(D * k, D) += Hk.transpose() * Ri * (m.z - h0);
    }
    if (k > 0) {
      const double dt = t - d.t[k - 1];
      const Eigen::MatrixXd F = s.options.motion.Transition(dt);
      const Eigen::MatrixXd Qi = Eigen::MatrixXd(s.options.motion.ProcessNoise(dt)).inverse();
      // (x_k - F x_{k-1})^T Qi (x_k - F x_{k-1})
      H.block(D * (k - 1), D * (k - 1), D, D) += F.transpose() * Qi * F;
      H.block(D * k, D * k, D, D) += Qi;
      H.block(D * (k - 1), D * k, D, D) -= F.transpose() * Qi;
      H.block(D * k, D * (k - 1), D, D) -= Qi * F;
    }
    ++k;
  }
  d.cov = H.inverse();
  d.mean = d.cov * b;
  if (!height_at.empty()) {
    const int m = static_cast<int>(height_at.size());
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(D * n + m, D * n + m);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(D * n + m);
    K.topLeftCorner(D * n, D * n) = H;
    rhs.head(D * n) = b;
    int row = D * n;
    for (int k : height_at) {
      K(row, D * k + 2) = K(D * k + 2, row) = 1;
      rhs(row++) = height;
    }
    d.mean = K.fullPivLu().solve(rhs).head(D * n);
  }
  return d;
}

void ExpectState(const StateEstimate& e, const Dense& d, int k, double tol,
                 const std::string& what) {
  const int D = static_cast<int>(e.x.size());
  ASSERT_NEAR(e.t, d.t[k], 1e-12) << what;
  for (int i = 0; i < D; ++i) {
    EXPECT_NEAR(e.x(i), d.mean(D * k + i), tol) << what << " state " << k << " entry " << i;
    for (int j = 0; j < D; ++j)
      EXPECT_NEAR(e.P(i, j), d.cov(D * k + i, D * k + j), tol) << what << " cov " << k;
  }
}

class LinearGaussian : public ::testing::TestWithParam<MotionModel> {};

TEST_P(LinearGaussian, EkfIsTheKalmanFilter) {
  const Scenario s = MakeScenario(GetParam(), 40, 3);
  const SensorSuite sensors = LinearSensors();
  Ekf ekf(sensors, s.options);
  for (const Measurement& m : s.log) ekf.Add(m);
  const auto filtered = ekf.Filtered();
  ASSERT_EQ(filtered.size(), 32u);  // 40 measurements, 8 sharing a time
  for (size_t k = 0; k < filtered.size(); ++k) {
    const Dense d = DenseSolve(s, sensors, filtered[k].t);
    ExpectState(filtered[k], d, static_cast<int>(k), 1e-8, "ekf");
  }
}

TEST_P(LinearGaussian, RtsAndBatchAreTheSmoother) {
  const Scenario s = MakeScenario(GetParam(), 40, 4);
  const SensorSuite sensors = LinearSensors();
  Ekf ekf(sensors, s.options);
  for (const Measurement& m : s.log) ekf.Add(m);
  const Dense d = DenseSolve(s, sensors, 1e9);
  const auto rts = RtsSmooth(ekf.steps(), s.options.motion);
  std::vector<StateEstimate> start = ekf.Filtered();  // batch from the filter, not the answer
  const BatchResult batch = BatchSmooth(ekf.steps(), start, sensors, s.options);
  for (size_t k = 0; k < rts.size(); ++k) {
    ExpectState(rts[k], d, static_cast<int>(k), 1e-8, "rts");
    ExpectState(batch.estimates[k], d, static_cast<int>(k), 1e-6, "batch");
  }
}

TEST_P(LinearGaussian, FixedLagLongerThanTheRunIsTheBatch) {
  const Scenario s = MakeScenario(GetParam(), 40, 5);
  const SensorSuite sensors = LinearSensors();
  FixedLagSmoother fl(sensors, s.options, 1e6);
  for (const Measurement& m : s.log) fl.Add(m);
  fl.Finish();
  const Dense d = DenseSolve(s, sensors, 1e9);
  ASSERT_EQ(fl.lagged().size(), d.t.size());
  for (size_t k = 0; k < d.t.size(); ++k)
    ExpectState(fl.lagged()[k], d, static_cast<int>(k), 1e-6, "fixed-lag");
}

TEST_P(LinearGaussian, MarginalisationIsExact) {
  // Each state leaves the window with the posterior given everything up to the head at that
  // moment, and each head estimate is the filter: the Schur-complement prior loses nothing.
  const Scenario s = MakeScenario(GetParam(), 60, 6);
  const SensorSuite sensors = LinearSensors();
  const double lag = 0.6;
  FixedLagSmoother fl(sensors, s.options, lag);
  std::vector<double> head_time_at_leave;
  double head_t = 0;
  size_t added = 0;  // measurements given to the smoother so far
  fl.on_lagged = [&](const StateEstimate& e) {
    const Dense d = DenseSolve(s, sensors, head_t, added);
    const int k = static_cast<int>(std::find(d.t.begin(), d.t.end(), e.t) - d.t.begin());
    ExpectState(e, d, k, 1e-6, "lagged");
    head_time_at_leave.push_back(head_t);
  };
  fl.on_head = [&](const StateEstimate& e) {
    head_t = e.t;
    const Dense d = DenseSolve(s, sensors, e.t, added);
    ExpectState(e, d, static_cast<int>(d.t.size()) - 1, 1e-6, "head");
  };
  for (const Measurement& m : s.log) {
    ++added;
    fl.Add(m);
  }
  EXPECT_GT(head_time_at_leave.size(), 20u);
  EXPECT_LE(fl.max_window_size(), 12u);
}

// The height bound is an inequality constraint. The EKF projects: where its estimate crosses
// the bound, the mean is the Gaussian's conditional mean given z at the bound, the covariance
// its own. The smoothers minimise subject to it: on the linear model the solution is the
// closed form with z held at the bound at the states it lies on (and free elsewhere), and no
// state beyond it.
std::set<int> OnTheBound(const std::vector<StateEstimate>& e, double min_z) {
  std::set<int> on;
  for (size_t k = 0; k < e.size(); ++k) {
    EXPECT_GE(e[k].x(2), min_z - 1e-9) << k;
    if (std::abs(e[k].x(2) - min_z) < 1e-9) on.insert(static_cast<int>(k));
  }
  return on;
}

Scenario BoundedScenario(MotionModel model, uint64_t seed) {
  Scenario s = MakeScenario(model, 40, seed);
  // At the unbounded filter's median height, so that the bound acts on part of the run.
  const SensorSuite sensors = LinearSensors();
  Ekf free(sensors, s.options);
  for (const Measurement& m : s.log) free.Add(m);
  std::vector<double> z;
  for (const StateEstimate& e : free.Filtered()) z.push_back(e.x(2));
  std::nth_element(z.begin(), z.begin() + z.size() / 2, z.end());
  s.options.height_bounds.min_z = z[z.size() / 2];
  return s;
}

TEST(HeightBounds, TheEkfProjectsOntoTheBoundItCrossed) {
  StateMatrix P(3, 3);
  P << 0.5, 0.1, 0.2, 0.1, 0.4, -0.15, 0.2, -0.15, 0.3;
  StateVector x(3);
  x << 3.0, 0.5, -1.2;
  HeightBounds b;
  b.min_z = -0.8;
  b.max_z = 0.9;
  StateVector inside = x;
  inside(2) = 0.1;
  EXPECT_FALSE(ApplyHeightBounds(b, &inside, P));
  EXPECT_EQ(inside(2), 0.1);
  StateVector projected = x;
  ASSERT_TRUE(ApplyHeightBounds(b, &projected, P));
  // The conditional mean of the other coordinates given z = -0.8.
  const Eigen::Vector2d expected = x.head<2>() + P.block<2, 1>(0, 2) / P(2, 2) * (b.min_z - x(2));
  EXPECT_NEAR((projected.head<2>() - expected).norm(), 0, 1e-12);
  EXPECT_EQ(projected(2), b.min_z);
  StateVector above = x;
  above(2) = 1.5;
  ASSERT_TRUE(ApplyHeightBounds(b, &above, P));
  EXPECT_EQ(above(2), b.max_z);
}

TEST_P(LinearGaussian, HeightBoundHoldsEveryEstimatorAboveTheFloor) {
  const Scenario s = BoundedScenario(GetParam(), 7);
  const double bound = s.options.height_bounds.min_z;
  const SensorSuite sensors = LinearSensors();
  Ekf ekf(sensors, s.options);
  for (const Measurement& m : s.log) ekf.Add(m);
  const std::set<int> ekf_on = OnTheBound(ekf.Filtered(), bound);
  ASSERT_GE(ekf_on.size(), 3u);
  // Each step: the unbounded update from the previous step's (projected) estimate, then the
  // projection: the estimate is the previous filter's plus this step's measurements.
  const auto& steps = ekf.steps();
  for (size_t k = 0; k < steps.size(); ++k) {
    StateVector x = steps[k].x_pred;
    StateMatrix P = steps[k].P_pred;
    for (const Measurement& m : steps[k].measurements) {
      Eigen::Vector2d h;
      Eigen::Matrix<double, 2, 3> A;
      sensors.For(m.sensor).Predict(x.head<3>(), &h, &A);
      Eigen::MatrixXd Hk = Eigen::MatrixXd::Zero(2, x.size());
      Hk.leftCols(3) = A;
      const Eigen::MatrixXd Kg =
          P * Hk.transpose() * (Hk * P * Hk.transpose() + m.covariance).inverse();
      x += Kg * (m.z - h);
      P = (StateMatrix::Identity(x.size(), x.size()) - Kg * Hk) * P;
    }
    ApplyHeightBounds(s.options.height_bounds, &x, P);
    EXPECT_NEAR((steps[k].x - x).norm(), 0, 1e-9) << k;
    EXPECT_NEAR((steps[k].P - P).norm(), 0, 1e-9) << k;
    if (k + 1 < steps.size()) {
      const StateMatrix F = s.options.motion.Transition(steps[k + 1].t - steps[k].t);
      EXPECT_NEAR((steps[k + 1].x_pred - F * x).norm(), 0, 1e-9) << k;
    }
  }

  // The batch smoother, by either solver, and the fixed-lag smoother longer than the run.
  std::vector<std::pair<std::string, std::vector<StateEstimate>>> smoothed;
  for (TrajectorySolver solver : {TrajectorySolver::kCeres, TrajectorySolver::kChain}) {
    TrajectorySolveOptions solve;
    solve.solver = solver;
    solve.max_iterations = 100;
    solve.function_tolerance = 1e-15;
    smoothed.emplace_back(
        std::string("batch, ") + TrajectorySolverName(solver),
        BatchSmooth(ekf.steps(), ekf.Filtered(), sensors, s.options, solve).estimates);
  }
  TrajectorySolveOptions solve = FixedLagSmoother::FastSolveOptions();
  solve.max_iterations = 100;
  FixedLagSmoother fl(sensors, s.options, 1e6, solve);
  for (const Measurement& m : s.log) fl.Add(m);
  fl.Finish();
  smoothed.emplace_back("fixed-lag", fl.lagged());
  for (const auto& [name, estimates] : smoothed) {
    const std::set<int> on = OnTheBound(estimates, bound);
    ASSERT_GE(on.size(), 2u) << name;
    const Dense d = DenseSolve(s, sensors, 1e9, SIZE_MAX, on, bound);
    ASSERT_EQ(estimates.size(), d.t.size()) << name;
    for (size_t k = 0; k < estimates.size(); ++k)
      ExpectState(estimates[k], d, static_cast<int>(k), 1e-6, name);
    // Held only where the bound binds: freeing any one of them would take it below.
    for (int k : on) {
      std::set<int> fewer = on;
      fewer.erase(k);
      const Dense freed = DenseSolve(s, sensors, 1e9, SIZE_MAX, fewer, bound);
      EXPECT_LT(freed.mean(s.options.motion.dim() * k + 2), bound + 1e-9) << name << " " << k;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Motion, LinearGaussian,
                         ::testing::Values(MotionModel::kRandomWalk,
                                           MotionModel::kConstantVelocity));

TEST(Estimators, OutOfOrderArrivalGivesTheInOrderEstimate) {
  const Scenario s = MakeScenario(MotionModel::kRandomWalk, 50, 7);
  const SensorSuite sensors = LinearSensors();
  std::vector<Measurement> shuffled = s.log;
  // Delay every third measurement's arrival by up to 0.5 s.
  for (size_t k = 0; k < shuffled.size(); ++k)
    shuffled[k].arrival_t = shuffled[k].t + (k % 3 == 1 ? 0.45 : 0.0);
  std::stable_sort(
      shuffled.begin(), shuffled.end(),
      [](const Measurement& a, const Measurement& b) { return a.arrival_t < b.arrival_t; });
  ASSERT_NE(shuffled[1].t, s.log[1].t);
  Ekf in_order(sensors, s.options), late(sensors, s.options);
  FixedLagSmoother fl_in(sensors, s.options, 1e6), fl_late(sensors, s.options, 1e6);
  for (const Measurement& m : s.log) {
    in_order.Add(m);
    fl_in.Add(m);
  }
  for (const Measurement& m : shuffled) {
    late.Add(m);
    fl_late.Add(m);
  }
  fl_in.Finish();
  fl_late.Finish();
  const auto a = in_order.Filtered(), b = late.Filtered();
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_NEAR((a[k].x - b[k].x).norm(), 0, 1e-9);
    EXPECT_NEAR((a[k].P - b[k].P).norm(), 0, 1e-9);
  }
  ASSERT_EQ(fl_in.lagged().size(), fl_late.lagged().size());
  for (size_t k = 0; k < fl_in.lagged().size(); ++k)
    EXPECT_NEAR((fl_in.lagged()[k].x - fl_late.lagged()[k].x).norm(), 0, 1e-6);
  EXPECT_EQ(late.counts().late_dropped, 0);
  // Beyond the history: dropped and counted.
  EstimatorOptions short_history = s.options;
  short_history.history_s = 0.1;
  Ekf strict(sensors, short_history);
  for (const Measurement& m : shuffled) strict.Add(m);
  EXPECT_GT(strict.counts().late_dropped, 5);
}

// Streaming (on_final): every step exactly as the unbounded filter ends with it, late
// arrivals included, the counts the same, and only the history's worth of steps held.
TEST(Estimators, StreamingEkfGivesTheSameStepsInBoundedMemory) {
  Scenario s = MakeScenario(MotionModel::kRandomWalk, 600, 11);
  for (size_t k = 0; k < s.log.size(); ++k)
    s.log[k].arrival_t = s.log[k].t + (k % 4 == 1 ? 0.7 : 0.0);
  std::stable_sort(s.log.begin(), s.log.end(), [](const Measurement& a, const Measurement& b) {
    return a.arrival_t < b.arrival_t;
  });
  s.options.history_s = 1.0;
  const SensorSuite sensors = LinearSensors();
  Ekf whole(sensors, s.options), streamed(sensors, s.options);
  std::vector<StateEstimate> out;
  streamed.on_final = [&](const StateEstimate& e) { out.push_back(e); };
  size_t most_held = 0;
  for (const Measurement& m : s.log) {
    whole.Add(m);
    streamed.Add(m);
    most_held = std::max(most_held, streamed.steps().size());
  }
  streamed.Finish();
  const auto all = whole.Filtered();
  ASSERT_EQ(out.size(), all.size());
  for (size_t k = 0; k < all.size(); ++k) {
    EXPECT_EQ(out[k].t, all[k].t);
    EXPECT_EQ(out[k].x, all[k].x) << k;
    EXPECT_EQ(out[k].P, all[k].P) << k;
  }
  const EstimatorCounts a = whole.counts(), b = streamed.counts();
  EXPECT_EQ(a.fused, b.fused);
  EXPECT_EQ(a.gated, b.gated);
  EXPECT_EQ(a.late_dropped, b.late_dropped);
  EXPECT_GT(all.size(), 400u);
  EXPECT_LT(most_held, 300u);  // the history (~8 steps) plus the batch dropped at once (256)
}

// The bound in chunks: filtering exact, smoothing from a lookahead never below the whole-run
// bound and, with a lookahead many correlation times long, equal to it.
TEST(Estimators, CramerRaoBoundStreamMatchesTheWholeRunBound) {
  const Scenario s = MakeScenario(MotionModel::kRandomWalk, 600, 12);
  const SensorSuite sensors = LinearSensors();
  auto truth = [](double) { return StateVector(Eigen::Vector3d(0.3, 0.1, -2)); };
  const CramerRaoBounds whole = ComputeCramerRaoBounds(s.log, truth, sensors, s.options);
  ASSERT_GT(whole.t.back(), 40.0);
  for (double lookahead : {0.2, 8.0}) {
    CramerRaoBoundStream stream(sensors, s.options, truth, lookahead);
    std::vector<double> t;
    std::vector<StateMatrix> filtering, smoothing;
    stream.on_bound = [&](double bt, const StateMatrix& f, const StateMatrix& sm) {
      t.push_back(bt);
      filtering.push_back(f);
      smoothing.push_back(sm);
    };
    for (const Measurement& m : s.log) stream.Add(m);
    stream.Finish();
    ASSERT_EQ(t, whole.t);
    double worst = 0;
    for (size_t k = 0; k < t.size(); ++k) {
      EXPECT_NEAR((filtering[k] - whole.filtering[k]).norm(), 0, 1e-9 * whole.filtering[k].norm());
      EXPECT_GE(smoothing[k].trace(), whole.smoothing[k].trace() * (1 - 1e-12)) << k;
      worst =
          std::max(worst, (smoothing[k] - whole.smoothing[k]).norm() / whole.smoothing[k].norm());
    }
    if (lookahead > 1) {
      EXPECT_LT(worst, 1e-9);
    } else {
      EXPECT_GT(worst, 1e-3);  // a lookahead too short shows: the test can tell them apart
    }
  }
}

TEST(Estimators, GatingRejectsInjectedOutliersAndNanIsNotFused) {
  Scenario s = MakeScenario(MotionModel::kRandomWalk, 200, 8);
  s.options.gate_probability = 0.9999;
  const SensorSuite sensors = LinearSensors();
  int injected = 0;
  for (size_t k = 20; k < s.log.size(); k += 25) {
    s.log[k].z += Eigen::Vector2d(6.0, -5.0);  // 20+ sigma
    ++injected;
  }
  Measurement bad = s.log[50];
  bad.z(0) = std::nan("");
  s.log.insert(s.log.begin() + 51, bad);
  Measurement inf = s.log[60];
  inf.covariance(1, 1) = std::numeric_limits<double>::infinity();
  s.log.insert(s.log.begin() + 61, inf);
  Ekf ekf(sensors, s.options);
  FixedLagSmoother fl(sensors, s.options, 1.0);
  for (const Measurement& m : s.log) {
    ekf.Add(m);
    fl.Add(m);
  }
  EXPECT_EQ(ekf.counts().gated, injected);
  EXPECT_EQ(ekf.counts().rejected, 2);
  EXPECT_EQ(fl.counts().gated, injected);
  EXPECT_EQ(fl.counts().rejected, 2);
  for (const auto& e : ekf.Filtered()) {
    EXPECT_TRUE(e.x.allFinite());
    EXPECT_GT(Eigen::MatrixXd(e.P).llt().info() == Eigen::Success, 0);
  }
}

// A measurement of `at` by sensor s at time t, exact, with a 0.1 m (or px) standard deviation.
Measurement ExactMeasurement(const SensorSuite& sensors, Sensor s, double t,
                             const Eigen::Vector3d& at) {
  Measurement m;
  m.t = m.arrival_t = t;
  m.sensor = s;
  Eigen::Matrix<double, 2, 3> H;
  sensors.For(s).Predict(at, &m.z, &H);
  m.covariance = 0.01 * Eigen::Matrix2d::Identity();
  return m;
}

// The default options, started at p, with a slow random walk.
EstimatorOptions SlowWalkFrom(const Eigen::Vector3d& p) {
  EstimatorOptions o;
  o.initial_position = p;
  o.motion.q = 0.05;
  return o;
}

// A camera latched onto a distractor at D agrees with the prior it is steered by; the sonar sees
// the person at B: 2 s of agreement at D, one stray sonar fix at B and agreement again, then 1 s
// of the camera at D and the sonar at B, 5 fixes a second.
struct DistractorCase {
  SensorSuite sensors = LinearSensors();
  Eigen::Vector3d D{3, 0, 0}, B{3, 2, 0}, C{3, -2, 0};
  Measurement Measure(Sensor s, double t, const Eigen::Vector3d& at) const {
    return ExactMeasurement(sensors, s, t, at);
  }
  std::vector<Measurement> Agreement() const {
    std::vector<Measurement> log;
    for (int k = 0; k < 100; ++k) {
      log.push_back(Measure(Sensor::kCamera, 0.02 * k, D));
      if (k % 10 == 5) log.push_back(Measure(Sensor::kSonar, 0.02 * k, D));
    }
    log.push_back(Measure(Sensor::kSonar, 2.01, B));
    log.push_back(Measure(Sensor::kCamera, 2.02, D));
    log.push_back(Measure(Sensor::kSonar, 2.03, D));
    return log;
  }
  // With `scattered`, the sonar's fixes alternate between B and its mirror C: no one place.
  std::vector<Measurement> Disagreement(bool scattered = false) const {
    std::vector<Measurement> log;
    for (int k = 0; k < 50; ++k) {
      const double t = 2.04 + 0.02 * k;
      log.push_back(Measure(Sensor::kCamera, t, D));
      if (k % 10 == 9) log.push_back(Measure(Sensor::kSonar, t, scattered && k % 20 == 9 ? C : B));
    }
    return log;
  }
  // |h_sonar(x) - z_sonar(B)|
  double SonarMiss(const Eigen::Vector3d& x) const {
    return (Measure(Sensor::kSonar, 0, x).z - Measure(Sensor::kSonar, 0, B).z).norm();
  }
  EstimatorOptions Options() const { return SlowWalkFrom(D); }
};

// Without a reset the sonar stays gated and the prior stays at D; with one, the prior follows the
// sonar once it has disagreed for 0.5 s, and a single stray fix resets nothing.
TEST(EkfSteeringFilter, RestartsOnTheIndependentSensorAfterItDisagreesForLong) {
  const DistractorCase c;
  EkfSteeringOptions o;
  o.ekf = c.Options();
  auto sonar_miss = [&](const EkfSteeringFilter& p, double t) {
    Eigen::Vector3d x;
    Eigen::Matrix3d P;
    EXPECT_TRUE(p.Predict(t, &x, &P));
    return c.SonarMiss(x);
  };
  for (double reset : {0.0, 0.5}) {
    o.reset_after_s = reset;
    EkfSteeringFilter p(c.sensors, o);
    for (const Measurement& m : c.Agreement()) p.Add(m);
    EXPECT_EQ(p.resets(), 0);
    for (const Measurement& m : c.Disagreement()) p.Add(m);
    if (reset == 0) {
      EXPECT_EQ(p.resets(), 0);
      EXPECT_GT(sonar_miss(p, 3.05), 0.5);
    } else {
      EXPECT_EQ(p.resets(), 1);
      // Restarted at the 4th gated fix (0.6 s after the first), taking that fix.
      EXPECT_LT(sonar_miss(p, 3.05), 0.1);
    }
  }
}

// The fixed-lag smoother's own safeguard, the same case: its window stays on the distractor
// without it and restarts on the sonar with it; every state is output once, in time order.
// Refused fixes that do not agree with each other (a blocked path's, an interferer's) restart
// nothing.
TEST(FixedLagSmoother, RestartsOnTheSonarAfterItDisagreesForLong) {
  const DistractorCase c;
  std::set<double> times;
  for (const auto& log : {c.Agreement(), c.Disagreement()})
    for (const Measurement& m : log) times.insert(m.t);
  for (double reset : {0.0, 0.5}) {
    FixedLagSmoother fl(c.sensors, c.Options(), 2.0);
    fl.set_reset_after_s(reset);
    for (const Measurement& m : c.Agreement()) fl.Add(m);
    EXPECT_EQ(fl.counts().restarts, 0);
    for (const Measurement& m : c.Disagreement()) fl.Add(m);
    fl.Finish();
    const Eigen::Vector3d head = fl.head().back().x.head<3>();
    if (reset == 0) {
      EXPECT_EQ(fl.counts().restarts, 0);
      EXPECT_GT(c.SonarMiss(head), 0.5);
      EXPECT_EQ(fl.counts().gated, 6);
    } else {
      EXPECT_EQ(fl.counts().restarts, 1);
      EXPECT_LT(c.SonarMiss(head), 0.1);
      // The stray fix, three before the restart; after it the camera's, on the distractor.
      EXPECT_GT(fl.counts().gated, 4);
    }
    const std::vector<StateEstimate>& out = fl.lagged();
    ASSERT_EQ(out.size(), times.size());
    for (size_t k = 1; k < out.size(); ++k) EXPECT_LT(out[k - 1].t, out[k].t) << k;
  }
  FixedLagSmoother scattered(c.sensors, c.Options(), 2.0);
  for (const auto& log : {c.Agreement(), c.Disagreement(true)})
    for (const Measurement& m : log) scattered.Add(m);
  EXPECT_EQ(scattered.counts().restarts, 0);
  EXPECT_EQ(scattered.counts().gated, 6);
}

// The paper's EKF with the same safeguard: on the distractor without it; with it, restarted on
// the sonar. RTS and the batch smoother given its steps begin a new chain at the restart: before
// it they are the smoothers of the steps before it alone, after it they follow the sonar. The
// estimators' runner builds them on the EKF without the restart instead. Scattered refused
// fixes restart nothing.
TEST(Ekf, RestartsOnTheSonarAndTheSmoothersBeginANewChainThere) {
  const DistractorCase c;
  const EstimatorOptions o = c.Options();
  for (double reset : {0.0, 0.5}) {
    Ekf ekf(c.sensors, o);
    ekf.set_reset_after_s(reset);
    for (const auto& log : {c.Agreement(), c.Disagreement()})
      for (const Measurement& m : log) ekf.Add(m);
    const std::vector<Ekf::Step>& steps = ekf.steps();
    std::vector<size_t> restarted;
    for (size_t k = 0; k < steps.size(); ++k)
      if (steps[k].restarted) restarted.push_back(k);
    if (reset == 0) {
      EXPECT_EQ(ekf.counts().restarts, 0);
      EXPECT_TRUE(restarted.empty());
      EXPECT_GT(c.SonarMiss(steps.back().x.head<3>()), 0.5);
      continue;
    }
    EXPECT_EQ(ekf.counts().restarts, 1);
    ASSERT_EQ(restarted.size(), 1u);
    const size_t r = restarted[0];
    ASSERT_GT(r, 1u);
    // Restarted at the 5th refused fix, taking that fix alone: the first only starts the
    // agreement, and 0.5 s must pass from the second.
    EXPECT_NEAR(steps[r].t, 2.04 + 0.02 * 49, 1e-12);
    ASSERT_EQ(steps[r].measurements.size(), 1u);
    EXPECT_EQ(steps[r].measurements[0].sensor, Sensor::kSonar);
    EXPECT_LT(c.SonarMiss(steps[r].x.head<3>()), 0.1);
    EXPECT_LT(c.SonarMiss(steps.back().x.head<3>()), 0.1);

    const std::vector<Ekf::Step> before(steps.begin(), steps.begin() + static_cast<long>(r));
    const std::vector<StateEstimate> rts = RtsSmooth(steps, o.motion, o.height_bounds);
    const std::vector<StateEstimate> rts_before = RtsSmooth(before, o.motion, o.height_bounds);
    const BatchResult batch = BatchSmooth(steps, rts, c.sensors, o);
    const BatchResult batch_before = BatchSmooth(before, rts_before, c.sensors, o);
    ASSERT_EQ(rts.size(), steps.size());
    ASSERT_EQ(batch.estimates.size(), steps.size());
    for (size_t k = 0; k < r; ++k) {
      EXPECT_LT((rts[k].x - rts_before[k].x).norm(), 1e-12) << k;
      EXPECT_LT((batch.estimates[k].x - batch_before.estimates[k].x).norm(), 1e-9) << k;
    }
    // The last state before the restart is the filter's own: nothing after reaches back.
    EXPECT_LT((rts[r - 1].x - steps[r - 1].x).norm(), 1e-12);
    EXPECT_GT(c.SonarMiss(rts[r - 1].x.head<3>()), 0.5);
    EXPECT_LT(c.SonarMiss(rts.back().x.head<3>()), 0.1);
    EXPECT_LT(c.SonarMiss(batch.estimates.back().x.head<3>()), 0.1);
    EXPECT_LT(c.SonarMiss(batch.estimates[r].x.head<3>()), 0.1);
  }
  // RunEstimators: the EKF restarts; RTS and batch are built on the EKF without the restart.
  std::vector<Measurement> log = c.Agreement();
  for (const Measurement& m : c.Disagreement()) log.push_back(m);
  EstimatorRunOptions ro;
  ro.estimator = o;
  ro.which = {EstimatorKind::kEkf, EstimatorKind::kRts, EstimatorKind::kBatch};
  const std::vector<EstimatorRun> runs = RunEstimators(log, c.sensors, ro);
  Ekf unrestarted(c.sensors, o);
  for (const Measurement& m : log) unrestarted.Add(m);
  const std::vector<StateEstimate> rts = RtsSmooth(unrestarted.steps(), o.motion, o.height_bounds);
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[0].name, "ekf");
  EXPECT_EQ(runs[0].counts.restarts, 1);
  EXPECT_LT(c.SonarMiss(runs[0].track.back().x.head<3>()), 0.1);
  EXPECT_EQ(runs[1].name, "rts");
  EXPECT_EQ(runs[1].counts.restarts, 0);
  ASSERT_EQ(runs[1].track.size(), rts.size());
  for (size_t k = 0; k < rts.size(); ++k) EXPECT_EQ(runs[1].track[k].x, rts[k].x) << k;
  EXPECT_EQ(runs[2].name, "batch");
  EXPECT_EQ(runs[2].counts.restarts, 0);

  Ekf scattered(c.sensors, o);
  scattered.set_reset_after_s(0.5);
  for (const auto& log : {c.Agreement(), c.Disagreement(true)})
    for (const Measurement& m : log) scattered.Add(m);
  EXPECT_EQ(scattered.counts().restarts, 0);
}

// The sonar's own model beside a camera held on a distractor at D: 2 s of agreement there, then
// the sonar finds the person nearer the array than D, or farther. A fix nearer than the
// estimate can be no reflection of a person at D, so two such in a row restart every estimator
// at once; a farther one may be an echo off something behind, and waits `reset_after_s`.
struct NearerFixCase {
  SensorSuite sensors{
      std::make_unique<ModelSensor<LinearProjection>>(LinearProjection{
          (Eigen::Matrix<double, 2, 3>() << 1, 0, 0, 0, 1, 0).finished(), Eigen::Vector2d::Zero()}),
      std::make_unique<SonarSensor>(SonarProjection{Eigen::Vector3d::Zero()})};
  Eigen::Vector3d D{5, 0, 0};
  Measurement Measure(Sensor s, double t, const Eigen::Vector3d& at) const {
    return ExactMeasurement(sensors, s, t, at);
  }
  // The person at `person` from 2.04 s, fixes every 0.2 s from 2.22 s to 3.02 s.
  std::vector<Measurement> Log(const Eigen::Vector3d& person) const {
    std::vector<Measurement> log;
    for (int k = 0; k < 150; ++k) {
      const double t = 0.02 * k + (k >= 100 ? 0.04 : 0);
      log.push_back(Measure(Sensor::kCamera, t, D));
      if (k % 10 == (k >= 100 ? 9 : 5))
        log.push_back(Measure(Sensor::kSonar, t, k >= 100 ? person : D));
    }
    return log;
  }
  EstimatorOptions Options() const { return SlowWalkFrom(D); }
};

// A restart after a lost track is centred on the fix's circle at the height the run began with,
// not at the parted estimate's, whose height went with it.
TEST(LocatedRestartOptions, RestartsAtTheStartsHeightOnTheFixesCircle) {
  const NearerFixCase c;
  EstimatorOptions o = c.Options();
  o.initial_position.z() = 0.2;
  const Eigen::Vector3d person(3, 0.5, 0.2);
  const Measurement fix = c.Measure(Sensor::kSonar, 1.0, person);
  const Eigen::Vector3d parted(5, 1.5, -0.8);
  const EstimatorOptions r = LocatedRestartOptions(o, c.sensors.For(Sensor::kSonar), fix, parted);
  EXPECT_LT((r.initial_position - person).norm(), 1e-9);
  EXPECT_EQ(r.initial_sigma_m, o.initial_sigma_m);
}

TEST(Ekf, ASonarFixNearerThanTheEstimateRestartsAtOnce) {
  const NearerFixCase c;
  const Eigen::Vector3d nearer(3, 0.5, 0), farther(7, 0.5, 0);
  for (const Eigen::Vector3d& person : {nearer, farther}) {
    SCOPED_TRACE(person.x());
    // The 2nd refused fix, or the 5th (the steering filter, which does not ask that refused
    // fixes agree, the 4th: 0.5 s after the first).
    const double expected_t = person == nearer ? 2.42 : 3.02;
    const double steer_expected_t = person == nearer ? 2.42 : 2.82;
    Ekf ekf(c.sensors, c.Options());
    ekf.set_reset_after_s(0.5);
    FixedLagSmoother fl(c.sensors, c.Options(), 2.0);
    fl.set_reset_after_s(0.5);
    EkfSteeringOptions so;
    so.ekf = c.Options();
    EkfSteeringFilter steer(c.sensors, so);
    double steer_reset_t = -1;
    for (const Measurement& m : c.Log(person)) {
      ekf.Add(m);
      fl.Add(m);
      steer.Add(m);
      if (steer_reset_t < 0 && steer.resets() > 0) steer_reset_t = m.t;
    }
    fl.Finish();
    EXPECT_EQ(ekf.counts().restarts, 1);
    EXPECT_EQ(fl.counts().restarts, 1);
    EXPECT_EQ(steer.resets(), 1);
    double ekf_t = -1;
    for (const Ekf::Step& st : ekf.steps())
      if (st.restarted) ekf_t = st.t;
    EXPECT_NEAR(ekf_t, expected_t, 1e-9);
    EXPECT_NEAR(steer_reset_t, steer_expected_t, 1e-9);
    // The smoother's head is at the person after the restart.
    for (const StateEstimate& e : fl.head()) {
      if (e.t <= expected_t + 1e-9) continue;
      EXPECT_LT((e.x.head<2>() - person.head<2>()).norm(), 0.3) << e.t;
    }
    EXPECT_LT((ekf.steps().back().x.head<2>() - person.head<2>()).norm(), 0.3);
  }
}

TEST(Estimators, CramerRaoBoundsOfALinearModelAreTheKalmanCovariances) {
  const Scenario s = MakeScenario(MotionModel::kRandomWalk, 40, 9);
  const SensorSuite sensors = LinearSensors();
  Ekf ekf(sensors, s.options);
  for (const Measurement& m : s.log) ekf.Add(m);
  const auto rts = RtsSmooth(ekf.steps(), s.options.motion);
  // For a linear model the bound does not depend on the truth.
  const CramerRaoBounds b = ComputeCramerRaoBounds(
      s.log, [](double) { return StateVector(Eigen::Vector3d(0.3, 0.1, -2)); }, sensors, s.options);
  ASSERT_EQ(b.t.size(), ekf.steps().size());
  for (size_t k = 0; k < b.t.size(); ++k) {
    EXPECT_NEAR((b.filtering[k] - ekf.steps()[k].P).norm(), 0, 1e-9);
    EXPECT_NEAR((b.smoothing[k] - rts[k].P).norm(), 0, 1e-9);
  }
}

}  // namespace
}  // namespace camsonar
