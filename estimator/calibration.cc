#include "estimator/calibration.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>

#include "models/box_model.h"
#include "problems/calibration_residuals.h"
#include "problems/motion_residuals.h"
#include "problems/sensor_models.h"

namespace camsonar {

const char* CalibrationParameterName(int i) {
  static const char* names[kNumCalibrationParameters] = {
      "rotation_x",     "rotation_y",     "rotation_z",    "translation_x",    "translation_y",
      "translation_z",  "time_offset",    "log_q",         "log_camera_scale", "log_sonar_scale",
      "sonar_origin_x", "sonar_origin_y", "sonar_origin_z"};
  return names[i];
}

CalibrationVector CalibrationVectorOf(const RunConfig& config, const Eigen::Matrix3d& R,
                                      const Eigen::Vector3d& t, double time_offset_s, double q,
                                      double camera_scale, double sonar_scale,
                                      const std::array<Eigen::Vector3d, kNumReceivers>* receivers) {
  CalibrationVector v;
  // R = Exp(omega) R0: omega = Log(R R0^T).
  const Eigen::Matrix<double, 3, 3, Eigen::ColMajor> E = R * config.camera.R_cam_robot.transpose();
  Eigen::Vector3d omega;
  ceres::RotationMatrixToAngleAxis(E.data(), omega.data());
  v.segment<3>(kRotX) = omega;
  v.segment<3>(kTransX) = t - E * config.camera.t_cam_robot;
  v(kTimeOffset) = time_offset_s;
  v(kLogQ) = std::log(q);
  v(kLogCameraScale) = std::log(camera_scale);
  v(kLogSonarScale) = std::log(sonar_scale);
  SonarArray true_sonar = config.sonar;
  if (receivers) true_sonar.receivers = *receivers;
  v.segment<3>(kSonarOriginX) = true_sonar.Origin() - config.sonar.Origin();
  return v;
}

namespace {

constexpr double kLog2Pi = 1.8378770664093453;
// Innovations beyond this squared distance (2 dof, probability 1e-6) are not fused, and add the
// threshold's cost, which keeps the likelihood continuous in the parameters.
constexpr double kGate = 27.63;

struct Innovation {
  Eigen::Vector2d nu = Eigen::Vector2d::Zero();
  Eigen::Matrix2d S = Eigen::Matrix2d::Identity();
  bool used = false;
};

struct Context {
  const RunConfig& config;
  const CalibrationOptions& options;
  std::vector<Measurement> camera, sonar;  // each sorted by time
  std::vector<TruthSample> truth;
  std::optional<InitialBoxAnchor> anchor;
  mutable int evaluations = 0;
};

// v with the translation across the optical axis the anchor implies, where there is one.
CalibrationVector Anchored(const Context& c, CalibrationVector v) {
  if (c.anchor) AnchorTranslation(*c.anchor, v.data() + kRotX, v.data() + kTransX);
  return v;
}

// d(derived translation x, y) / d(v(i)) for each i in `params`, by central differences.
Eigen::MatrixXd AnchorJacobian(const Context& c, const CalibrationVector& v,
                               const std::vector<int>& params) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(2, params.size());
  for (size_t a = 0; a < params.size(); ++a) {
    CalibrationVector vp = v, vm = v;
    vp(params[a]) += 1e-6;
    vm(params[a]) -= 1e-6;
    J.col(a) = (Anchored(c, vp).segment<2>(kTransX) - Anchored(c, vm).segment<2>(kTransX)) / 2e-6;
  }
  return J;
}

Eigen::Vector3d SonarOriginOf(const Context& c, const CalibrationVector& v) {
  return c.config.sonar.Origin() + v.segment<3>(kSonarOriginX);
}

CameraModel CameraOf(const Context& c, const CalibrationVector& v) {
  const CalibrationVector a = Anchored(c, v);
  CameraModel cam = c.config.camera;
  CorrectedExtrinsics(c.config.camera, a.segment<3>(kRotX), a.segment<3>(kTransX), &cam.R_cam_robot,
                      &cam.t_cam_robot);
  return cam;
}

// The measurements at the parameters' clock and noise, merged in time order; `ids`, when given,
// says which measurement each is (camera i: i, sonar j: cameras + j), so that innovations under
// different offsets, which may order them differently, are compared measurement by measurement.
// With `order` given, the measurements are taken in that order (ids as above) instead.
std::vector<Measurement> Events(const Context& c, const CalibrationVector& v,
                                std::vector<size_t>* ids = nullptr,
                                const std::vector<size_t>* order = nullptr) {
  const double d = v(kTimeOffset), sc = std::exp(v(kLogCameraScale)),
               su = std::exp(v(kLogSonarScale));
  std::vector<Measurement> out;
  out.reserve(c.camera.size() + c.sonar.size());
  auto push = [&](size_t id) {
    if (ids) ids->push_back(id);
    Measurement m = id < c.camera.size() ? c.camera[id] : c.sonar[id - c.camera.size()];
    if (m.sensor == Sensor::kCamera) {
      m.t -= d;
      m.covariance *= sc;
    } else {
      m.covariance *= su;
    }
    out.push_back(m);
  };
  if (order) {
    for (size_t id : *order) push(id);
    return out;
  }
  size_t i = 0, j = 0;
  while (i < c.camera.size() || j < c.sonar.size()) {
    const bool take_camera =
        j >= c.sonar.size() || (i < c.camera.size() && c.camera[i].t - d <= c.sonar[j].t);
    push(take_camera ? i++ : c.camera.size() + j++);
  }
  return out;
}

// The filter's discrete decisions at one point: the order in which it fused the measurements and
// which of them passed the gate. The likelihood is not smooth across them (a measurement that
// crosses the gate changes every state after it; an offset that re-orders a camera and a sonar
// measurement changes both innovations), so its derivatives are taken with them held: those of
// the smooth piece the parameters lie on. Central differences across a decision would otherwise
// read a jump as a slope and report an information without bound.
struct Association {
  std::vector<size_t> order;
  std::vector<char> fused;  // by id
};

Eigen::Vector3d TruthAt(const std::vector<TruthSample>& s, double t) {
  auto it = std::lower_bound(s.begin(), s.end(), t,
                             [](const TruthSample& a, double x) { return a.t < x; });
  if (it == s.begin()) return s.front().position;
  if (it == s.end()) return s.back().position;
  const TruthSample& b = *it;
  const TruthSample& a = *(it - 1);
  const double w = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0;
  return (1 - w) * a.position + w * b.position;
}

// The log-likelihood of the measurements with the trajectory marginalised: the EKF's
// innovations (or, with the truth, the measurements about the true positions and the truth's
// own increments for q). Optionally each measurement's innovation and the filtered states.
// With `held`, the order and the gate's decisions are `held`'s; with `association`, those made
// are returned.
double LogLikelihood(const Context& c, const CalibrationVector& v,
                     std::vector<Innovation>* innovations = nullptr,
                     std::vector<std::pair<double, StateVector>>* filtered = nullptr,
                     double* nees = nullptr, const Association* held = nullptr,
                     Association* association = nullptr) {
  ++c.evaluations;
  std::vector<size_t> ids;
  const std::vector<Measurement> events = Events(c, v, &ids, held ? &held->order : nullptr);
  if (association) {
    association->order = ids;
    association->fused.assign(ids.size(), 0);
  }
  const CameraModel cam = CameraOf(c, v);
  const CameraProjection camera{cam};
  const SonarProjection sonar{SonarOriginOf(c, v)};
  MotionSpec motion = c.options.estimator.motion;
  motion.q = std::exp(v(kLogQ));
  if (innovations) innovations->assign(events.size(), Innovation());
  double L = 0;
  auto add = [&](size_t k, const Eigen::Vector2d& nu, const Eigen::Matrix2d& S) {
    const Eigen::LLT<Eigen::Matrix2d> llt(S);
    const double d2 = nu.dot(llt.solve(nu));
    const double logdet = 2 * std::log(llt.matrixL()(0, 0) * llt.matrixL()(1, 1));
    const bool fuse = held ? held->fused[ids[k]] != 0 : d2 < kGate;
    L += -0.5 * ((fuse ? d2 : kGate) + logdet + 2 * kLog2Pi);
    if (innovations) (*innovations)[ids[k]] = {nu, S, fuse};
    if (association) association->fused[ids[k]] = fuse;
    return fuse;
  };
  auto predict = [&](const Measurement& m, const Eigen::Vector3d& p, Eigen::Vector2d* z,
                     Eigen::Matrix<double, 2, 3>* H) {
    return m.sensor == Sensor::kCamera ? EvaluateWithJacobian(camera, p, z, H)
                                       : EvaluateWithJacobian(sonar, p, z, H);
  };
  if (c.options.use_truth) {
    for (size_t k = 0; k < events.size(); ++k) {
      Eigen::Vector2d z;
      Eigen::Matrix<double, 2, 3> H;
      if (!predict(events[k], TruthAt(c.truth, events[k].t), &z, &H)) continue;
      add(k, events[k].z - z, events[k].covariance);
    }
    // The truth's increments: a random walk's ML q (not used with constant velocity, whose
    // velocity the truth does not give).
    if (motion.model == MotionModel::kRandomWalk) {
      for (size_t k = 1; k < c.truth.size(); ++k) {
        const double dt = c.truth[k].t - c.truth[k - 1].t;
        if (!(dt > 0)) continue;
        const Eigen::Vector3d var = motion.AxisNoise() * dt;
        const Eigen::Vector3d d = c.truth[k].position - c.truth[k - 1].position;
        L += -0.5 *
             ((d.array().square() / var.array()).sum() + var.array().log().sum() + 3 * kLog2Pi);
      }
    }
    return L;
  }
  const int n = motion.dim();
  EstimatorOptions eo = c.options.estimator;
  eo.initial_position = c.config.initial_position;
  StateVector x = InitialState(eo);
  StateMatrix P = InitialCovariance(eo);
  double t_prev = events.empty() ? 0 : events.front().t;
  double nees_sum = 0;
  long nees_n = 0;
  for (size_t k = 0; k < events.size(); ++k) {
    const Measurement& m = events[k];
    const double dt = std::max(0.0, m.t - t_prev);
    if (dt > 0) {
      const StateMatrix F = motion.Transition(dt);
      x = F * x;
      P = F * P * F.transpose() + motion.ProcessNoise(dt);
      t_prev = m.t;
    }
    Eigen::Vector2d z;
    Eigen::Matrix<double, 2, 3> H3;
    if (!predict(m, x.head<3>(), &z, &H3)) continue;
    Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, 6> H = Eigen::MatrixXd::Zero(2, n);
    H.leftCols<3>() = H3;
    const Eigen::Matrix2d S = H * P * H.transpose() + m.covariance;
    const Eigen::Vector2d nu = m.z - z;
    if (!add(k, nu, S)) continue;
    const Eigen::Matrix<double, Eigen::Dynamic, 2, 0, 6, 2> K = P * H.transpose() * S.inverse();
    x += K * nu;
    const StateMatrix I_KH = StateMatrix::Identity(n, n) - K * H;
    P = I_KH * P * I_KH.transpose() + K * m.covariance * K.transpose();
    if (nees && !c.truth.empty()) {  // against the truth: the filter's consistency
      const Eigen::Vector3d e = x.head<3>() - TruthAt(c.truth, m.t);
      const Eigen::Matrix3d Pp = P.topLeftCorner<3, 3>();
      nees_sum += e.dot(Pp.ldlt().solve(e));
      ++nees_n;
    }
    if (filtered) {
      if (!filtered->empty() && filtered->back().first == m.t)
        filtered->back().second = x;
      else
        filtered->emplace_back(m.t, x);
    }
  }
  if (nees) *nees = nees_n > 0 ? nees_sum / nees_n : std::nan("");
  return L;
}

// The factor on the logged camera covariance that makes the EKF (with v's other parameters and
// the motion model's own q) consistent against the truth, its NEES equal to 3: bisection on
// the factor's logarithm over [1/150, 150].
double ConsistentCameraScale(const Context& c, CalibrationVector v, double q) {
  CalibrationOptions o = c.options;
  o.use_truth = false;
  const Context run{c.config, o, c.camera, c.sonar, c.truth, c.anchor};
  v(kLogQ) = std::log(q);
  auto nees_at = [&](double log_scale) {
    v(kLogCameraScale) = log_scale;
    double nees = 0;
    LogLikelihood(run, v, nullptr, nullptr, &nees);
    return nees;
  };
  double lo = -5, hi = 5;
  if (!(nees_at(lo) > 3) || !(nees_at(hi) < 3)) return std::nan("");
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (lo + hi);
    (nees_at(mid) > 3 ? lo : hi) = mid;
  }
  return std::exp(0.5 * (lo + hi));
}

