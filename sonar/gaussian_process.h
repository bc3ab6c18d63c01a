// Gaussian Process Regression on a 2-D input with a squared-exponential kernel, one length-scale
// per input, signal and noise variance (the per-receiver models of eq. GPR). Cholesky-based;
// hyperparameters maximise the log marginal likelihood with its analytic gradient.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

namespace camsonar {

struct GpHyperparameters {
  double length_x = 1.0;     // metres, along the first input
  double length_y = 1.0;     // metres, along the second input
  double signal_var = 0.01;  // prior variance of the function
  double noise_var = 1e-4;   // variance of an observation about the function

  // Log-parameters, the optimiser's coordinates: (log lx, log ly, log sf, log sn).
  Eigen::Vector4d ToLog() const;
  static GpHyperparameters FromLog(const Eigen::Vector4d& log_params);
};

class GaussianProcess {
 public:
  GaussianProcess() = default;
  // Conditions the GP on inputs `x` (n x 2) and targets `y` (n). Throws std::runtime_error when
  // the kernel matrix is not positive definite.
  GaussianProcess(const Eigen::MatrixX2d& x, const Eigen::VectorXd& y, const GpHyperparameters& h);

  // Posterior mean and variance of the latent function at `p`; add noise_var for an observation.
  void Predict(const Eigen::Vector2d& p, double* mean, double* variance) const;

  // Many points at once: one matrix product for the means, one triangular solve for the
  // variances (either output may be null).
  void PredictBatch(const Eigen::MatrixX2d& points, Eigen::VectorXd* mean,
                    Eigen::VectorXd* variance) const;
  // The same on the grid xs x ys, point (xs[a], ys[b]) at a * ys.size() + b. The kernel is a
  // product over the two inputs, so its exponentials are taken per grid line, not per point,
  // and the means are one matrix product.
  void PredictGrid(const Eigen::VectorXd& xs, const Eigen::VectorXd& ys, Eigen::VectorXd* mean,
                   Eigen::VectorXd* variance) const;

  const GpHyperparameters& hyperparameters() const { return h_; }
  const Eigen::MatrixX2d& inputs() const { return x_; }
  const Eigen::VectorXd& targets() const { return y_; }
  int size() const { return static_cast<int>(y_.size()); }

  // log p(y | x, h) and, when `gradient` is given, its derivative with respect to h.ToLog().
  static double LogMarginalLikelihood(const Eigen::MatrixX2d& x, const Eigen::VectorXd& y,
                                      const GpHyperparameters& h, Eigen::Vector4d* gradient);

  // Maximises the log marginal likelihood from `initial` (L-BFGS, Ceres).
  static GpHyperparameters Optimise(const Eigen::MatrixX2d& x, const Eigen::VectorXd& y,
                                    const GpHyperparameters& initial);

  static double Kernel(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                       const GpHyperparameters& h);

 private:
  Eigen::MatrixX2d x_;
  Eigen::VectorXd y_;
  GpHyperparameters h_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::VectorXd alpha_;  // K^-1 y
};

}  // namespace camsonar
