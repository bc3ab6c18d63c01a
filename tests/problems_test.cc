// The Ceres side of the estimators: every residual's Jacobian against numeric differentiation
// (ceres::GradientChecker), and the linearisation the covariances and the marginalisation come
// from against Ceres's own Jacobian of the cost it solves, robust loss included.
#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "models/camera_model.h"
#include "problems/motion_residuals.h"
#include "problems/sensor_models.h"
#include "problems/trajectory_problem.h"

namespace camsonar {
namespace {

CameraModel TestCamera() {
  CameraModel cam;
  cam.distortion = {0.08, -0.2, 0.001, -0.002, 0.05};
  SetForwardLookingExtrinsics(Eigen::Vector3d(0.1, 0.02, 1.1), 0.1, 0.05, &cam);
  return cam;
}

SonarArray TestArray() {
  SonarArray a;
  for (int i = 0; i < kNumReceivers; ++i)
    a.receivers[i] = Eigen::Vector3d(0.1, -0.3 + 0.2 * i, 0.05);
  return a;
}

// Probes `cost` at `parameters` (one block per entry) and expects agreement to `tolerance`.
void ExpectJacobiansMatch(const ceres::CostFunction& cost, std::vector<std::vector<double>> blocks,
                          double tolerance = 1e-7) {
  ceres::NumericDiffOptions numeric;
  const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
  ceres::GradientChecker checker(&cost, no_manifolds, numeric);
  std::vector<double*> parameters;
  for (auto& b : blocks) parameters.push_back(b.data());
  ceres::GradientChecker::ProbeResults results;
  EXPECT_TRUE(checker.Probe(parameters.data(), tolerance, &results)) << results.error_log;
}

Measurement MeasurementOf(Sensor s, const Eigen::Vector2d& z, const Eigen::Matrix2d& c) {
  Measurement m;
  m.sensor = s;
  m.z = z;
  m.covariance = c;
  return m;
}

TEST(Residuals, MeasurementResidualsMatchNumericDifferentiation) {
  const SensorSuite sensors = SensorSuite::FromModels(TestCamera(), TestArray());
  Eigen::Matrix2d c;
  c << 4.0, 0.7, 0.7, 2.5;
  const Measurement cam = MeasurementOf(Sensor::kCamera, Eigen::Vector2d(300, 210), c);
  const Measurement son = MeasurementOf(Sensor::kSonar, Eigen::Vector2d(3.1, 0.4), 0.01 * c / 4.0);
  for (int dim : {3, 6}) {
    for (const Measurement* m : {&cam, &son}) {
      std::unique_ptr<ceres::CostFunction> cost(sensors.For(m->sensor).Residual(*m, dim));
      std::vector<double> x = {3.2, 0.4, -0.2, 0.3, -0.1, 0.05};
      x.resize(dim);
      ExpectJacobiansMatch(*cost, {x});
    }
  }
}

TEST(Residuals, MotionAndPriorResidualsMatchNumericDifferentiation) {
  for (MotionModel model : {MotionModel::kRandomWalk, MotionModel::kConstantVelocity}) {
    MotionSpec motion;
    motion.model = model;
    motion.q = 0.3;
    const int d = motion.dim();
    std::vector<double> a = {3.0, 0.2, 0.1, 0.4, -0.3, 0.0}, b = {3.1, 0.25, 0.05, 0.35, -0.2, 0.1};
    a.resize(d);
    b.resize(d);
    std::unique_ptr<ceres::CostFunction> motion_cost(CreateMotionResidual(motion, 0.04));
    ExpectJacobiansMatch(*motion_cost, {a, b});
    Eigen::MatrixXd cov = Eigen::MatrixXd::Identity(d, d) * 0.2;
    cov(0, 1) = cov(1, 0) = 0.05;
    const Eigen::MatrixXd U = SqrtOfInformation(Eigen::MatrixXd(cov.inverse()));
    std::unique_ptr<ceres::CostFunction> prior_cost(
        CreatePriorResidual(Eigen::VectorXd::Constant(d, 0.5), U));
    ExpectJacobiansMatch(*prior_cost, {a});
  }
}

// The height's process noise is q * vertical_q_ratio, the other axes' q, in both models; the
// motion residual whitens by it.
TEST(MotionModel, VerticalRatioScalesOnlyTheHeightsNoise) {
  const double q = 0.3, r = 0.04, dt = 0.2;
  for (MotionModel model : {MotionModel::kRandomWalk, MotionModel::kConstantVelocity}) {
    MotionSpec motion;
    motion.model = model;
    motion.q = q;
    motion.vertical_q_ratio = r;
    const StateMatrix Q = motion.ProcessNoise(dt);
    const int d = motion.dim();
    ASSERT_EQ(Q.rows(), d);
    for (int i = 0; i < d; ++i)
      for (int j = 0; j < d; ++j) {
        const double axis_q = (i % 3 == 2) ? q * r : q;
        double want = 0;
        if (i % 3 == j % 3) {
          if (model == MotionModel::kRandomWalk)
            want = axis_q * dt;
          else if (i < 3 && j < 3)
            want = axis_q * dt * dt * dt / 3;
          else if (i >= 3 && j >= 3)
            want = axis_q * dt;
          else
            want = axis_q * dt * dt / 2;
        }
        EXPECT_NEAR(Q(i, j), want, 1e-15) << i << "," << j;
      }
    // A step of 0.1 m in height alone costs (0.1)^2 / (q r dt) with a random walk.
    if (model == MotionModel::kRandomWalk) {
      std::unique_ptr<ceres::CostFunction> cost(CreateMotionResidual(motion, dt));
      const double a[3] = {3, 0, 0}, b[3] = {3, 0, 0.1};
      const double* params[2] = {a, b};
      double res[3];
      ASSERT_TRUE(cost->Evaluate(params, res, nullptr));
      EXPECT_NEAR(res[0] * res[0] + res[1] * res[1] + res[2] * res[2], 0.01 / (q * r * dt), 1e-9);
    }
  }
}

// A short chain with camera and sonar measurements, one of them a gross outlier.
struct Chain {
  std::vector<TrajectoryState> states;
  GaussianPrior prior;
  MotionSpec motion;
};

Chain MakeChain(const SensorSuite& sensors) {
  Chain c;
  c.motion.q = 0.25;
  const Eigen::Vector3d start(3, 0.2, 0.1);
  c.prior = GaussianPrior::FromCovariance(StateVector(start), 0.25 * StateMatrix::Identity(3, 3));
  for (int k = 0; k < 6; ++k) {
    TrajectoryState s;
    s.t = 0.1 * k;
    const Eigen::Vector3d p = start + Eigen::Vector3d(0.05 * k, -0.03 * k, 0.01 * k);
    s.x = StateVector(p + Eigen::Vector3d(0.02, -0.01, 0.03));
    for (Sensor sensor : {Sensor::kCamera, Sensor::kSonar}) {
      Eigen::Vector2d z;
      sensors.For(sensor).Predict(p, &z, nullptr);
      const Eigen::Matrix2d cov =
          (sensor == Sensor::kCamera ? 9.0 : 0.0025) * Eigen::Matrix2d::Identity();
      if (k == 3 && sensor == Sensor::kSonar) z += Eigen::Vector2d(0.6, -0.5);  // outlier
      s.measurements.push_back(MeasurementOf(sensor, z, cov));
    }
    c.states.push_back(s);
  }
  return c;
}

// Ceres's gradient and Jacobian of the same cost SolveTrajectory builds.
void CeresLinearisation(Chain* c, const SensorSuite& sensors, const TrajectorySolveOptions& o,
                        Eigen::VectorXd* gradient, Eigen::MatrixXd* jtj,
                        double* cost_out = nullptr) {
  const std::unique_ptr<ceres::LossFunction> loss = MakeLoss(o);
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  std::vector<TrajectoryState>& s = c->states;
  problem.AddResidualBlock(CreatePriorResidual(c->prior.mean, c->prior.sqrt_information), nullptr,
                           s[0].x.data());
  for (size_t k = 0; k < s.size(); ++k) {
    if (k > 0)
      problem.AddResidualBlock(CreateMotionResidual(c->motion, s[k].t - s[k - 1].t), nullptr,
                               s[k - 1].x.data(), s[k].x.data());
    for (const Measurement& m : s[k].measurements)
      problem.AddResidualBlock(sensors.For(m.sensor).Residual(m, 3), loss.get(), s[k].x.data());
  }
  ceres::Problem::EvaluateOptions eo;
  for (TrajectoryState& st : s) eo.parameter_blocks.push_back(st.x.data());
  double cost;
  std::vector<double> g;
  ceres::CRSMatrix J;
  problem.Evaluate(eo, &cost, nullptr, &g, &J);
  *gradient = Eigen::Map<Eigen::VectorXd>(g.data(), g.size());
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(J.num_rows, J.num_cols);
  for (int r = 0; r < J.num_rows; ++r)
    for (int i = J.rows[r]; i < J.rows[r + 1]; ++i) dense(r, J.cols[i]) = J.values[i];
  *jtj = dense.transpose() * dense;
  if (cost_out) *cost_out = cost;
}

// Huber's rho'' is zero, so Ceres's corrected Jacobian is exactly sqrt(rho') J: gradient and
// information must agree with ours to rounding, with the loss on or off.
TEST(Linearisation, MatchesCeresOnTheRobustCost) {
  const SensorSuite sensors = SensorSuite::FromModels(TestCamera(), TestArray());
  for (RobustLoss l : {RobustLoss::kNone, RobustLoss::kHuber}) {
    TrajectorySolveOptions o;
    o.loss = l;
    Chain c = MakeChain(sensors);
    Eigen::VectorXd g;
    Eigen::MatrixXd jtj;
    double cost = 0;
    CeresLinearisation(&c, sensors, o, &g, &jtj, &cost);
    const ChainInformation info = LineariseTrajectory(c.states, c.prior, c.motion, sensors, o);
    EXPECT_NEAR(info.cost, cost, 1e-9 * cost);
    for (size_t k = 0; k < c.states.size(); ++k) {
      EXPECT_NEAR((info.gradient[k] - g.segment<3>(3 * k)).norm(), 0, 1e-8 * (1 + g.norm()));
      EXPECT_NEAR((info.diag[k] - jtj.block<3, 3>(3 * k, 3 * k)).norm(), 0, 1e-6 * jtj.norm());
      if (k + 1 < c.states.size()) {
        EXPECT_NEAR((info.upper[k] - jtj.block<3, 3>(3 * k, 3 * k + 3)).norm(), 0,
                    1e-6 * jtj.norm());
      }
    }
  }
}

// At the solution of the robust cost our gradient vanishes (it is the gradient of the cost
// solved), and the outlier's state is less certain than the Gaussian linearisation claims.
TEST(Linearisation, GradientVanishesAtTheRobustSolution) {
  const SensorSuite sensors = SensorSuite::FromModels(TestCamera(), TestArray());
  TrajectorySolveOptions o;
  o.loss = RobustLoss::kCauchy;
  o.max_iterations = 100;
  o.function_tolerance = 1e-16;
  Chain c = MakeChain(sensors);
  const TrajectorySolveSummary summary = SolveTrajectory(&c.states, c.prior, c.motion, sensors, o);
  ASSERT_TRUE(summary.converged);
  const ChainInformation robust = LineariseTrajectory(c.states, c.prior, c.motion, sensors, o);
  for (size_t k = 0; k < c.states.size(); ++k) EXPECT_LT(robust.gradient[k].norm(), 1e-6) << k;
  const ChainInformation gaussian = LineariseTrajectory(c.states, c.prior, c.motion, sensors);
  const auto cov_robust = MarginalCovariances(robust);
  const auto cov_gaussian = MarginalCovariances(gaussian);
  EXPECT_GT(cov_robust[3].trace(), 1.05 * cov_gaussian[3].trace());
}

// The chain solver (Gauss-Newton on the block-tridiagonal system) and Ceres minimise the same
// cost: from the same start, with and without a robust loss (the outlier in the chain), they
// reach the same states and the same cost.
TEST(ChainSolver, ReachesTheSolutionCeresReaches) {
  const SensorSuite sensors = SensorSuite::FromModels(TestCamera(), TestArray());
  for (RobustLoss l : {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy}) {
    TrajectorySolveOptions o;
    o.loss = l;
    o.max_iterations = 100;
    o.function_tolerance = 1e-15;
    Chain a = MakeChain(sensors), b = a;
    const TrajectorySolveSummary ceres = SolveTrajectory(&a.states, a.prior, a.motion, sensors, o);
    o.solver = TrajectorySolver::kChain;
    ChainInformation at;
    const TrajectorySolveSummary chain =
        SolveTrajectory(&b.states, b.prior, b.motion, sensors, o, &at);
    EXPECT_TRUE(chain.converged) << RobustLossName(l);
    EXPECT_NEAR(chain.final_cost, ceres.final_cost, 1e-9 * ceres.final_cost) << RobustLossName(l);
    EXPECT_NEAR(at.cost, chain.final_cost, 1e-12 * chain.final_cost);
    for (size_t k = 0; k < a.states.size(); ++k)
      EXPECT_LT((a.states[k].x - b.states[k].x).norm(), 1e-6) << RobustLossName(l) << " " << k;
  }
}

// Held to height bounds that cut through the chain (the true heights rise 0.10 -> 0.15 m; the
// floor put at 0.125), Ceres's bounded trust region and the chain solver's projected
// Gauss-Newton reach the same states, every height within the range and some on the bound.
TEST(ChainSolver, ReachesTheSolutionCeresReachesWithinHeightBounds) {
  const SensorSuite sensors = SensorSuite::FromModels(TestCamera(), TestArray());
  TrajectorySolveOptions o;
  o.max_iterations = 100;
  o.function_tolerance = 1e-15;
  o.height_bounds.min_z = 0.125;
  Chain a = MakeChain(sensors), b = a, free = a;
  TrajectorySolveOptions unbounded = o;
  unbounded.height_bounds = HeightBounds();
  SolveTrajectory(&free.states, free.prior, free.motion, sensors, unbounded);
  int below = 0;
  for (const TrajectoryState& st : free.states) below += st.x(2) < o.height_bounds.min_z;
  ASSERT_GE(below, 2);
  const TrajectorySolveSummary ceres = SolveTrajectory(&a.states, a.prior, a.motion, sensors, o);
  o.solver = TrajectorySolver::kChain;
  const TrajectorySolveSummary chain = SolveTrajectory(&b.states, b.prior, b.motion, sensors, o);
  EXPECT_TRUE(chain.converged);
  EXPECT_NEAR(chain.final_cost, ceres.final_cost, 1e-9 * ceres.final_cost);
  EXPECT_GT(ceres.final_cost, 0);
  int on_bound = 0;
  for (size_t k = 0; k < a.states.size(); ++k) {
    EXPECT_LT((a.states[k].x - b.states[k].x).norm(), 1e-6) << k;
    EXPECT_GE(b.states[k].x(2), o.height_bounds.min_z) << k;
    EXPECT_GE(a.states[k].x(2), o.height_bounds.min_z - 1e-12) << k;
    on_bound += b.states[k].x(2) == o.height_bounds.min_z;
  }
  EXPECT_GE(on_bound, 1);
}

TEST(HeightBounds, ClampOutsideAndBlocks) {
  HeightBounds b;
  EXPECT_FALSE(b.active());
  EXPECT_FALSE(b.Outside(-1e9));
  b.min_z = -0.6;
  b.max_z = 0.9;
  EXPECT_TRUE(b.active());
  EXPECT_EQ(b.Clamp(-1.0), -0.6);
  EXPECT_EQ(b.Clamp(1.3), 0.9);
  EXPECT_EQ(b.Clamp(0.1), 0.1);
  EXPECT_TRUE(b.Outside(-0.7) && b.Outside(1.0) && !b.Outside(0.0));
  EXPECT_TRUE(b.Blocks(-0.6, 1.0));    // on the floor, the step would go down
  EXPECT_FALSE(b.Blocks(-0.6, -1.0));  // on the floor, the step goes up
  EXPECT_TRUE(b.Blocks(0.9, -1.0));
  EXPECT_FALSE(b.Blocks(0.1, 1.0));
}

// Started far off (1 m in depth for the camera's nonlinear model), the backtracking step still
// lowers the cost every iteration and ends where Ceres does.
TEST(ChainSolver, ConvergesFromAFarStart) {
  const SensorSuite sensors = SensorSuite::FromModels(TestCamera(), TestArray());
  TrajectorySolveOptions o;
  o.max_iterations = 100;
  o.function_tolerance = 1e-15;
  Chain a = MakeChain(sensors);
  for (TrajectoryState& s : a.states) s.x(0) += 1.0;
  Chain b = a;
  const TrajectorySolveSummary ceres = SolveTrajectory(&a.states, a.prior, a.motion, sensors, o);
  o.solver = TrajectorySolver::kChain;
  const double start_cost = LineariseTrajectory(b.states, b.prior, b.motion, sensors, o).cost;
  const TrajectorySolveSummary chain = SolveTrajectory(&b.states, b.prior, b.motion, sensors, o);
  EXPECT_GT(start_cost, 20 * chain.final_cost);
  EXPECT_NEAR(chain.final_cost, ceres.final_cost, 1e-9 * ceres.final_cost);
  for (size_t k = 0; k < a.states.size(); ++k)
    EXPECT_LT((a.states[k].x - b.states[k].x).norm(), 1e-6) << k;
}

// A prior pulling a state through the camera centre: a Gauss-Newton step there would leave the
// camera's residual undefined and, with it gone, lower the cost. Both solvers refuse such a step
// (Ceres because the residual cannot be evaluated): the state stays in front of the camera with
// every measurement defined, where the camera's bearing and the prior balance.
TEST(ChainSolver, RefusesAStepBehindTheCamera) {
  const SensorSuite sensors = SensorSuite::FromModels(TestCamera(), TestArray());
  const Eigen::Vector3d person(1.5, 0.1, 0.5);
  Eigen::Vector2d z;
  ASSERT_TRUE(sensors.For(Sensor::kCamera).Predict(person, &z, nullptr));
  for (TrajectorySolver solver : {TrajectorySolver::kCeres, TrajectorySolver::kChain}) {
    TrajectorySolveOptions o;
    o.solver = solver;
    o.max_iterations = 50;
    const GaussianPrior prior = GaussianPrior::FromCovariance(
        StateVector(Eigen::Vector3d(-2.0, 0.1, 0.5)), 0.5 * StateMatrix::Identity(3, 3));
    TrajectoryState s;
    s.x = StateVector(person);
    s.measurements.push_back(MeasurementOf(Sensor::kCamera, z, 100 * Eigen::Matrix2d::Identity()));
    std::vector<TrajectoryState> states = {s};
    MotionSpec motion;
    ChainInformation at;
    SolveTrajectory(&states, prior, motion, sensors, o, &at);
    EXPECT_EQ(at.undefined, 0) << TrajectorySolverName(solver);
    const Eigen::Vector3d in_camera =
        RobotToCamera(TestCamera(), Eigen::Vector3d(states[0].x.head<3>()));
    EXPECT_GT(in_camera.z(), kMinProjectionDepthM) << TrajectorySolverName(solver);
    EXPECT_LT(states[0].x(0), person.x()) << TrajectorySolverName(solver);  // the prior pulled it
  }
}

// The sonar's Locate: the point its measurement gives at the height asked, in front of the array;
// at the array's height where the range does not reach that height.
TEST(SonarSensor, LocatesInFrontOfTheArrayAtTheHeightAsked) {
  const SensorSuite sensors = SensorSuite::FromModels(TestCamera(), TestArray());
  const SensorModel& sonar = sensors.For(Sensor::kSonar);
  const Eigen::Vector3d person(2.5, -0.4, 0.6);
  Eigen::Vector2d z;
  ASSERT_TRUE(sonar.Predict(person, &z, nullptr));
  const Measurement m = MeasurementOf(Sensor::kSonar, z, 0.01 * Eigen::Matrix2d::Identity());
  Eigen::Vector3d p;
  // Near the mirror image behind the array, at the person's height: the person.
  ASSERT_TRUE(sonar.Locate(m, Eigen::Vector3d(-2.5, 0.3, 0.6), &p));
  EXPECT_LT((p - person).norm(), 1e-9);
  // Asked for a height the range cannot reach: on the circle at the array's height.
  ASSERT_TRUE(sonar.Locate(m, Eigen::Vector3d(0, 0, 9), &p));
  Eigen::Vector2d h;
  ASSERT_TRUE(sonar.Predict(p, &h, nullptr));
  EXPECT_LT((h - z).norm(), 1e-9);
  EXPECT_NEAR(p.z(), TestArray().Origin().z(), 1e-12);
  EXPECT_GT(p.x(), TestArray().Origin().x());
  EXPECT_FALSE(sensors.For(Sensor::kCamera).Locate(m, person, &p));
}

// A sonar fix nearer the array than a position rules that position out (no reflection brings a
// fix nearer than the person); a farther one does not (it may be an echo of a person there),
// nor one within three of its standard deviations; a camera's pixel rules out nothing.
TEST(SonarSensor, RulesOutOnlyWhatNoReflectionCanExplain) {
  const SensorSuite sensors = SensorSuite::FromModels(TestCamera(), TestArray());
  const SensorModel& sonar = sensors.For(Sensor::kSonar);
  const Eigen::Vector3d o = TestArray().Origin();
  const Eigen::Vector3d person = o + Eigen::Vector3d(2.0, 0.5, 0.2);
  Eigen::Vector2d z;
  ASSERT_TRUE(sonar.Predict(person, &z, nullptr));
  const Measurement fix = MeasurementOf(Sensor::kSonar, z, 0.01 * Eigen::Matrix2d::Identity());
  const double d = (person - o).norm();  // the fix's distance from the array's centre
  const Eigen::Vector3d away = (person - o) / d;
  // 3 sd along the line is 0.3 m.
  EXPECT_TRUE(sonar.RulesOut(fix, o + away * (d + 0.31)));
  EXPECT_FALSE(sonar.RulesOut(fix, o + away * (d + 0.29)));
  EXPECT_FALSE(sonar.RulesOut(fix, o + away * (d - 1.0)));  // farther: perhaps an echo
  EXPECT_FALSE(sonar.RulesOut(fix, person));
  // Elsewhere at the same distance from the array: not ruled out, however far apart.
  EXPECT_FALSE(sonar.RulesOut(fix, o + Eigen::Vector3d(0.6, -1.8, 0.2).normalized() * d));
  // Behind that, ruled out.
  EXPECT_TRUE(sonar.RulesOut(fix, o + Eigen::Vector3d(0.6, -1.8, 0.2).normalized() * (d + 1)));
  Measurement wide = fix;
  wide.covariance = Eigen::Matrix2d::Identity();
  EXPECT_FALSE(sonar.RulesOut(wide, o + away * (d + 2.9)));
  EXPECT_TRUE(sonar.RulesOut(wide, o + away * (d + 3.1)));
  Eigen::Vector2d pixel;
  ASSERT_TRUE(sensors.For(Sensor::kCamera).Predict(person, &pixel, nullptr));
  const Measurement seen = MeasurementOf(Sensor::kCamera, pixel, Eigen::Matrix2d::Identity());
  EXPECT_FALSE(sensors.For(Sensor::kCamera).RulesOut(seen, o + away * (d + 3)));
}

}  // namespace
}  // namespace camsonar