// The Fisher information of the innovations (expected, Gaussian) and the gradient of the
// log-likelihood, over the parameters in `free`: per measurement dnu^T S^-1 dnu +
// 1/2 tr(S^-1 dS S^-1 dS), and -nu^T S^-1 dnu + 1/2 nu^T S^-1 dS S^-1 nu - 1/2 tr(S^-1 dS),
// the innovations' derivatives by central differences (two filter runs per parameter). With the
// truth, q's part is analytic (the truth's increments).
struct Sensitivity {
  Eigen::MatrixXd information;
  Eigen::VectorXd gradient;
  // Each measurement's (and, with the truth, each increment's) contribution to the gradient, in
  // time order: what the sandwich covariance below needs.
  std::vector<std::pair<double, Eigen::VectorXd>> scores;
};
// `hold`: the differences keep the filter's decisions at v (Association): what the reported
// uncertainty and the bound use. The search (Score) takes its steps from differences that do
// not: with the decisions held it climbs past the likelihood's steps along the camera pitch's
// trade with the pod's height (docs/calibration.md, "Derivatives").
Sensitivity Sensitivities(const Context& c, const CalibrationVector& v,
                          const std::vector<int>& free, bool hold) {
  static const double step[kNumCalibrationParameters] = {1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4, 1e-4,
                                                         1e-3, 1e-3, 1e-3, 1e-4, 1e-4, 1e-4};
  std::vector<Innovation> base;
  Association held;
  LogLikelihood(c, v, &base, nullptr, nullptr, nullptr, hold ? &held : nullptr);
  const size_t N = base.size();
  const size_t n = free.size();
  std::vector<std::vector<Eigen::Vector2d>> dnu(
      n, std::vector<Eigen::Vector2d>(N, Eigen::Vector2d::Zero()));
  std::vector<std::vector<Eigen::Matrix2d>> dS(
      n, std::vector<Eigen::Matrix2d>(N, Eigen::Matrix2d::Zero()));
  const bool truth_q =
      c.options.use_truth && c.options.estimator.motion.model == MotionModel::kRandomWalk;
  for (size_t a = 0; a < n; ++a) {
    const int i = free[a];
    if (c.options.use_truth && i == kLogQ) continue;
    CalibrationVector vp = v, vm = v;
    vp(i) += step[i];
    vm(i) -= step[i];
    std::vector<Innovation> ip, im;
    LogLikelihood(c, vp, &ip, nullptr, nullptr, hold ? &held : nullptr);
    LogLikelihood(c, vm, &im, nullptr, nullptr, hold ? &held : nullptr);
    for (size_t k = 0; k < N; ++k) {
      dnu[a][k] = (ip[k].nu - im[k].nu) / (2 * step[i]);
      dS[a][k] = (ip[k].S - im[k].S) / (2 * step[i]);
    }
  }
  Sensitivity out{Eigen::MatrixXd::Zero(n, n), Eigen::VectorXd::Zero(n), {}};
  const double offset = v(kTimeOffset);
  for (size_t k = 0; k < N; ++k) {
    if (!base[k].used) continue;
    const Eigen::Matrix2d Si = base[k].S.inverse();
    const Eigen::Vector2d Sinu = Si * base[k].nu;
    const bool camera = k < c.camera.size();
    out.scores.emplace_back(camera ? c.camera[k].t - offset : c.sonar[k - c.camera.size()].t,
                            Eigen::VectorXd::Zero(n));
    for (size_t a = 0; a < n; ++a) {
      const Eigen::Matrix2d A = Si * dS[a][k];
      const Eigen::Vector2d Sn = Si * dnu[a][k];
      const double g = -Sinu.dot(dnu[a][k]) + 0.5 * Sinu.dot(dS[a][k] * Sinu) - 0.5 * A.trace();
      out.gradient(a) += g;
      out.scores.back().second(a) = g;
      for (size_t b = a; b < n; ++b) {
        const double f = dnu[b][k].dot(Sn) + 0.5 * (A * Si * dS[b][k]).trace();
        out.information(a, b) += f;
        if (b != a) out.information(b, a) += f;
      }
    }
  }
  if (truth_q) {
    const double q = std::exp(v(kLogQ));
    for (size_t a = 0; a < n; ++a) {
      if (free[a] != kLogQ) continue;
      for (size_t k = 1; k < c.truth.size(); ++k) {
        const double dt = c.truth[k].t - c.truth[k - 1].t;
        if (!(dt > 0)) continue;
        out.information(a, a) += 1.5;
        const double g =
            0.5 * ((c.truth[k].position - c.truth[k - 1].position).squaredNorm() / (q * dt) - 3);
        out.gradient(a) += g;
        out.scores.emplace_back(c.truth[k].t, Eigen::VectorXd::Zero(n));
        out.scores.back().second(a) = g;
      }
    }
  }
  std::stable_sort(out.scores.begin(), out.scores.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  return out;
}

// The long-run covariance of the scores (Newey and West 1987: Bartlett weights over lags up to
// L), L from Andrews' (1991) plug-in rule for the Bartlett kernel with an AR(1) fitted to each
// score component: L = 1.1447 (alpha N)^(1/3). For white scores (a correct model, as on
// measurements-only runs) L is near 0 and this is the scores' outer product, which estimates
// the Fisher information; for a front end whose errors persist over seconds it grows the
// covariance by what the persistence costs. Also returns L.
Eigen::MatrixXd LongRunScoreCovariance(const std::vector<std::pair<double, Eigen::VectorXd>>& s,
                                       int n, int* lags) {
  const long N = static_cast<long>(s.size());
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(n, n);
  *lags = 0;
  if (N < 2) return B;
  double num = 0, den = 0;
  for (int a = 0; a < n; ++a) {
    double c0 = 0, c1 = 0;
    for (long k = 0; k < N; ++k) c0 += s[k].second(a) * s[k].second(a);
    for (long k = 1; k < N; ++k) c1 += s[k].second(a) * s[k - 1].second(a);
    if (!(c0 > 0)) continue;
    const double rho = std::clamp(c1 / c0, -0.97, 0.97);
    const double var = c0 / N * (1 - rho * rho);  // the AR(1)'s innovation variance
    num += 4 * rho * rho * var * var / (std::pow(1 - rho, 6) * std::pow(1 + rho, 2));
    den += var * var / std::pow(1 - rho, 4);
  }
  const double alpha = den > 0 ? num / den : 0;
  const long L = std::min<long>(N / 4, std::lround(1.1447 * std::cbrt(alpha * N)));
  *lags = static_cast<int>(L);
  for (long k = 0; k < N; ++k) B += s[k].second * s[k].second.transpose();
  for (long l = 1; l <= L; ++l) {
    const double w = 1.0 - static_cast<double>(l) / (L + 1);
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(n, n);
    for (long k = l; k < N; ++k) G += s[k].second * s[k - l].second.transpose();
    B += w * (G + G.transpose());
  }
  return B;
}

// The weak Gaussian prior over the parameters in `free`: its log-density, information and
// gradient in `free`'s coordinates. With the anchor, the derived translation across the axis
// has the translation's prior too (the anchor moves the camera with the rotation, it does not
// free it); its Jacobian by central differences.
struct PriorTerm {
  double log_density = 0;
  Eigen::MatrixXd information;
  Eigen::VectorXd gradient;
};
PriorTerm PriorAt(const Context& c, const CalibrationVector& v, const std::vector<int>& free,
                  const CalibrationVector& prior, const CalibrationVector& prior_sd) {
  const size_t n = free.size();
  PriorTerm p{0, Eigen::MatrixXd::Zero(n, n), Eigen::VectorXd::Zero(n)};
  for (size_t a = 0; a < n; ++a) {
    const double w = 1 / (prior_sd(free[a]) * prior_sd(free[a]));
    const double e = v(free[a]) - prior(free[a]);
    p.log_density -= 0.5 * w * e * e;
    p.information(a, a) += w;
    p.gradient(a) -= w * e;
  }
  if (c.anchor) {
    const Eigen::Vector2d sd = prior_sd.segment<2>(kTransX);
    const Eigen::Vector2d e = Anchored(c, v).segment<2>(kTransX) - prior.segment<2>(kTransX);
    p.log_density -= 0.5 * e.cwiseQuotient(sd).squaredNorm();
    const Eigen::MatrixXd J = AnchorJacobian(c, v, free);
    const Eigen::Matrix2d W = sd.cwiseInverse().cwiseAbs2().asDiagonal();
    p.information += J.transpose() * W * J;
    p.gradient -= J.transpose() * W * e;
  }
  return p;
}

// The posterior mode of the parameters in `free` (the likelihood above times the weak prior) by
// Fisher scoring, each step halved until the objective rises.
CalibrationVector Score(const Context& c, CalibrationVector v, const std::vector<int>& free,
                        const CalibrationVector& prior, const CalibrationVector& prior_sd,
                        int* iterations) {
  if (free.empty()) return v;
  const size_t n = free.size();
  auto objective = [&](const CalibrationVector& w) {
    return LogLikelihood(c, w) + PriorAt(c, w, free, prior, prior_sd).log_density;
  };
  double f = objective(v);
  for (int it = 0; it < 30; ++it) {
    ++*iterations;
    const Sensitivity s = Sensitivities(c, v, free, false);
    const PriorTerm p = PriorAt(c, v, free, prior, prior_sd);
    const Eigen::MatrixXd A = s.information + p.information;
    const Eigen::VectorXd g = s.gradient + p.gradient;
    const Eigen::VectorXd step = A.ldlt().solve(g);
    double alpha = 1;
    bool moved = false;
    for (int k = 0; k < 12; ++k, alpha *= 0.5) {
      CalibrationVector w = v;
      for (size_t a = 0; a < n; ++a) w(free[a]) += alpha * step(a);
      const double fw = objective(w);
      if (fw > f) {
        v = w;
        f = fw;
        moved = true;
        break;
      }
    }
    double size = 0;
    for (size_t a = 0; a < n; ++a)
      size = std::max(size, std::abs(alpha * step(a)) / prior_sd(free[a]));
    if (!moved || size < 1e-6) break;
  }
  return v;
}

// The extrinsics jointly with the trajectory in the batch problem (offset and noise fixed at
// v's): the smoothers' motion and sonar residuals, the camera's with the extrinsics as
// parameters, a Gaussian prior on the first state and on the correction.
CalibrationVector SolveExtrinsics(const Context& c, CalibrationVector v,
                                  const std::array<bool, kNumCalibrationParameters>& fixed,
                                  int* iterations, double* cost) {
  std::vector<std::pair<double, StateVector>> filtered;
  if (!c.options.use_truth) LogLikelihood(c, v, nullptr, &filtered);
  const std::vector<Measurement> events = Events(c, v);
  MotionSpec motion = c.options.estimator.motion;
  motion.q = std::exp(v(kLogQ));
  const int dim = motion.dim();
  // One state per distinct time, started from the filter's estimate (or the truth).
  std::vector<double> times;
  std::vector<StateVector> x;
  std::vector<std::vector<size_t>> at;
  for (size_t k = 0; k < events.size(); ++k) {
    if (times.empty() || events[k].t != times.back()) {
      times.push_back(events[k].t);
      StateVector s = StateVector::Zero(dim);
      if (c.options.use_truth) {
        s.head<3>() = TruthAt(c.truth, events[k].t);
      } else {
        auto it = std::lower_bound(
            filtered.begin(), filtered.end(), events[k].t,
            [](const std::pair<double, StateVector>& a, double t) { return a.first < t; });
        if (it == filtered.end()) it = filtered.end() - 1;
        if (!filtered.empty())
          s = it->second;
        else
          s.head<3>() = c.config.initial_position;
      }
      x.push_back(s);
      at.emplace_back();
    }
    at.back().push_back(k);
  }
  Eigen::Vector3d omega = v.segment<3>(kRotX), delta = v.segment<3>(kTransX);
  ceres::Problem problem;
  const std::unique_ptr<SensorModel> sonar_model =
      std::make_unique<ModelSensor<SonarProjection>>(SonarProjection{SonarOriginOf(c, v)});
  EstimatorOptions eo = c.options.estimator;
  eo.initial_position = c.config.initial_position;
  eo.motion = motion;
  if (!c.options.use_truth) {
    const StateMatrix P0 = InitialCovariance(eo);
    const StateMatrix U = P0.inverse().llt().matrixU();
    problem.AddResidualBlock(CreatePriorResidual(InitialState(eo), U), nullptr, x[0].data());
  }
  problem.AddParameterBlock(omega.data(), 3);
  problem.AddParameterBlock(delta.data(), 3);
  for (size_t s = 0; s < x.size(); ++s) {
    problem.AddParameterBlock(x[s].data(), dim);
    if (!c.options.use_truth && s > 0)
      problem.AddResidualBlock(CreateMotionResidual(motion, times[s] - times[s - 1]), nullptr,
                               x[s - 1].data(), x[s].data());
    for (size_t k : at[s]) {
      const Measurement& m = events[k];
      if (m.sensor == Sensor::kCamera) {
        const InitialBoxAnchor* anchor = c.anchor ? &*c.anchor : nullptr;
        problem.AddResidualBlock(
            dim == 3 ? CameraExtrinsicsResidual<3>::Create(c.config.camera, m, anchor)
                     : CameraExtrinsicsResidual<6>::Create(c.config.camera, m, anchor),
            nullptr, x[s].data(), omega.data(), delta.data());
      } else {
        problem.AddResidualBlock(sonar_model->Residual(m, dim), nullptr, x[s].data());
      }
    }
    if (c.options.use_truth) problem.SetParameterBlockConstant(x[s].data());
  }
  // The prior on the correction: what keeps an unobservable direction where run.yaml put it.
  const Eigen::Matrix3d Ur = Eigen::Matrix3d::Identity() / c.options.prior_rotation_rad;
  const Eigen::Matrix3d Ut = Eigen::Matrix3d::Identity() / c.options.prior_translation_m;
  problem.AddResidualBlock(CreatePriorResidual(Eigen::Vector3d::Zero(), Ur), nullptr, omega.data());
  problem.AddResidualBlock(CreatePriorResidual(Eigen::Vector3d::Zero(), Ut), nullptr, delta.data());
  if (c.anchor)
    problem.AddResidualBlock(
        AnchoredTranslationPrior::Create(*c.anchor, c.options.prior_translation_m), nullptr,
        omega.data(), delta.data());
  auto hold = [&](double* block, int first) {
    std::vector<int> constant;
    for (int i = 0; i < 3; ++i)
      if (fixed[first + i]) constant.push_back(i);
    if (constant.size() == 3)
      problem.SetParameterBlockConstant(block);
    else if (!constant.empty())
      problem.SetManifold(block, new ceres::SubsetManifold(3, constant));
  };
  hold(omega.data(), kRotX);
  hold(delta.data(), kTransX);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_SCHUR;
  so.max_num_iterations = 50;
  so.function_tolerance = 1e-12;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  *iterations += static_cast<int>(summary.iterations.size());
  *cost = summary.final_cost;
  v.segment<3>(kRotX) = omega;
  v.segment<3>(kTransX) = delta;
  return Anchored(c, v);
}

}  // namespace

