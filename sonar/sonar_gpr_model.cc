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
constexpr int kVersion = 2;  // 2: a learned noise model per receiver; 1 is still read
// Of a Gaussian residual r with variance s^2, log r^2 has mean log s^2 - 1.2704 (the mean of
// log chi-square with one degree of freedom) and variance pi^2 / 2.
constexpr double kLogChi2Mean = -1.2704, kLogChi2Var = M_PI * M_PI / 2;
// A residual is never taken as smaller than a millimetre: log 0 would be a wild outlier.
constexpr double kResidualFloorM2 = 1e-6;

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

// Catmull-Rom on a grid map (nx x ny, `step` apart from the region's corner) at a point
// already clamped to the region: C1, so that the localiser's refinement sees smooth gradients.
// `gradient` (optional): the map's derivative in x and y, per metre.
double Bicubic(const std::vector<double>& map, int nx, int ny, double step,
               const SonarRegion& region, double x, double y, Eigen::Vector2d* gradient = nullptr) {
  const double fx = (x - region.x_min) / step, fy = (y - region.y_min) / step;
  const int ix = std::min(static_cast<int>(fx), nx - 2),
            iy = std::min(static_cast<int>(fy), ny - 2);
  double wx[4], dwx[4], wy[4], dwy[4];
  CatmullRom(fx - ix, wx, dwx);
  CatmullRom(fy - iy, wy, dwy);
  double v = 0, dvx = 0, dvy = 0;
  for (int a = 0; a < 4; ++a) {
    const int gx = std::clamp(ix - 1 + a, 0, nx - 1);
    for (int b = 0; b < 4; ++b) {
      const double f = map[gx * ny + std::clamp(iy - 1 + b, 0, ny - 1)];
      v += wx[a] * wy[b] * f;
      dvx += dwx[a] * wy[b] * f;
      dvy += wx[a] * dwy[b] * f;
    }
  }
  if (gradient) *gradient = Eigen::Vector2d(dvx / step, dvy / step);
  return v;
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
    // The noise about it, as a function of the position: a GP on the log squared residuals
    // (a weak arrival, far off or off the beam, is timed with more jitter than a strong one).
    if (options.progress)
      options.progress("receiver " + std::to_string(i + 1) + ": fitting the noise model");
    std::vector<double> residual(in.size(), 0), log_sq(in.size(), 0);
    double log_mean = 0;
    for (int k : keep) {
      double mu, v;
      gp1.Predict(in[k], &mu, &v);
      residual[k] = out[k] - mu;
      log_sq[k] = std::log(residual[k] * residual[k] + kResidualFloorM2) - kLogChi2Mean;
      log_mean += log_sq[k] / keep.size();
    }
    for (int k : keep) log_sq[k] -= log_mean;
    double log_var = 0;
    for (int k : keep) log_var += log_sq[k] * log_sq[k] / keep.size();
    GpHyperparameters hn;
    hn.length_x = hn.length_y = 2.0;
    hn.noise_var = kLogChi2Var;
    hn.signal_var = std::max(0.05, log_var - kLogChi2Var);
    const Samples nopt = Pick(in, log_sq, subset(keep, options.optimise_points, 40 + i));
    hn = GaussianProcess::Optimise(nopt.x, nopt.y, hn);
    const Samples nfin = Pick(in, log_sq, subset(keep, options.noise_points, 50 + i));
    m.noise_gps_[i] = GaussianProcess(nfin.x, nfin.y, hn);
    m.log_noise_mean_[i] = log_mean;
    m.heteroscedastic_ = true;
    std::vector<int> kept2;
    for (int k : keep) {
      double mu, v;
      gp1.Predict(in[k], &mu, &v);
      if (std::abs(residual[k]) < 4 * std::sqrt(v + m.NoiseVariance(i, in[k]))) kept2.push_back(k);
    }
    m.outliers_[i] = static_cast<int>(out.size() - kept2.size());
    const Samples fin = Pick(in, out, subset(kept2, options.model_points, 30 + i));
    m.gps_[i] = GaussianProcess(fin.x, fin.y, h);
    for (int k : kept2) pooled_ss += out[k] * out[k];
    pooled_n += kept2.size();
  }
  m.geometric_sigma_m_ = std::sqrt(pooled_ss / std::max<long>(1, pooled_n));
  // The part of the GP residuals that the receivers of one reading share: the mean correlation
  // of standardised residual pairs from the same reading (outlier echoes left out).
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
      e[i] = (tof * array.speed_of_sound_mps - mu) / std::sqrt(var);
      ok[i] = std::abs(e[i]) < 4;
    }
    for (int i = 0; i < kNumReceivers; ++i)
      for (int j = i + 1; j < kNumReceivers; ++j)
        if (ok[i] && ok[j]) {
          cov_sum += e[i] * e[j];
          ++cov_n;
        }
  }
  m.common_correlation_ = std::clamp(cov_n ? cov_sum / cov_n : 0.0, 0.0, 0.9);
  if (options.progress) options.progress("building prediction maps");
  m.BuildMaps();
  m.BuildHeardMaps(sweep);
  return m;
}

