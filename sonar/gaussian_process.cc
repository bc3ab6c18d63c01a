#include "sonar/gaussian_process.h"

#include <ceres/gradient_problem.h>
#include <ceres/gradient_problem_solver.h>

#include <cmath>
#include <stdexcept>

namespace camsonar {
namespace {

Eigen::MatrixXd KernelMatrix(const Eigen::MatrixX2d& x, const GpHyperparameters& h) {
  const long n = x.rows();
  Eigen::MatrixXd k(n, n);
  const double ix = 1.0 / (h.length_x * h.length_x), iy = 1.0 / (h.length_y * h.length_y);
  for (long j = 0; j < n; ++j) {
    for (long i = j; i < n; ++i) {
      const double dx = x(i, 0) - x(j, 0), dy = x(i, 1) - x(j, 1);
      k(i, j) = k(j, i) = h.signal_var * std::exp(-0.5 * (dx * dx * ix + dy * dy * iy));
    }
  }
  return k;
}

class NegativeLogLikelihood : public ceres::FirstOrderFunction {
 public:
  NegativeLogLikelihood(const Eigen::MatrixX2d& x, const Eigen::VectorXd& y) : x_(x), y_(y) {}
  bool Evaluate(const double* p, double* cost, double* gradient) const override {
    const Eigen::Vector4d log_params(p[0], p[1], p[2], p[3]);
    if (log_params.cwiseAbs().maxCoeff() > 30) return false;
    Eigen::Vector4d g;
    try {
      *cost = -GaussianProcess::LogMarginalLikelihood(
          x_, y_, GpHyperparameters::FromLog(log_params), gradient ? &g : nullptr);
    } catch (const std::runtime_error&) {
      return false;  // not positive definite: the line search backs off
    }
    if (gradient) {
      for (int i = 0; i < 4; ++i) gradient[i] = -g(i);
    }
    return std::isfinite(*cost);
  }
  int NumParameters() const override { return 4; }