CalibrationResult Calibrate(const std::vector<Measurement>& log, const RunConfig& config,
                            const std::vector<TruthSample>& truth, const CalibrationOptions& o,
                            const CalibrationVector* true_values) {
  Context c{config, o, {}, {}, truth, std::nullopt};
  for (const Measurement& m : log) (m.sensor == Sensor::kCamera ? c.camera : c.sonar).push_back(m);
  auto by_time = [](const Measurement& a, const Measurement& b) { return a.t < b.t; };
  std::stable_sort(c.camera.begin(), c.camera.end(), by_time);
  std::stable_sort(c.sonar.begin(), c.sonar.end(), by_time);
  if (o.use_truth && truth.size() < 2)
    throw std::invalid_argument("--truth=use needs truth.csv with at least 2 samples");
  const double span = log.empty() ? 0
                                  : std::max_element(log.begin(), log.end(), by_time)->t -
                                        std::min_element(log.begin(), log.end(), by_time)->t;
  if (log.size() < 20 || span < 5)
    throw std::invalid_argument("the run is too short to calibrate: " + std::to_string(log.size()) +
                                " measurements over " + std::to_string(span) +
                                " s (need at least 20 over 5 s)");
  CalibrationResult r;
  CalibrationVector prior = CalibrationVector::Zero();
  prior(kLogQ) = std::log(o.estimator.motion.q);
  CalibrationVector prior_sd;
  prior_sd << o.prior_rotation_rad, o.prior_rotation_rad, o.prior_rotation_rad,
      o.prior_translation_m, o.prior_translation_m, o.prior_translation_m, o.prior_time_offset_s,
      o.prior_log_scale, o.prior_log_scale, o.prior_log_scale, o.prior_sonar_origin_m,
      o.prior_sonar_origin_m, o.prior_sonar_origin_m;
  for (int i = 0; i < kNumCalibrationParameters; ++i) {
    const bool want = i <= kTransZ           ? o.extrinsics
                      : i == kTimeOffset     ? o.time_offset
                      : i == kLogQ           ? o.q
                      : i == kLogCameraScale ? o.camera_scale
                      : i == kLogSonarScale  ? o.sonar_scale
                                             : o.sonar_origin;
    r.estimated[i] = want;
  }
  // Neither clock can be compared without both sensors; a sensor that is absent has no scale.
  if (c.camera.empty() || c.sonar.empty()) {
    if (r.estimated[kTimeOffset])
      r.warnings.push_back("time_offset: the run has only " +
                           std::string(c.camera.empty() ? "sonar" : "camera") +
                           " measurements, so no second clock to compare; held at 0");
    r.estimated[kTimeOffset] = false;
  }
  if (c.camera.empty()) {
    for (int i = kRotX; i <= kTransZ; ++i) r.estimated[i] = false;
    r.estimated[kLogCameraScale] = false;
    if (o.extrinsics) r.warnings.push_back("extrinsics: no camera measurements; held");
  }
  if (c.sonar.empty()) {
    if (r.estimated[kSonarOriginX])
      r.warnings.push_back("sonar_origin: no sonar measurements; held");
    for (int i : {kLogSonarScale, kSonarOriginX, kSonarOriginY, kSonarOriginZ})
      r.estimated[i] = false;
  }
  if (o.anchor_initial_box && !c.camera.empty() && o.extrinsics) {
    const auto box =
        BoxFromPodPosition(config.camera, config.initial_position, config.person_height_m);
    if (!box)
      throw std::invalid_argument(
          "the initial box's anchor: person.initial_position does not project into the camera");
    c.anchor = InitialBoxAnchor{RobotToCamera(config.camera, config.initial_position),
                                PixelToNormalised(config.camera, Eigen::Vector2d(box->u, box->v))};
    r.estimated[kTransX] = r.estimated[kTransY] = false;
    r.anchored[kTransX] = r.anchored[kTransY] = true;
  }
  if (o.use_truth && o.estimator.motion.model != MotionModel::kRandomWalk)
    r.estimated[kLogQ] = false;

  CalibrationVector v = prior;
  std::vector<Innovation> before;
  r.log_likelihood_before = LogLikelihood(c, v, &before);
  auto report = [&](const std::string& s) {
    if (o.progress) o.progress(s);
  };
  auto free_of = [&](bool extrinsics) {
    std::vector<int> f;
    for (int i = 0; i < kNumCalibrationParameters; ++i)
      if (r.estimated[i] && !r.held[i] && ((i <= kTransZ) == extrinsics)) f.push_back(i);
    return f;
  };
  auto fixed_mask = [&]() {
    std::array<bool, kNumCalibrationParameters> m{};
    for (int i = 0; i < kNumCalibrationParameters; ++i) m[i] = !r.estimated[i] || r.held[i];
    return m;
  };
  auto free_all = [&]() {
    std::vector<int> f;
    for (int i = 0; i < kNumCalibrationParameters; ++i)
      if (r.estimated[i] && !r.held[i]) f.push_back(i);
    return f;
  };
  // The batch problem's joint estimate of the extrinsics as the start (with the truth it is
  // their maximum-likelihood estimate already; without it the motion prior biases it, see
  // docs/calibration.md), then every parameter together by scoring the marginal likelihood.
  // The offset's profile: the likelihood over +-range, the extrinsics at the batch's estimate
  // and the noise at the prior (with run.yaml's extrinsics a few degrees off, the profile's peak
  // can lie far from the offset).
  auto profile_offset = [&]() {
    if (!r.estimated[kTimeOffset]) return;
    double best = -1e300, best_d = 0;
    const int n = 50;
    for (int i = 0; i <= n; ++i) {
      CalibrationVector w = v;
      w(kTimeOffset) = -o.offset_range_s + 2 * o.offset_range_s * i / n;
      const double L = LogLikelihood(c, w);
      r.offset_profile.emplace_back(w(kTimeOffset), L);
      if (L > best) best = L, best_d = w(kTimeOffset);
    }
    v(kTimeOffset) = best_d;
    report("time offset profile: best at " + std::to_string(best_d) + " s");
  };
  auto solve = [&]() {
    const bool extrinsics = !free_of(true).empty();
    if (extrinsics) v = SolveExtrinsics(c, v, fixed_mask(), &r.batch_iterations, &r.batch_cost);
    if (r.offset_profile.empty()) {
      profile_offset();
      if (extrinsics) v = SolveExtrinsics(c, v, fixed_mask(), &r.batch_iterations, &r.batch_cost);
    }
    report("batch extrinsics: log-likelihood " + std::to_string(LogLikelihood(c, v)));
    v = Score(c, v, free_all(), prior, prior_sd, &r.rounds);
    report("scoring (" + std::to_string(r.rounds) + " iterations): log-likelihood " +
           std::to_string(LogLikelihood(c, v)));
  };
  solve();
  // The posterior covariance, robust to errors correlated in time (a sandwich): H^-1 (B + Lp)
  // H^-1 with H the Fisher information plus the prior's Lp and B the scores' long-run
  // covariance. With nothing from the run it is the prior; with a correct model, B equals the
  // information and it is the inverse of H; with a front end's persistent errors it is larger.
  // Only the variances are used (the deviations and the observability test).
  auto posterior = [&](const std::vector<int>& f, Eigen::MatrixXd* info) {
    const Sensitivity s = Sensitivities(c, v, f, true);
    *info = s.information;
    const Eigen::MatrixXd prior_information = PriorAt(c, v, f, prior, prior_sd).information;
    const Eigen::MatrixXd H = *info + prior_information;
    const Eigen::MatrixXd B =
        LongRunScoreCovariance(s.scores, static_cast<int>(f.size()), &r.hac_lags) +
        prior_information;
    const Eigen::MatrixXd Hi = H.inverse();
    Eigen::MatrixXd C = Hi * B * Hi;
    C = 0.5 * (C + C.transpose());
    // Each variance is the larger of the two: along a direction the run barely determines, the
    // scores' outer product can fall below the information by chance and the sandwich alone
    // would call a parameter determined that the information says is not (the camera's pitch
    // without the truth: estimated in 37 of 40 runs instead of held in 36).
    r.white_std_dev = CalibrationVector::Constant(std::nan(""));
    for (size_t a = 0; a < f.size(); ++a) {
      r.white_std_dev(f[a]) = std::sqrt(Hi(a, a));
      C(a, a) = std::max(C(a, a), Hi(a, a));
    }
    return C;
  };
  // Observability: the posterior of every estimated parameter against its prior. One not
  // determined (posterior sd above kHeldRatio of the prior's) is held at the prior and the
  // rest solved again without it.
  for (int pass = 0; pass < 2; ++pass) {
    const std::vector<int> f = free_all();
    if (f.empty()) break;
    Eigen::MatrixXd info;
    const Eigen::MatrixXd C = posterior(f, &info);
    // Rank: eigenvalues of the information scaled by the prior's deviations.
    Eigen::MatrixXd scaled = info;
    for (size_t a = 0; a < f.size(); ++a)
      for (size_t b = 0; b < f.size(); ++b) scaled(a, b) *= prior_sd(f[a]) * prior_sd(f[b]);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
    r.scaled_information_eigenvalues.assign(eig.eigenvalues().data(),
                                            eig.eigenvalues().data() + f.size());
    r.rank = static_cast<int>(std::count_if(r.scaled_information_eigenvalues.begin(),
                                            r.scaled_information_eigenvalues.end(),
                                            [](double e) { return e >= 3; }));
    // Against what the prior alone leaves (with the anchor, the derived translation's prior
    // also holds the rotation: that is not the run's doing).
    const Eigen::MatrixXd prior_cov = PriorAt(c, v, f, prior, prior_sd).information.inverse();
    bool any = false;
    for (size_t a = 0; a < f.size(); ++a) {
      const double prior_dev = std::sqrt(prior_cov(a, a));
      const double ratio = std::sqrt(C(a, a)) / prior_dev;
      if (ratio > kHeldRatio) {
        r.held[f[a]] = true;
        v(f[a]) = prior(f[a]);
        any = true;
        char buf[256];
        std::snprintf(buf, sizeof buf,
                      "%s: not determined by this run (posterior sd %.3g of the prior's %.3g); "
                      "held at its prior",
                      CalibrationParameterName(f[a]), std::sqrt(C(a, a)), prior_dev);
        r.warnings.push_back(buf);
      } else {
        r.std_dev(f[a]) = std::sqrt(C(a, a));
      }
    }
    if (!any) break;
    r.std_dev.setConstant(std::nan(""));
    solve();
  }
  {
    const std::vector<int> f = free_all();
    if (!f.empty()) {
      Eigen::MatrixXd info;
      const Eigen::MatrixXd C = posterior(f, &info);
      for (size_t a = 0; a < f.size(); ++a) r.std_dev(f[a]) = std::sqrt(C(a, a));
      if (c.anchor) {
        // The derived translation's deviation by the delta method (central differences), over
        // the estimated parameters and the held ones at their prior's deviation: a held
        // rotation leaves the translation it implies as uncertain as its prior.
        std::vector<int> g = f;
        for (int i : {kRotX, kRotY, kRotZ, kTransZ})
          if (r.held[i]) g.push_back(i);
        Eigen::MatrixXd Cg = Eigen::MatrixXd::Zero(g.size(), g.size());
        Cg.topLeftCorner(f.size(), f.size()) = C;
        for (size_t a = f.size(); a < g.size(); ++a) Cg(a, a) = prior_sd(g[a]) * prior_sd(g[a]);
        const Eigen::MatrixXd J = AnchorJacobian(c, v, g);
        const Eigen::Matrix2d Cxy = J * Cg * J.transpose();
        r.std_dev(kTransX) = std::sqrt(Cxy(0, 0));
        r.std_dev(kTransY) = std::sqrt(Cxy(1, 1));
      }
      if (true_values) {
        // The Cramer-Rao bound: the inverse Fisher information at the true values (no prior).
        const Eigen::MatrixXd It = Sensitivities(c, *true_values, f, true).information;
        const Eigen::MatrixXd B = It.inverse();
        for (size_t a = 0; a < f.size(); ++a) r.bound(f[a]) = std::sqrt(B(a, a));
      }
    }
  }
  v = Anchored(c, v);
  r.value = v;
  if (c.anchor && true_values) r.t_cam_robot_anchored_truth = CameraOf(c, *true_values).t_cam_robot;
  std::vector<Innovation> after;
  r.log_likelihood = LogLikelihood(c, v, &after);
  // Residuals per measurement (innovations are indexed by measurement: cameras, then sonar).
  {
    auto norm = [](const Innovation& i) { return std::sqrt(i.nu.dot(i.S.inverse() * i.nu)); };
    for (size_t k = 0; k < before.size() && k < after.size(); ++k) {
      const bool camera = k < c.camera.size();
      const Measurement& m = camera ? c.camera[k] : c.sonar[k - c.camera.size()];
      r.residuals.push_back({camera ? m.t - v(kTimeOffset) : m.t,
                             camera ? Sensor::kCamera : Sensor::kSonar, norm(before[k]),
                             norm(after[k])});
    }
  }
  if (!truth.empty()) r.consistent_camera_scale = ConsistentCameraScale(c, v, o.estimator.motion.q);
  r.likelihood_evaluations = c.evaluations;
  const CameraModel corrected = CameraOf(c, v);
  r.R_cam_robot = corrected.R_cam_robot;
  r.t_cam_robot = corrected.t_cam_robot;
  r.time_offset_s = v(kTimeOffset);
  r.q = std::exp(v(kLogQ));
  r.camera_scale = std::exp(v(kLogCameraScale));
  r.sonar_scale = std::exp(v(kLogSonarScale));
  for (int i = 0; i < kNumReceivers; ++i)
    r.receivers[i] = config.sonar.receivers[i] + v.segment<3>(kSonarOriginX);
  return r;
}

}  // namespace camsonar