void SonarGprModel::BuildHeardMaps(const std::vector<SweepSample>& sweep) {
  // A Gaussian kernel over the sweep's grid (its points are 0.25 m apart in the default
  // sweep), with a prior of one half worth one reading where the sweep is sparse.
  constexpr double kBandwidthM = 0.6, kPriorWeight = 1.0;
  const int reach = static_cast<int>(std::ceil(3 * kBandwidthM / kVarStep));
  for (int i = 0; i < kNumReceivers; ++i) {
    std::vector<double> heard(var_nx_ * var_ny_, 0.5 * kPriorWeight),
        all(heard.size(), kPriorWeight);
    for (const SweepSample& s : sweep) {
      const bool echo = std::isfinite(s.reading.tof_s[i]);
      const int cx = static_cast<int>(std::lround((s.x_u - region_.x_min) / kVarStep));
      const int cy = static_cast<int>(std::lround((s.y_u - region_.y_min) / kVarStep));
      for (int gx = std::max(0, cx - reach); gx <= std::min(var_nx_ - 1, cx + reach); ++gx) {
        for (int gy = std::max(0, cy - reach); gy <= std::min(var_ny_ - 1, cy + reach); ++gy) {
          const double dx = region_.x_min + gx * kVarStep - s.x_u;
          const double dy = region_.y_min + gy * kVarStep - s.y_u;
          const double w = std::exp(-0.5 * (dx * dx + dy * dy) / (kBandwidthM * kBandwidthM));
          all[gx * var_ny_ + gy] += w;
          if (echo) heard[gx * var_ny_ + gy] += w;
        }
      }
    }
    heard_map_[i].resize(heard.size());
    for (size_t g = 0; g < heard.size(); ++g)
      heard_map_[i][g] = std::max(kMinHeard, heard[g] / all[g]);
  }
}

double SonarGprModel::HeardProbability(int i, const Eigen::Vector2d& p) const {
  if (heard_map_[i].empty()) return 1.0;
  const double cx = std::clamp(p.x(), region_.x_min, region_.x_max);
  const double cy = std::clamp(p.y(), region_.y_min, region_.y_max);
  const double v = Bicubic(heard_map_[i], var_nx_, var_ny_, kVarStep, region_, cx, cy);
  return std::clamp(v, kMinHeard, 1.0);
}

void SonarGprModel::BuildMaps() {
  mean_nx_ = static_cast<int>(std::ceil((region_.x_max - region_.x_min) / kMeanStep)) + 1;
  mean_ny_ = static_cast<int>(std::ceil((region_.y_max - region_.y_min) / kMeanStep)) + 1;
  var_nx_ = static_cast<int>(std::ceil((region_.x_max - region_.x_min) / kVarStep)) + 1;
  var_ny_ = static_cast<int>(std::ceil((region_.y_max - region_.y_min) / kVarStep)) + 1;
  // Grid lines; point (gx, gy) is stored at gx * ny + gy.
  auto line = [](int n, double from, double step) {
    Eigen::VectorXd v(n);
    for (int k = 0; k < n; ++k) v[k] = from + k * step;
    return v;
  };
  const Eigen::VectorXd mean_xs = line(mean_nx_, region_.x_min, kMeanStep);
  const Eigen::VectorXd mean_ys = line(mean_ny_, region_.y_min, kMeanStep);
  const Eigen::VectorXd var_xs = line(var_nx_, region_.x_min, kVarStep);
  const Eigen::VectorXd var_ys = line(var_ny_, region_.y_min, kVarStep);
  for (int i = 0; i < kNumReceivers; ++i) {
    Eigen::VectorXd mean, var;
    gps_[i].PredictGrid(mean_xs, mean_ys, &mean, nullptr);
    gps_[i].PredictGrid(var_xs, var_ys, nullptr, &var);
    if (heteroscedastic_) {
      // NoiseVariance on the grid, clamped to the region as it clamps a point.
      Eigen::VectorXd mu;
      noise_gps_[i].PredictGrid(var_xs.cwiseMin(region_.x_max), var_ys.cwiseMin(region_.y_max), &mu,
                                nullptr);
      var.array() += (log_noise_mean_[i] + mu.array()).exp();
    } else {
      var.array() += gps_[i].hyperparameters().noise_var;
    }
    mean_map_[i].assign(mean.data(), mean.data() + mean.size());
    var_map_[i].assign(var.data(), var.data() + var.size());
    var_floor_[i] = var.minCoeff();
  }
}

