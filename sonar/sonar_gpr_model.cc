#include "sonar/sonar_gpr_model.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <random>

#include "io/input_error.h"
#include "io/output_guard.h"
#include "io/yaml_file.h"

namespace camsonar {
namespace {

constexpr const char* kFormat = "camsonar-sonar-gpr";
constexpr size_t kMaxTrainingPoints = 20000;
constexpr int kVersion = 1;

// Fisher-Yates with the engine's raw output, so subsets do not depend on the library's
// distribution algorithms.
std::vector<int> Subset(int n, int k, uint64_t seed) {
  std::vector<int> idx(n);
  for (int i = 0; i < n; ++i) idx[i] = i;
  std::mt19937_64 engine(seed);
  for (int i = n - 1; i > 0; --i) std::swap(idx[i], idx[engine() % (i + 1)]);
  idx.resize(std::min(n, k));
  std::sort(idx.begin(), idx.end());
  return idx;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

void CatmullRom(double t, double w[4], double dw[4]) {
  const double t2 = t * t, t3 = t2 * t;
  w[0] = -0.5 * t3 + t2 - 0.5 * t;
  w[1] = 1.5 * t3 - 2.5 * t2 + 1.0;
  w[2] = -1.5 * t3 + 2.0 * t2 + 0.5 * t;
  w[3] = 0.5 * t3 - 0.5 * t2;
  dw[0] = -1.5 * t2 + 2.0 * t - 0.5;
  dw[1] = 4.5 * t2 - 5.0 * t;
  dw[2] = -4.5 * t2 + 4.0 * t + 0.5;
  dw[3] = 1.5 * t2 - t;
}

struct Samples {
  Eigen::MatrixX2d x;
  Eigen::VectorXd y;
};

Samples Pick(const std::vector<Eigen::Vector2d>& in, const std::vector<double>& out,
             const std::vector<int>& idx) {
  Samples s{Eigen::MatrixX2d(idx.size(), 2), Eigen::VectorXd(idx.size())};
  for (size_t k = 0; k < idx.size(); ++k) {
    s.x.row(k) = in[idx[k]].transpose();
    s.y(k) = out[idx[k]];
  }
  return s;
}

}  // namespace

std::array<double, kNumReceivers> ReceiverOffsets(const SonarArray& array) {
  std::array<double, kNumReceivers> y;
  const Eigen::Vector3d o = array.Origin();
  for (int i = 0; i < kNumReceivers; ++i) y[i] = array.receivers[i].y() - o.y();
  return y;
}

SonarGprModel SonarGprModel::Train(const std::vector<SweepSample>& sweep, const SonarArray& array,
                                   const SonarTrainingOptions& options) {
  SonarGprModel m;
  m.receiver_y_ = ReceiverOffsets(array);
  m.region_ = options.region;
  double pooled_ss = 0;
  long pooled_n = 0;
  for (int i = 0; i < kNumReceivers; ++i) {
    // The GP learns what the straight line misses: residual = measured range - geometric range.
    std::vector<Eigen::Vector2d> in;
    std::vector<double> out;
    for (const SweepSample& s : sweep) {
      const double tof = s.reading.tof_s[i];
      if (!std::isfinite(tof)) continue;
      const Eigen::Vector2d p(s.x_u, s.y_u);
      in.push_back(p);
      out.push_back(tof * array.speed_of_sound_mps - GeometricRange(m.receiver_y_[i], p, nullptr));
    }
    if (in.size() < 20) {
      throw std::invalid_argument("receiver " + std::to_string(i + 1) + " has only " +
                                  std::to_string(in.size()) + " echoes in the sweep; need 20");
    }
    // Multipath echoes are late by decimetres to metres: a robust cut before fitting ...
    const double med = Median(out);
    std::vector<double> dev;
    for (double r : out) dev.push_back(std::abs(r - med));
    const double sigma = std::max(1e-3, 1.4826 * Median(dev));
    std::vector<int> keep;
    for (size_t k = 0; k < out.size(); ++k) {
      if (std::abs(out[k] - med) < 5 * sigma) keep.push_back(static_cast<int>(k));
    }
    auto subset = [&](const std::vector<int>& from, int count, uint64_t salt) {
      std::vector<int> pick =
          Subset(static_cast<int>(from.size()), count, options.seed * 7919 + salt);
      for (int& p : pick) p = from[p];
      return pick;
    };
    if (options.progress)
      options.progress("receiver " + std::to_string(i + 1) + ": optimising hyperparameters");
    GpHyperparameters h;
    double var = 0;
    for (int k : keep) var += (out[k] - med) * (out[k] - med);
    var = std::max(1e-6, var / keep.size());
    h.length_x = h.length_y = 1.5;
    h.signal_var = var;
    h.noise_var = 0.2 * var;
    const Samples opt = Pick(in, out, subset(keep, options.optimise_points, 10 + i));
    h = GaussianProcess::Optimise(opt.x, opt.y, h);
    // ... and a second cut against the fitted GP for what the first let through.
    const Samples first = Pick(in, out, subset(keep, options.model_points, 20 + i));
    const GaussianProcess gp1(first.x, first.y, h);
    std::vector<int> kept2;
    for (int k : keep) {
      double mu, v;
      gp1.Predict(in[k], &mu, &v);
      if (std::abs(out[k] - mu) < 4 * std::sqrt(v + h.noise_var)) kept2.push_back(k);
    }
    m.outliers_[i] = static_cast<int>(out.size() - kept2.size());
    const Samples fin = Pick(in, out, subset(kept2, options.model_points, 30 + i));
    m.gps_[i] = GaussianProcess(fin.x, fin.y, h);
    for (int k : kept2) pooled_ss += out[k] * out[k];
    pooled_n += kept2.size();
  }
  m.geometric_sigma_m_ = std::sqrt(pooled_ss / std::max<long>(1, pooled_n));
  // The part of the GP residuals that the receivers of one reading share: the mean covariance
  // of residual pairs from the same reading (outlier echoes left out).
  double cov_sum = 0;
  long cov_n = 0;
  for (const SweepSample& s : sweep) {
    std::array<double, kNumReceivers> e;
    std::array<bool, kNumReceivers> ok{};
    for (int i = 0; i < kNumReceivers; ++i) {
      const double tof = s.reading.tof_s[i];
      if (!std::isfinite(tof)) continue;
      const Eigen::Vector2d p(s.x_u, s.y_u);
      double mu, var;
      m.PredictExact(i, p, &mu, &var);
      e[i] = tof * array.speed_of_sound_mps - mu;
      ok[i] = std::abs(e[i]) < 4 * std::sqrt(var);
    }
    for (int i = 0; i < kNumReceivers; ++i)
      for (int j = i + 1; j < kNumReceivers; ++j)
        if (ok[i] && ok[j]) {
          cov_sum += e[i] * e[j];
          ++cov_n;
        }
  }
  double min_noise = 1e300;
  for (const auto& gp : m.gps_) min_noise = std::min(min_noise, gp.hyperparameters().noise_var);
  m.common_variance_ = std::clamp(cov_n ? cov_sum / cov_n : 0.0, 0.0, 0.9 * min_noise);
  if (options.progress) options.progress("building prediction maps");
  m.BuildMaps();
  return m;
}

void SonarGprModel::BuildMaps() {
  mean_nx_ = static_cast<int>(std::ceil((region_.x_max - region_.x_min) / kMeanStep)) + 1;
  mean_ny_ = static_cast<int>(std::ceil((region_.y_max - region_.y_min) / kMeanStep)) + 1;
  var_nx_ = static_cast<int>(std::ceil((region_.x_max - region_.x_min) / kVarStep)) + 1;
  var_ny_ = static_cast<int>(std::ceil((region_.y_max - region_.y_min) / kVarStep)) + 1;
  auto grid = [&](int nx, int ny, double step) {
    Eigen::MatrixX2d g(nx * ny, 2);
    for (int gx = 0; gx < nx; ++gx)
      for (int gy = 0; gy < ny; ++gy)
        g.row(gx * ny + gy) << region_.x_min + gx * step, region_.y_min + gy * step;
    return g;
  };
  const Eigen::MatrixX2d mean_grid = grid(mean_nx_, mean_ny_, kMeanStep);
  const Eigen::MatrixX2d var_grid = grid(var_nx_, var_ny_, kVarStep);
  for (int i = 0; i < kNumReceivers; ++i) {
    Eigen::VectorXd mean, var;
    gps_[i].PredictBatch(mean_grid, &mean, nullptr);
    gps_[i].PredictBatch(var_grid, nullptr, &var);
    mean_map_[i].assign(mean.data(), mean.data() + mean.size());
    var_map_[i].assign(var.data(), var.data() + var.size());
  }
}

void SonarGprModel::Predict(int i, const Eigen::Vector2d& p, double* mean, double* variance,
                            Eigen::Vector2d* gradient) const {
  Eigen::Vector2d geo_grad;
  const double geo = GeometricRange(receiver_y_[i], p, &geo_grad);
  const double cx = std::clamp(p.x(), region_.x_min, region_.x_max);
  const double cy = std::clamp(p.y(), region_.y_min, region_.y_max);
  // Bicubic correction.
  const double fx = (cx - region_.x_min) / kMeanStep, fy = (cy - region_.y_min) / kMeanStep;
  const int ix = std::min(static_cast<int>(fx), mean_nx_ - 2),
            iy = std::min(static_cast<int>(fy), mean_ny_ - 2);
  double wx[4], dwx[4], wy[4], dwy[4];
  CatmullRom(fx - ix, wx, dwx);
  CatmullRom(fy - iy, wy, dwy);
  double v = 0, dvx = 0, dvy = 0;
  const std::vector<double>& map = mean_map_[i];
  for (int a = 0; a < 4; ++a) {
    const int gx = std::clamp(ix - 1 + a, 0, mean_nx_ - 1);
    for (int b = 0; b < 4; ++b) {
      const int gy = std::clamp(iy - 1 + b, 0, mean_ny_ - 1);
      const double f = map[gx * mean_ny_ + gy];
      v += wx[a] * wy[b] * f;
      dvx += dwx[a] * wy[b] * f;
      dvy += wx[a] * dwy[b] * f;
    }
  }
  *mean = geo + v;
  if (gradient) {
    *gradient = geo_grad;
    // Outside the region the correction is held constant.
    if (p.x() == cx) gradient->x() += dvx / kMeanStep;
    if (p.y() == cy) gradient->y() += dvy / kMeanStep;
  }
  // Bilinear variance.
  const double vx = (cx - region_.x_min) / kVarStep, vy = (cy - region_.y_min) / kVarStep;
  const int jx = std::min(static_cast<int>(vx), var_nx_ - 2),
            jy = std::min(static_cast<int>(vy), var_ny_ - 2);
  const double tx = vx - jx, ty = vy - jy;
  const std::vector<double>& vm = var_map_[i];
  const double latent =
      (1 - tx) * (1 - ty) * vm[jx * var_ny_ + jy] + tx * (1 - ty) * vm[(jx + 1) * var_ny_ + jy] +
      (1 - tx) * ty * vm[jx * var_ny_ + jy + 1] + tx * ty * vm[(jx + 1) * var_ny_ + jy + 1];
  *variance = latent + gps_[i].hyperparameters().noise_var;
}

void SonarGprModel::PredictExact(int i, const Eigen::Vector2d& p, double* mean,
                                 double* variance) const {
  double mu, var;
  gps_[i].Predict(p, &mu, &var);
  *mean = GeometricRange(receiver_y_[i], p, nullptr) + mu;
  *variance = var + gps_[i].hyperparameters().noise_var;
}

void SonarGprModel::CheckGeometry(const SonarArray& array, const std::string& what) const {
  const auto y = ReceiverOffsets(array);
  for (int i = 0; i < kNumReceivers; ++i) {
    if (std::abs(y[i] - receiver_y_[i]) > 0.005) {
      throw InputError(what, 0,
                       "receiver " + std::to_string(i + 1) + " is at y = " + std::to_string(y[i]) +
                           " m from the array centre, but the sonar model was trained for " +
                           std::to_string(receiver_y_[i]) + " m");
    }
  }
}

void SonarGprModel::Save(const std::string& path, const std::string& description) const {
  const std::string tmp = FreshPathBeside(path, ".yaml");
  {
    cv::FileStorage fs(tmp, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) throw InputError(path, 0, "cannot create file");
    fs << "format" << kFormat << "version" << kVersion << "description" << description;
    fs << "region"
       << "[:" << region_.x_min << region_.x_max << region_.y_min << region_.y_max << "]";
    fs << "geometric_sigma_m" << geometric_sigma_m_ << "common_variance_m2" << common_variance_;
    fs << "receivers"
       << "[";
    for (int i = 0; i < kNumReceivers; ++i) {
      const GaussianProcess& gp = gps_[i];
      const GpHyperparameters& h = gp.hyperparameters();
      fs << "{"
         << "y_offset_m" << receiver_y_[i] << "outliers_removed" << outliers_[i];
      fs << "length_x" << h.length_x << "length_y" << h.length_y << "signal_var" << h.signal_var
         << "noise_var" << h.noise_var;
      fs << "inputs"
         << "[:";
      for (int k = 0; k < gp.size(); ++k) fs << gp.inputs()(k, 0) << gp.inputs()(k, 1);
      fs << "]"
         << "targets"
         << "[:";
      for (int k = 0; k < gp.size(); ++k) fs << gp.targets()(k);
      fs << "]"
         << "}";
    }
    fs << "]";
  }
  std::filesystem::rename(tmp, path);
}

SonarGprModel SonarGprModel::Load(const std::string& path) {
  cv::FileStorage fs = OpenYaml(path, "sonar model file");
  auto fail = [&](const std::string& field, const std::string& what) {
    return InputError(path, 0, "field '" + field + "': " + what);
  };
  auto number = [&](const cv::FileNode& n, const std::string& field, double lo, double hi) {
    return YamlNumber(n, path, field, lo, hi);
  };
  if (fs["format"].empty() || !fs["format"].isString() ||
      static_cast<std::string>(fs["format"]) != kFormat) {
    throw fail("format", std::string("not a camsonar sonar model (expected '") + kFormat + "')");
  }
  if (number(fs["version"], "version", 0, 1e6) != kVersion) throw fail("version", "unsupported");
  SonarGprModel m;
  const cv::FileNode reg = fs["region"];
  if (!reg.isSeq() || reg.size() != 4) throw fail("region", "expected 4 numbers");
  m.region_ = {number(reg[0], "region[0]", -100, 100), number(reg[1], "region[1]", -100, 100),
               number(reg[2], "region[2]", -100, 100), number(reg[3], "region[3]", -100, 100)};
  if (!(m.region_.x_max > m.region_.x_min + 0.5 && m.region_.y_max > m.region_.y_min + 0.5))
    throw fail("region", "empty");
  m.geometric_sigma_m_ = number(fs["geometric_sigma_m"], "geometric_sigma_m", 1e-6, 10);
  m.common_variance_ = number(fs["common_variance_m2"], "common_variance_m2", 0, 100);
  const cv::FileNode rec = fs["receivers"];
  if (!rec.isSeq() || rec.size() != kNumReceivers) throw fail("receivers", "expected a list of 4");
  for (int i = 0; i < kNumReceivers; ++i) {
    const cv::FileNode r = rec[i];
    const std::string f = "receivers[" + std::to_string(i) + "].";
    if (!r.isMap()) throw fail("receivers[" + std::to_string(i) + "]", "must be a mapping");
    m.receiver_y_[i] = number(r["y_offset_m"], f + "y_offset_m", -10, 10);
    m.outliers_[i] =
        static_cast<int>(number(r["outliers_removed"], f + "outliers_removed", 0, 1e9));
    GpHyperparameters h;
    h.length_x = number(r["length_x"], f + "length_x", 1e-6, 1e6);
    h.length_y = number(r["length_y"], f + "length_y", 1e-6, 1e6);
    h.signal_var = number(r["signal_var"], f + "signal_var", 1e-15, 1e6);
    h.noise_var = number(r["noise_var"], f + "noise_var", 1e-15, 1e6);
    const cv::FileNode in = r["inputs"], out = r["targets"];
    if (!in.isSeq() || !out.isSeq() || out.size() < 1 || in.size() != 2 * out.size()) {
      throw fail(f + "inputs", "must hold two numbers per target");
    }
    // A GP's cost grows with the cube of its training set: bound it before allocating.
    if (out.size() > kMaxTrainingPoints)
      throw fail(f + "targets", "more than " + std::to_string(kMaxTrainingPoints) + " points");
    const int n = static_cast<int>(out.size());
    Eigen::MatrixX2d x(n, 2);
    Eigen::VectorXd y(n);
    for (int k = 0; k < n; ++k) {
      x(k, 0) = number(in[2 * k], f + "inputs", -100, 100);
      x(k, 1) = number(in[2 * k + 1], f + "inputs", -100, 100);
      y(k) = number(out[k], f + "targets", -100, 100);
    }
    try {
      m.gps_[i] = GaussianProcess(x, y, h);
    } catch (const std::runtime_error& e) {
      throw fail(f + "inputs", e.what());
    }
    if (m.common_variance_ >= h.noise_var)
      throw fail("common_variance_m2", "must be below every receiver's noise_var");
  }
  m.BuildMaps();
  return m;
}

}  // namespace camsonar