 private:
  const Eigen::MatrixX2d& x_;
  const Eigen::VectorXd& y_;
};

}  // namespace

Eigen::Vector4d GpHyperparameters::ToLog() const {
  return Eigen::Vector4d(std::log(length_x), std::log(length_y), 0.5 * std::log(signal_var),
                         0.5 * std::log(noise_var));
}

GpHyperparameters GpHyperparameters::FromLog(const Eigen::Vector4d& p) {
  GpHyperparameters h;
  h.length_x = std::exp(p(0));
  h.length_y = std::exp(p(1));
  h.signal_var = std::exp(2 * p(2));
  h.noise_var = std::exp(2 * p(3));
  return h;
}

double GaussianProcess::Kernel(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                               const GpHyperparameters& h) {
  const double dx = (a.x() - b.x()) / h.length_x, dy = (a.y() - b.y()) / h.length_y;
  return h.signal_var * std::exp(-0.5 * (dx * dx + dy * dy));
}

GaussianProcess::GaussianProcess(const Eigen::MatrixX2d& x, const Eigen::VectorXd& y,
                                 const GpHyperparameters& h)
    : x_(x), y_(y), h_(h) {
  Eigen::MatrixXd k = KernelMatrix(x, h);
  k.diagonal().array() += h.noise_var;
  llt_.compute(k);
  if (llt_.info() != Eigen::Success)
    throw std::runtime_error("GP kernel matrix is not positive definite");
  alpha_ = llt_.solve(y);
}

void GaussianProcess::Predict(const Eigen::Vector2d& p, double* mean, double* variance) const {
  Eigen::VectorXd ks(x_.rows());
  for (long i = 0; i < x_.rows(); ++i) ks(i) = Kernel(p, x_.row(i).transpose(), h_);
  *mean = ks.dot(alpha_);
  if (variance) {
    const Eigen::VectorXd v = llt_.matrixL().solve(ks);
    *variance = std::max(0.0, h_.signal_var - v.squaredNorm());
  }
}

void GaussianProcess::PredictBatch(const Eigen::MatrixX2d& points, Eigen::VectorXd* mean,
                                   Eigen::VectorXd* variance) const {
  Eigen::MatrixXd ks(x_.rows(), points.rows());  // k(x_i, p_j)
  for (long j = 0; j < points.rows(); ++j) {
    for (long i = 0; i < x_.rows(); ++i)
      ks(i, j) = Kernel(points.row(j).transpose(), x_.row(i).transpose(), h_);
  }
  if (mean) *mean = ks.transpose() * alpha_;
  if (variance) {
    llt_.matrixL().solveInPlace(ks);
    *variance = (h_.signal_var - ks.colwise().squaredNorm().array()).max(0.0).matrix().transpose();
  }
}

void GaussianProcess::PredictGrid(const Eigen::VectorXd& xs, const Eigen::VectorXd& ys,
                                  Eigen::VectorXd* mean, Eigen::VectorXd* variance) const {
  const long n = x_.rows(), nx = xs.size(), ny = ys.size();
  // kx(i, a) kx's factor of k(x_i, (xs[a], ys[b])), ky(i, b) ky's; the signal variance in kx.
  Eigen::MatrixXd kx(n, nx), ky(n, ny);
  for (long i = 0; i < n; ++i) {
    for (long a = 0; a < nx; ++a) {
      const double d = (xs[a] - x_(i, 0)) / h_.length_x;
      kx(i, a) = h_.signal_var * std::exp(-0.5 * d * d);
    }
    for (long b = 0; b < ny; ++b) {
      const double d = (ys[b] - x_(i, 1)) / h_.length_y;
      ky(i, b) = std::exp(-0.5 * d * d);
    }
  }
  if (mean) {
    // mean(a, b) = sum_i alpha_i kx(i, a) ky(i, b), stored row by row in a.
    const Eigen::MatrixXd m = (kx.array().colwise() * alpha_.array()).matrix().transpose() * ky;
    mean->resize(nx * ny);
    for (long a = 0; a < nx; ++a) mean->segment(a * ny, ny) = m.row(a).transpose();
  }
  if (variance) {
    Eigen::MatrixXd ks(n, nx * ny);
    for (long a = 0; a < nx; ++a)
      ks.middleCols(a * ny, ny) = ky.array().colwise() * kx.col(a).array();
    llt_.matrixL().solveInPlace(ks);
    *variance = (h_.signal_var - ks.colwise().squaredNorm().array()).max(0.0).matrix().transpose();
  }
}

double GaussianProcess::LogMarginalLikelihood(const Eigen::MatrixX2d& x, const Eigen::VectorXd& y,
                                              const GpHyperparameters& h,
                                              Eigen::Vector4d* gradient) {
  const long n = x.rows();
  const Eigen::MatrixXd kse = KernelMatrix(x, h);
  Eigen::MatrixXd k = kse;
  k.diagonal().array() += h.noise_var;
  const Eigen::LLT<Eigen::MatrixXd> llt(k);
  if (llt.info() != Eigen::Success)
    throw std::runtime_error("GP kernel matrix is not positive definite");
  const Eigen::VectorXd alpha = llt.solve(y);
  const double log_det = 2.0 * llt.matrixLLT().diagonal().array().log().sum();
  const double lml = -0.5 * y.dot(alpha) - 0.5 * log_det - 0.5 * n * std::log(2 * M_PI);
  if (gradient) {
    // d lml / d theta_j = 1/2 tr((alpha alpha^T - K^-1) dK/dtheta_j).
    Eigen::MatrixXd w = llt.solve(Eigen::MatrixXd::Identity(n, n));
    w = alpha * alpha.transpose() - w;
    const double ix = 1.0 / (h.length_x * h.length_x), iy = 1.0 / (h.length_y * h.length_y);
    double gx = 0, gy = 0, gs = 0;
    for (long j = 0; j < n; ++j) {
      for (long i = 0; i < n; ++i) {
        const double dx = x(i, 0) - x(j, 0), dy = x(i, 1) - x(j, 1);
        const double wk = w(i, j) * kse(i, j);
        gx += wk * dx * dx * ix;  // dK/dlog lx = K_se * dx^2 / lx^2
        gy += wk * dy * dy * iy;
        gs += 2.0 * wk;  // dK/dlog sf = 2 K_se
      }
    }
    const double gn = 2.0 * h.noise_var * w.trace();  // dK/dlog sn = 2 sn^2 I
    *gradient = 0.5 * Eigen::Vector4d(gx, gy, gs, gn);
  }
  return lml;
}

GpHyperparameters GaussianProcess::Optimise(const Eigen::MatrixX2d& x, const Eigen::VectorXd& y,
                                            const GpHyperparameters& initial) {
  Eigen::Vector4d p = initial.ToLog();
  ceres::GradientProblem problem(new NegativeLogLikelihood(x, y));
  ceres::GradientProblemSolver::Options options;
  options.line_search_direction_type = ceres::LBFGS;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-9;
  options.gradient_tolerance = 1e-7;
  ceres::GradientProblemSolver::Summary summary;
  ceres::Solve(options, problem, p.data(), &summary);
  return GpHyperparameters::FromLog(p);
}

}  // namespace camsonar