double SonarGprModel::NoiseVariance(int i, const Eigen::Vector2d& p) const {
  if (!heteroscedastic_) return gps_[i].hyperparameters().noise_var;
  const Eigen::Vector2d c(std::clamp(p.x(), region_.x_min, region_.x_max),
                          std::clamp(p.y(), region_.y_min, region_.y_max));
  double mu;
  noise_gps_[i].Predict(c, &mu, nullptr);  // the latent mean only: its variance is not used
  return std::exp(log_noise_mean_[i] + mu);
}

double SonarGprModel::CommonVariance(const std::array<double, kNumReceivers>& variances,
                                     unsigned mask) const {
  double smallest = 0;
  bool any = false;
  for (int i = 0; i < kNumReceivers; ++i) {
    if (!(mask & (1u << i))) continue;
    smallest = any ? std::min(smallest, variances[i]) : variances[i];
    any = true;
  }
  return common_variance_ + common_correlation_ * smallest;
}

void SonarGprModel::Predict(int i, const Eigen::Vector2d& p, double* mean, double* variance,
                            Eigen::Vector2d* gradient) const {
  Eigen::Vector2d geo_grad;
  const double geo = GeometricRange(receiver_y_[i], p, &geo_grad);
  const double cx = std::clamp(p.x(), region_.x_min, region_.x_max);
  const double cy = std::clamp(p.y(), region_.y_min, region_.y_max);
  Eigen::Vector2d correction_grad;
  const double v =
      Bicubic(mean_map_[i], mean_nx_, mean_ny_, kMeanStep, region_, cx, cy, &correction_grad);
  *mean = geo + v;
  if (gradient) {
    *gradient = geo_grad;
    // Outside the region the correction is held constant.
    if (p.x() == cx) gradient->x() += correction_grad.x();
    if (p.y() == cy) gradient->y() += correction_grad.y();
  }
  // Bicubic variance (the map holds the latent variance plus the noise's), never below the
  // smallest on the map: the spline can overshoot between cells.
  *variance =
      std::max(var_floor_[i], Bicubic(var_map_[i], var_nx_, var_ny_, kVarStep, region_, cx, cy));
}

void SonarGprModel::PredictExact(int i, const Eigen::Vector2d& p, double* mean,
                                 double* variance) const {
  double mu, var;
  gps_[i].Predict(p, &mu, &var);
  *mean = GeometricRange(receiver_y_[i], p, nullptr) + mu;
  *variance = var + NoiseVariance(i, p);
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

namespace {

// What ReadGp reads: the hyperparameters, then the training data.
void WriteGp(cv::FileStorage& fs, const GaussianProcess& gp) {
  const GpHyperparameters& h = gp.hyperparameters();
  fs << "length_x" << h.length_x << "length_y" << h.length_y << "signal_var" << h.signal_var
     << "noise_var" << h.noise_var;
  fs << "inputs"
     << "[:";
  for (int k = 0; k < gp.size(); ++k) fs << gp.inputs()(k, 0) << gp.inputs()(k, 1);
  fs << "]"
     << "targets"
     << "[:";
  for (int k = 0; k < gp.size(); ++k) fs << gp.targets()(k);
  fs << "]";
}

}  // namespace

void SonarGprModel::Save(const std::string& path, const std::string& description) const {
  const std::string tmp = FreshPathBeside(path, ".yaml");
  {
    cv::FileStorage fs(tmp, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) throw InputError(path, 0, "cannot create file");
    fs << "format" << kFormat << "version" << kVersion << "description" << description;
    fs << "region"
       << "[:" << region_.x_min << region_.x_max << region_.y_min << region_.y_max << "]";
    fs << "geometric_sigma_m" << geometric_sigma_m_ << "common_variance_m2" << common_variance_
       << "common_correlation" << common_correlation_;
    fs << "receivers"
       << "[";
    for (int i = 0; i < kNumReceivers; ++i) {
      fs << "{"
         << "y_offset_m" << receiver_y_[i] << "outliers_removed" << outliers_[i];
      WriteGp(fs, gps_[i]);
      if (heteroscedastic_) {
        fs << "heard"
           << "[:";
        for (double h : heard_map_[i]) fs << h;
        fs << "]";
        fs << "noise"
           << "{"
           << "log_mean" << log_noise_mean_[i];
        WriteGp(fs, noise_gps_[i]);
        fs << "}";
      }
      fs << "}";
    }
    fs << "]";
  }
  std::filesystem::rename(tmp, path);
}

namespace {

// A GP: its hyperparameters, and its training data, `inputs` (x_U, y_U pairs) and `targets`
// within [lo, hi]; `f` prefixes the field names in errors.
GaussianProcess ReadGp(const cv::FileNode& r, const std::string& f, const std::string& path,
                       double lo, double hi) {
  auto fail = [&](const std::string& field, const std::string& what) {
    return InputError(path, 0, "field '" + field + "': " + what);
  };
  GpHyperparameters h;
  h.length_x = YamlNumber(r["length_x"], path, f + "length_x", 1e-6, 1e6);
  h.length_y = YamlNumber(r["length_y"], path, f + "length_y", 1e-6, 1e6);
  h.signal_var = YamlNumber(r["signal_var"], path, f + "signal_var", 1e-15, 1e6);
  h.noise_var = YamlNumber(r["noise_var"], path, f + "noise_var", 1e-15, 1e6);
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
  // In order (in[i] walks from the start of the list each time).
  cv::FileNodeIterator input = in.begin(), target = out.begin();
  for (int k = 0; k < n; ++k, ++target) {
    x(k, 0) = YamlNumber(*input, path, f + "inputs", -100, 100);
    ++input;
    x(k, 1) = YamlNumber(*input, path, f + "inputs", -100, 100);
    ++input;
    y(k) = YamlNumber(*target, path, f + "targets", lo, hi);
  }
  try {
    return GaussianProcess(x, y, h);
  } catch (const std::runtime_error& e) {
    throw fail(f + "inputs", e.what());
  }
}

}  // namespace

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
  const double version = number(fs["version"], "version", 0, 1e6);
  if (version != 1 && version != kVersion) throw fail("version", "unsupported");
  SonarGprModel m;
  const cv::FileNode reg = fs["region"];
  if (!reg.isSeq() || reg.size() != 4) throw fail("region", "expected 4 numbers");
  m.region_ = {number(reg[0], "region[0]", -100, 100), number(reg[1], "region[1]", -100, 100),
               number(reg[2], "region[2]", -100, 100), number(reg[3], "region[3]", -100, 100)};
  if (!(m.region_.x_max > m.region_.x_min + 0.5 && m.region_.y_max > m.region_.y_min + 0.5))
    throw fail("region", "empty");
  m.geometric_sigma_m_ = number(fs["geometric_sigma_m"], "geometric_sigma_m", 1e-6, 10);
  m.common_variance_ = number(fs["common_variance_m2"], "common_variance_m2", 0, 100);
  m.heteroscedastic_ = version >= 2;
  if (m.heteroscedastic_)
    m.common_correlation_ = number(fs["common_correlation"], "common_correlation", 0, 0.99);
  const cv::FileNode rec = fs["receivers"];
  if (!rec.isSeq() || rec.size() != kNumReceivers) throw fail("receivers", "expected a list of 4");
  for (int i = 0; i < kNumReceivers; ++i) {
    const cv::FileNode r = rec[i];
    const std::string f = "receivers[" + std::to_string(i) + "].";
    if (!r.isMap()) throw fail("receivers[" + std::to_string(i) + "]", "must be a mapping");
    m.receiver_y_[i] = number(r["y_offset_m"], f + "y_offset_m", -10, 10);
    m.outliers_[i] =
        static_cast<int>(number(r["outliers_removed"], f + "outliers_removed", 0, 1e9));
    m.gps_[i] = ReadGp(r, f, path, -100, 100);
    if (m.common_variance_ >= m.gps_[i].hyperparameters().noise_var)
      throw fail("common_variance_m2", "must be below every receiver's noise_var");
    if (m.heteroscedastic_) {
      const cv::FileNode nn = r["noise"];
      const std::string g = f + "noise.";
      if (!nn.isMap()) throw fail(f + "noise", "missing or not a mapping");
      m.log_noise_mean_[i] = number(nn["log_mean"], g + "log_mean", -50, 10);
      // A log variance: within +-50 of the mean is already absurd.
      m.noise_gps_[i] = ReadGp(nn, g, path, -50, 50);
    }
  }
  m.BuildMaps();
  if (m.heteroscedastic_) {
    for (int i = 0; i < kNumReceivers; ++i) {
      const std::string f = "receivers[" + std::to_string(i) + "].heard";
      const cv::FileNode h = rec[i]["heard"];
      const size_t cells = static_cast<size_t>(m.var_nx_) * m.var_ny_;
      if (!h.isSeq() || h.size() != cells)
        throw fail(f, "expected " + std::to_string(cells) + " numbers (the region's 0.2 m grid)");
      m.heard_map_[i].resize(cells);
      size_t g = 0;
      for (const cv::FileNode cell : h) m.heard_map_[i][g++] = number(cell, f, kMinHeard, 1);
    }
  }
  return m;
}

}  // namespace camsonar
