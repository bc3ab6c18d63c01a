#include "vision/kcf_tracker.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#include <sstream>
#include <stdexcept>

#include "io/input_error.h"
#include "io/yaml_file.h"
#include "vision/features.h"

namespace camsonar {
namespace {

// The window of `crop` pixels centred (sub-pixel) at `centre`, resampled to `out` pixels,
// borders replicated. One bilinear warp whose cost follows the output, not the crop.
cv::Mat SampleWindow(const cv::Mat& frame, const cv::Point2d& centre, cv::Size2d crop,
                     cv::Size out) {
  const double sx = std::max(crop.width, 1.0) / out.width,
               sy = std::max(crop.height, 1.0) / out.height;
  // Inverse map: source = centre + (destination - destination centre) * scale.
  const cv::Mat M = (cv::Mat_<double>(2, 3) << sx, 0, centre.x - sx * (out.width - 1) / 2.0, 0, sy,
                     centre.y - sy * (out.height - 1) / 2.0);
  cv::Mat patch;
  cv::warpAffine(frame, patch, M, out, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REPLICATE);
  return patch;
}

cv::Mat ComplexDivide(const cv::Mat& a, const cv::Mat& b, double lambda) {
  cv::Mat out(a.size(), CV_32FC2);
  for (int i = 0; i < a.rows; ++i) {
    const cv::Vec2f* pa = a.ptr<cv::Vec2f>(i);
    const cv::Vec2f* pb = b.ptr<cv::Vec2f>(i);
    cv::Vec2f* po = out.ptr<cv::Vec2f>(i);
    for (int j = 0; j < a.cols; ++j) {
      const float br = pb[j][0] + static_cast<float>(lambda), bi = pb[j][1];
      const float d = br * br + bi * bi;
      po[j] = cv::Vec2f((pa[j][0] * br + pa[j][1] * bi) / d, (pa[j][1] * br - pa[j][0] * bi) / d);
    }
  }
  return out;
}

// Sub-cell peak position along one axis from three samples: a parabola through their logarithms
// (exact for the Gaussian-shaped peak the regression target asks for), or through the values
// themselves when a neighbour is not positive.
double Parabola(double left, double centre, double right) {
  if (left > 0 && centre > 0 && right > 0) {
    left = std::log(left);
    right = std::log(right);
    centre = std::log(centre);
  }
  const double d = left - 2 * centre + right;
  return std::abs(d) < 1e-12 ? 0.0 : std::clamp(0.5 * (left - right) / d, -0.5, 0.5);
}

// YAML names of ColorNamesReduction, in the enum's order.

}  // namespace

TrackerOptions TrackerOptions::Load(const std::string& path) {
  const cv::FileStorage fs = OpenYaml(path, "tracker options file");
  return FromYaml(fs.root(), path, "");
}

TrackerOptions TrackerOptions::FromYaml(const cv::FileNode& node, const std::string& path,
                                        const std::string& section) {
  TrackerOptions o;
  YamlFields f(node, path, section);
  VisitFields(&o, &f);
  f.RejectUnknown();
  return o;
}

std::string TrackerOptions::ToString() const {
  std::ostringstream s;
  s << "cell " << cell << ", padding " << padding << ", lambda " << lambda << ", kernel_sigma "
    << kernel_sigma << ", output_sigma_factor " << output_sigma_factor << ", interp " << interp
    << ", template_max_cells " << template_max_cells << ", color_names " << color_names
    << ", color_names_reduction " << NameOf(ColorNamesReductionNames(), color_names_reduction)
    << ", color_names_pca_rate " << color_names_pca_rate << ", pce_threshold " << pce_threshold
    << (pce_relative ? " (relative: lost ratio " + std::to_string(pce_lost_ratio).substr(0, 4) +
                           ", learn ratio " + std::to_string(pce_learn_ratio).substr(0, 4) +
                           ", floor " + std::to_string(pce_floor).substr(0, 4) + ")"
                     : std::string(" (fixed)"))
    << ", reacquire_pce " << reacquire_pce << ", reacquire_radius " << reacquire_radius
    << ", people_detector " << people_detector << " (after " << people_after_lost
    << " lost frames, radius " << people_search_radius << " + " << people_radius_growth
    << " a frame up to " << people_search_radius_max << ", " << people_detector_px << " px, hit "
    << people_hit_threshold << "), color_names_max_distance " << color_names_max_distance
    << ", scales " << num_scales << " x " << scale_step << ", prior_gate " << prior_gate << ", q_c "
    << q_c;
  return s.str();
}

struct KcfTracker::PeopleDetector {
  cv::HOGDescriptor hog;
  PeopleDetector() { hog.setSVMDetector(cv::HOGDescriptor::getDefaultPeopleDetector()); }
};

KcfTracker::KcfTracker(const TrackerOptions& options, const CameraModel& camera)
    : o_(options), camera_(camera) {}
KcfTracker::~KcfTracker() = default;
KcfTracker::KcfTracker(KcfTracker&&) noexcept = default;

std::vector<cv::Point2d> KcfTracker::PeopleCandidates(const cv::Mat& frame,
                                                      const cv::Point2d& around, double radius) {
  if (!people_) people_ = std::make_unique<PeopleDetector>();
  const cv::Size win = people_->hog.winSize;  // 64 x 128
  const double w = target_.width * scale_, h = target_.height * scale_;
  const double f = o_.people_detector_px / h;  // resampling that makes the target that tall
  const double r = (radius >= 0 ? radius : o_.people_search_radius) * w;
  const cv::Rect want(cv::Point(static_cast<int>(std::floor(around.x - w / 2 - r)),
                                static_cast<int>(std::floor(around.y - h / 2 - r))),
                      cv::Point(static_cast<int>(std::ceil(around.x + w / 2 + r)),
                                static_cast<int>(std::ceil(around.y + h / 2 + r))));
  const cv::Rect roi = want & cv::Rect(0, 0, frame.cols, frame.rows);
  if (roi.width < 2 || roi.height < 2) return {};
  // A region too large to search quickly (a huge box) is not searched.
  if (static_cast<double>(want.width) * want.height * f * f > (1 << 20)) return {};
  cv::Size size(static_cast<int>(std::lround(roi.width * f)),
                static_cast<int>(std::lround(roi.height * f)));
  cv::Mat image;
  cv::resize(frame(roi), image, size, 0, 0, cv::INTER_LINEAR);
  // The part of the region off the image is its edge replicated: the detector's window needs
  // a margin around a person, and a walker cut by the image's border has none.
  const int pad_left = static_cast<int>(std::lround((roi.x - want.x) * f)),
            pad_top = static_cast<int>(std::lround((roi.y - want.y) * f));
  cv::copyMakeBorder(image, image, pad_top,
                     static_cast<int>(std::lround((want.br().y - roi.br().y) * f)), pad_left,
                     static_cast<int>(std::lround((want.br().x - roi.br().x) * f)),
                     cv::BORDER_REPLICATE);
  if (image.cols < win.width || image.rows < win.height)
    cv::copyMakeBorder(image, image, 0, std::max(0, win.height - image.rows), 0,
                       std::max(0, win.width - image.cols), cv::BORDER_REPLICATE);
  const double origin_x = roi.x - pad_left / f, origin_y = roi.y - pad_top / f;
  std::vector<cv::Point> found;
  std::vector<double> weights;
  people_->hog.detect(image, found, weights, o_.people_hit_threshold, cv::Size(8, 8));
  std::vector<size_t> order(found.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return weights[a] > weights[b]; });
  std::vector<cv::Point2d> out;
  for (size_t i : order)
    out.emplace_back(origin_x + (found[i].x + win.width / 2.0) / f,
                     origin_y + (found[i].y + win.height / 2.0) / f);
  return out;
}

std::vector<double> KcfTracker::MeanColorNames(const cv::Mat& frame,
                                               const cv::Point2d& centre) const {
  // At most 32 x 64 samples: the mean, not the detail, is wanted.
  const cv::Size2d box(target_.width * scale_, target_.height * scale_);
  const double shrink = std::max(1.0, std::max(box.width / 32, box.height / 64));
  const cv::Mat patch = SampleWindow(frame, centre, box,
                                     cv::Size(std::max(4, static_cast<int>(box.width / shrink)),
                                              std::max(4, static_cast<int>(box.height / shrink))));
  const float* table = ColorNamesTable();
  std::vector<double> mean(kColorNameDims, 0.0);
  for (int y = 0; y < patch.rows; ++y)
    for (int x = 0; x < patch.cols; ++x) {
      const cv::Vec3b p = patch.at<cv::Vec3b>(y, x);
      const float* row =
          table + static_cast<size_t>(ColorNamesRow(p[2], p[1], p[0])) * kColorNameDims;
      for (int d = 0; d < kColorNameDims; ++d) mean[d] += row[d];
    }
  for (double& v : mean) v /= static_cast<double>(patch.total());
  return mean;
}

void KcfTracker::RawFeatures(const cv::Mat& frame, const cv::Point2d& centre, double scale,
                             std::vector<cv::Mat>* hog, std::vector<cv::Mat>* names) const {
  const cv::Mat resized = SampleWindow(
      frame, centre, cv::Size2d(window_.width * scale, window_.height * scale), template_px_);
  *hog = ComputeFhog(resized, o_.cell);
  names->clear();
  if (o_.color_names) *names = ComputeColorNames(resized, o_.cell);
}

std::vector<cv::Mat> KcfTracker::Channels(std::vector<cv::Mat> f,
                                          const std::vector<cv::Mat>& names) const {
  if (o_.color_names) {
    for (cv::Mat& c : ReduceColorNames(names, cn_projection_)) f.push_back(c);
  }
  for (cv::Mat& c : f) c = c.mul(hann_);
  return f;
}

std::vector<cv::Mat> KcfTracker::Features(const cv::Mat& frame, const cv::Point2d& centre,
                                          double scale) const {
  std::vector<cv::Mat> hog, names;
  RawFeatures(frame, centre, scale, &hog, &names);
  return Channels(std::move(hog), names);
}

void KcfTracker::UpdateColorNamesProjection(const std::vector<cv::Mat>& names, double rate) {
  // Adaptive colour attributes: the appearance's 10-D Color Names are interpolated like the
  // model; the projection is the 2 leading eigenvectors of a covariance that blends the
  // appearance's (weight color_names_pca_rate) with the past projections' (B diag(l) B^T),
  // so the basis turns slowly and the learned filter stays meaningful.
  const bool first = rate >= 1.0 || cn_appearance_.empty();
  if (first) {
    cn_appearance_.resize(names.size());
    for (size_t k = 0; k < names.size(); ++k) cn_appearance_[k] = names[k].clone();
  } else {
    for (size_t k = 0; k < names.size(); ++k)
      cn_appearance_[k] = (1 - rate) * cn_appearance_[k] + rate * names[k];
  }
  using Matrix10 = Eigen::Matrix<double, 10, 10>;
  const int n = static_cast<int>(cn_appearance_[0].total());
  Eigen::Matrix<double, Eigen::Dynamic, 10> X(n, 10);
  for (int k = 0; k < kColorNameDims; ++k) {
    const float* p = cn_appearance_[k].ptr<float>();
    for (int i = 0; i < n; ++i) X(i, k) = p[i];
  }
  X.rowwise() -= X.colwise().mean();
  const Matrix10 C = X.transpose() * X / std::max(1, n - 1);
  const double mu = o_.color_names_pca_rate;
  const Matrix10 R = first ? C : Matrix10((1 - mu) * cn_covariance_ + mu * C);
  const Eigen::SelfAdjointEigenSolver<Matrix10> eig(R);  // ascending eigenvalues
  const Eigen::Matrix<double, 10, 2> B = eig.eigenvectors().rightCols<2>();
  const Matrix10 kept = B * eig.eigenvalues().tail<2>().asDiagonal() * B.transpose();
  cn_covariance_ = first ? kept : Matrix10((1 - mu) * cn_covariance_ + mu * kept);
  cn_projection_.create(kColorNameDims, 2, CV_32F);
  for (int k = 0; k < kColorNameDims; ++k)
    for (int d = 0; d < 2; ++d) cn_projection_.at<float>(k, d) = static_cast<float>(B(k, d));
}

cv::Mat KcfTracker::KernelCorrelation(const std::vector<cv::Mat>& xf,
                                      const std::vector<cv::Mat>& yf, double xx, double yy) const {
  // Gaussian kernel over all channels, in the Fourier domain (KCF).
  cv::Mat sum = cv::Mat::zeros(cells_, CV_32FC2), prod;
  for (size_t c = 0; c < xf.size(); ++c) {
    cv::mulSpectrums(xf[c], yf[c], prod, 0, true);
    sum += prod;
  }
  cv::Mat xy;
  cv::idft(sum, xy, cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
  const double n = static_cast<double>(cells_.area()) * xf.size();
  cv::Mat d = (xx + yy - 2 * xy) / n;
  cv::max(d, 0, d);
  cv::Mat k;
  cv::exp(-d / (o_.kernel_sigma * o_.kernel_sigma), k);
  return k;
}

void KcfTracker::Train(const cv::Mat& frame, const cv::Point2d& centre, double rate) {
  std::vector<cv::Mat> hog, names;
  RawFeatures(frame, centre, scale_, &hog, &names);
  const bool adaptive =
      o_.color_names && o_.color_names_reduction == ColorNamesReduction::kAdaptivePca;
  if (adaptive) UpdateColorNamesProjection(names, rate);
  const size_t num_hog = hog.size();
  std::vector<cv::Mat> x = Channels(std::move(hog), names);
  std::vector<cv::Mat> xf(x.size());
  double xx = 0;
  for (size_t c = 0; c < x.size(); ++c) {
    xx += cv::norm(x[c], cv::NORM_L2SQR);
    cv::dft(x[c], xf[c], cv::DFT_COMPLEX_OUTPUT);
  }
  cv::Mat k = KernelCorrelation(xf, xf, xx, xx), kf;
  cv::dft(k, kf, cv::DFT_COMPLEX_OUTPUT);
  const cv::Mat alphaf = ComplexDivide(yf_, kf, o_.lambda);  // eq. (alpha)
  if (rate >= 1.0 || model_xf_.empty()) {
    model_xf_ = xf;
    model_alphaf_ = alphaf;
    model_xx_ = xx;
    return;
  }
  for (size_t c = 0; c < xf.size(); ++c) model_xf_[c] = (1 - rate) * model_xf_[c] + rate * xf[c];
  if (adaptive) {
    // The template's Color Names are the learned appearance seen through the new projection.
    const std::vector<cv::Mat> reduced = ReduceColorNames(cn_appearance_, cn_projection_);
    for (size_t d = 0; d < reduced.size(); ++d)
      cv::dft(reduced[d].mul(hann_), model_xf_[num_hog + d], cv::DFT_COMPLEX_OUTPUT);
  }
  model_alphaf_ = (1 - rate) * model_alphaf_ + rate * alphaf;
  // |x|^2 of the interpolated model, by Parseval.
  double s = 0;
  for (const cv::Mat& f : model_xf_) s += cv::norm(f, cv::NORM_L2SQR);
  model_xx_ = s / cells_.area();
}

KcfTracker::Detection KcfTracker::Detect(const cv::Mat& frame, const cv::Point2d& centre,
                                         cv::Mat* response) {
  std::vector<cv::Mat> z = Features(frame, centre, scale_);
  std::vector<cv::Mat> zf(z.size());
  double zz = 0;
  for (size_t c = 0; c < z.size(); ++c) {
    zz += cv::norm(z[c], cv::NORM_L2SQR);
    cv::dft(z[c], zf[c], cv::DFT_COMPLEX_OUTPUT);
  }
  cv::Mat k = KernelCorrelation(zf, model_xf_, zz, model_xx_), kf, prod, r;
  cv::dft(k, kf, cv::DFT_COMPLEX_OUTPUT);
  cv::mulSpectrums(model_alphaf_, kf, prod, 0, false);
  cv::idft(prod, r, cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);  // eq. (tracking)
  double peak;
  cv::Point loc;
  cv::minMaxLoc(r, nullptr, &peak, nullptr, &loc);
  const int W = r.cols, H = r.rows;
  auto at = [&](int y, int x) {
    return static_cast<double>(r.at<float>((y + H) % H, (x + W) % W));
  };
  double px = loc.x + Parabola(at(loc.y, loc.x - 1), peak, at(loc.y, loc.x + 1));
  double py = loc.y + Parabola(at(loc.y - 1, loc.x), peak, at(loc.y + 1, loc.x));
  if (px > W / 2.0) px -= W;
  if (py > H / 2.0) py -= H;
  // Cells to pixels: the crop (window x scale) over the template.
  const double crop_w = window_.width * scale_, crop_h = window_.height * scale_;
  Detection d;
  d.centre = centre + cv::Point2d(px * o_.cell * crop_w / template_px_.width,
                                  py * o_.cell * crop_h / template_px_.height);
  d.peak = peak;
  d.pce = peak * peak / std::max(1e-30, cv::norm(r, cv::NORM_L2SQR));  // eqs. (PCE, Ey)
  if (response) *response = r;
  return d;
}

cv::Mat KcfTracker::ScaleSample(const cv::Mat& frame, const cv::Point2d& centre) const {
  const int S = o_.num_scales;
  cv::Mat out;
  for (int i = 0; i < S; ++i) {
    const double s = scale_ * scale_factors_[i];
    const cv::Mat resized = SampleWindow(
        frame, centre, cv::Size2d(target_.width * s, target_.height * s), scale_model_px_);
    const std::vector<cv::Mat> f = ComputeFhog(resized, 4);
    if (out.empty()) out.create(static_cast<int>(f.size() * f[0].total()), S, CV_32F);
    int row = 0;
    for (const cv::Mat& c : f)
      for (int k = 0; k < static_cast<int>(c.total()); ++k)
        out.at<float>(row++, i) = c.ptr<float>()[k] * scale_hann_.at<float>(0, i);
  }
  return out;
}

void KcfTracker::TrainScale(const cv::Mat& xsf, double peak_index, double rate) {
  // The sample's scales are relative to the scale it was taken at; the target sits at
  // peak_index among them, so that is where the label peaks.
  const int S = o_.num_scales;
  const double ss = std::sqrt(static_cast<double>(S)) * o_.scale_sigma_factor;
  cv::Mat ys(1, S, CV_32F), ysf;
  for (int i = 0; i < S; ++i)
    ys.at<float>(0, i) =
        static_cast<float>(std::exp(-0.5 * std::pow(i - peak_index, 2) / (ss * ss)));
  cv::dft(ys, ysf, cv::DFT_ROWS | cv::DFT_COMPLEX_OUTPUT);
  cv::Mat yrep = cv::repeat(ysf, xsf.rows, 1), num, mag;
  cv::mulSpectrums(xsf, yrep, num, cv::DFT_ROWS, true);  // F conj(Y): DSST's A, conjugated
  cv::mulSpectrums(xsf, xsf, mag, cv::DFT_ROWS, true);
  cv::Mat den;
  cv::reduce(mag, den, 0, cv::REDUCE_SUM);
  if (rate >= 1.0 || scale_num_.empty()) {
    scale_num_ = num;
    scale_den_ = den;
  } else {
    scale_num_ = (1 - rate) * scale_num_ + rate * num;
    scale_den_ = (1 - rate) * scale_den_ + rate * den;
  }
}

double KcfTracker::DetectScale(const cv::Mat& frame, const cv::Point2d& centre, double* spread,
                               cv::Mat* sample_f, double* peak_index) const {
  cv::Mat zs = ScaleSample(frame, centre), zsf, prod, sum;
  cv::dft(zs, zsf, cv::DFT_ROWS | cv::DFT_COMPLEX_OUTPUT);
  *sample_f = zsf;
  cv::mulSpectrums(zsf, scale_num_, prod, cv::DFT_ROWS, true);
  cv::reduce(prod, sum, 0, cv::REDUCE_SUM);
  const cv::Mat ratio = ComplexDivide(sum, scale_den_, o_.scale_lambda);
  cv::Mat r;
  cv::idft(ratio, r, cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
  cv::Point loc;
  double peak;
  cv::minMaxLoc(r, nullptr, &peak, nullptr, &loc);
  const int S = r.cols;
  const int i = loc.x;
  double idx = i;
  if (i > 0 && i + 1 < S) idx += Parabola(r.at<float>(0, i - 1), peak, r.at<float>(0, i + 1));
  // The response, clipped at zero, read as a distribution over log-scale: its spread around the
  // peak is sigma_2D (in units of scale, relative).
  double w = 0, m2 = 0;
  for (int k = 0; k < S; ++k) {
    const double v = std::max(0.0f, r.at<float>(0, k));
    w += v;
    m2 += v * (k - idx) * (k - idx);
  }
  *spread = std::log(o_.scale_step) * std::sqrt(m2 / std::max(w, 1e-12));
  *peak_index = idx;
  const double centre_idx = (S - 1) / 2.0;
  return std::pow(o_.scale_step, idx - centre_idx);
}

void KcfTracker::Init(const cv::Mat& frame, const PixelBox& box) {
  // Hostile boxes (60,000 px, 1e300, off the image) would size buffers or reach OpenCV's
  // assertions: the box must overlap the frame and be at most twice its size.
  if (frame.empty() || frame.type() != CV_8UC3)
    throw std::invalid_argument("the tracker needs a 3-channel 8-bit frame");
  if (!(std::isfinite(box.u) && std::isfinite(box.v) && box.w > 0 && box.h > 0 &&
        box.w <= 2.0 * frame.cols && box.h <= 2.0 * frame.rows && box.u + box.w / 2 > 0 &&
        box.u - box.w / 2 < frame.cols && box.v + box.h / 2 > 0 &&
        box.v - box.h / 2 < frame.rows)) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "initial box (centre %.6g, %.6g, size %.6g x %.6g px) must overlap the %dx%d "
                  "frame and be at most twice its size",
                  box.u, box.v, box.w, box.h, frame.cols, frame.rows);
    throw std::invalid_argument(buf);
  }
  target_ = cv::Size2d(std::max(box.w, 8.0), std::max(box.h, 8.0));
  window_ = cv::Size2d(target_.width * (1 + o_.padding), target_.height * (1 + o_.padding));
  // The template cap: cost does not grow with the box.
  const double cap = o_.cell * o_.template_max_cells;
  const double shrink = std::max(1.0, std::max(window_.width, window_.height) / cap);
  auto cells = [&](double px) {
    return std::max(4, 2 * static_cast<int>(std::round(px / shrink / o_.cell / 2)));
  };
  cells_ = cv::Size(cells(window_.width), cells(window_.height));
  template_px_ = cv::Size(cells_.width * o_.cell, cells_.height * o_.cell);
  cv::createHanningWindow(hann_, cells_, CV_32F);
  // Gaussian regression target, peak at the origin (circularly shifted).
  const double sigma =
      std::sqrt(target_.width * target_.height) * o_.output_sigma_factor / (shrink * o_.cell);
  cv::Mat y(cells_, CV_32F);
  for (int i = 0; i < cells_.height; ++i)
    for (int j = 0; j < cells_.width; ++j) {
      const int di = i <= cells_.height / 2 ? i : i - cells_.height,
                dj = j <= cells_.width / 2 ? j : j - cells_.width;
      y.at<float>(i, j) =
          static_cast<float>(std::exp(-0.5 * (di * di + dj * dj) / (sigma * sigma)));
    }
  cv::dft(y, yf_, cv::DFT_COMPLEX_OUTPUT);
  scale_ = 1.0;
  centre_ = cv::Point2d(box.u, box.v);
  cn_projection_.release();
  cn_appearance_.clear();
  if (o_.color_names && o_.color_names_reduction == ColorNamesReduction::kPcaAtInit) {
    // The 2 principal directions of the target's 10-D Color Names in the first frame, from at
    // most 256 x 512 samples (every pixel of any box a person makes in a normal frame).
    const double shrink = std::max(1.0, std::max(target_.width / 256.0, target_.height / 512.0));
    const cv::Mat patch =
        SampleWindow(frame, centre_, target_,
                     cv::Size(std::max(8, static_cast<int>(target_.width / shrink)),
                              std::max(8, static_cast<int>(target_.height / shrink))));
    const float* table = ColorNamesTable();
    cv::Mat samples(static_cast<int>(patch.total()), kColorNameDims, CV_32F);
    int k = 0;
    for (int y = 0; y < patch.rows; ++y)
      for (int x = 0; x < patch.cols; ++x, ++k) {
        const cv::Vec3b p = patch.at<cv::Vec3b>(y, x);
        std::memcpy(samples.ptr<float>(k),
                    table + static_cast<size_t>(ColorNamesRow(p[2], p[1], p[0])) * kColorNameDims,
                    kColorNameDims * sizeof(float));
      }
    const cv::PCA pca(samples, cv::noArray(), cv::PCA::DATA_AS_ROW, 2);
    cn_projection_ = pca.eigenvectors.t();  // 10 x 2
    cn_projection_.convertTo(cn_projection_, CV_32F);
  }
  model_xf_.clear();
  recent_pce_.clear();
  velocity_ = cv::Point2d(0, 0);
  cn_reference_.clear();
  lost_run_ = 0;
  if (o_.color_names_max_distance < 1) cn_reference_ = MeanColorNames(frame, centre_);
  Train(frame, centre_, 1.0);
  // DSST.
  const int S = o_.num_scales;
  scale_factors_.resize(S);
  for (int i = 0; i < S; ++i) scale_factors_[i] = std::pow(o_.scale_step, i - (S - 1) / 2.0);
  scale_hann_.create(1, S, CV_32F);
  for (int i = 0; i < S; ++i) {
    scale_hann_.at<float>(0, i) =
        S == 1 ? 1.0f : static_cast<float>(0.5 * (1 - std::cos(2 * M_PI * i / (S - 1))));
  }
  const double f = std::sqrt(o_.scale_model_max_area / (target_.width * target_.height));
  scale_model_px_ = cv::Size(std::max(8, 4 * static_cast<int>(std::round(target_.width * f / 4))),
                             std::max(8, 4 * static_cast<int>(std::round(target_.height * f / 4))));
  scale_num_.release();
  cv::Mat xsf;
  cv::dft(ScaleSample(frame, centre_), xsf, cv::DFT_ROWS | cv::DFT_COMPLEX_OUTPUT);
  TrainScale(xsf, (S - 1) / 2.0, 1.0);
}

double KcfTracker::ReferencePce() const {
  if (!o_.pce_relative || recent_pce_.empty()) return 0;
  std::vector<double> v = recent_pce_;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double KcfTracker::PceThreshold(double ratio, double reference) const {
  if (!o_.pce_relative) return o_.pce_threshold;
  if (reference <= 0) return o_.pce_floor;  // the first update sets the reference
  return std::clamp(ratio * reference, o_.pce_floor, o_.pce_threshold);
}

TrackerOutput KcfTracker::Update(const cv::Mat& frame, const TrackerPrior* prior) {
  if (frame.empty() || frame.type() != CV_8UC3)
    throw std::invalid_argument("the tracker needs a 3-channel 8-bit frame");
  // A prior that is not finite, or points absurdly far off the image (an estimate collapsed
  // onto the camera), says nothing: it is ignored rather than followed.
  const double reach = 10.0 * (frame.cols + frame.rows);
  const bool use_prior = prior && prior->valid && prior->uv.allFinite() &&
                         prior->covariance.allFinite() && std::abs(prior->uv.x()) < reach &&
                         std::abs(prior->uv.y()) < reach && std::isfinite(prior->scale) &&
                         std::isfinite(prior->scale_sigma);
  const Eigen::Matrix2d gate_cov =
      use_prior ? Eigen::Matrix2d(prior->covariance + 4.0 * Eigen::Matrix2d::Identity())
                : Eigen::Matrix2d::Identity();
  const Eigen::Matrix2d gate_info = gate_cov.inverse();
  auto gated_in = [&](const cv::Point2d& c) {
    if (!use_prior) return true;
    const Eigen::Vector2d e(c.x - prior->uv.x(), c.y - prior->uv.y());
    return e.dot(gate_info * e) <= o_.prior_gate;
  };
  TrackerOutput out;
  const double smoothing = use_prior ? o_.prior_velocity_smoothing : o_.velocity_smoothing;
  const cv::Point2d predicted = smoothing > 0 ? centre_ + velocity_ : centre_;
  Detection det = Detect(frame, predicted, &response_);
  // With a prior to confirm it, a detection inside the gate counts from the lower re-acquisition
  // threshold (a person emerging from behind an occluder); models learn only above pce_threshold.
  // A weak detection (reacquire_pce <= PCE < pce_threshold) must also lie within
  // reacquire_radius box widths of the prediction: when the prior is wide, a weak peak
  // somewhere in its gate is more likely clutter than the person.
  const double weak_radius = o_.reacquire_radius * target_.width * scale_;
  const double reference = ReferencePce();
  const double lost_threshold = PceThreshold(o_.pce_lost_ratio, reference),
               learn_threshold = PceThreshold(o_.pce_learn_ratio, reference);
  // Without a prior, a peak whose centre is off the image is not the person in view, whatever
  // its PCE: the window there is mostly the image's replicated border, and a track that slides
  // onto it stays there. (With a prior the front end's box gate refuses such a measurement, and
  // the track may follow a person out of view and back.)
  auto in_image = [&](const cv::Point2d& c) {
    return use_prior || (c.x >= 0 && c.y >= 0 && c.x < frame.cols && c.y < frame.rows);
  };
  auto accepted = [&](const Detection& d) {
    if (!in_image(d.centre) || !gated_in(d.centre)) return false;
    if (d.pce >= lost_threshold) return true;
    if (!use_prior || d.pce < o_.reacquire_pce) return false;
    return std::hypot(d.centre.x - prior->uv.x(), d.centre.y - prior->uv.y()) <= weak_radius;
  };
  // Without a prior nothing else says a peak is the person: it must have the target's colours.
  auto colours_match = [&](const Detection& d) {
    if (use_prior || cn_reference_.empty()) return true;
    const std::vector<double> m = MeanColorNames(frame, d.centre);
    double tv = 0;
    for (int k = 0; k < kColorNameDims; ++k) tv += std::abs(m[k] - cn_reference_[k]);
    return 0.5 * tv <= o_.color_names_max_distance;
  };
  bool ok = accepted(det);
  if (!ok) {
    // Re-detection: a grid of windows around the prior's prediction (spread by its
    // uncertainty) or, without one, around the last position.
    const cv::Point2d around = use_prior ? cv::Point2d(prior->uv.x(), prior->uv.y()) : predicted;
    const double sx = use_prior
                          ? std::max(0.5 * window_.width * scale_,
                                     2 * std::sqrt(prior->covariance(0, 0)) / o_.redetect_grid)
                          : 0.5 * window_.width * scale_;
    const double sy = use_prior
                          ? std::max(0.5 * window_.height * scale_,
                                     2 * std::sqrt(prior->covariance(1, 1)) / o_.redetect_grid)
                          : 0.5 * window_.height * scale_;
    const int g = o_.redetect_grid;
    std::vector<cv::Point2d> candidates;
    for (int i = 0; i < g; ++i)
      for (int j = 0; j < g; ++j)
        candidates.push_back(around +
                             cv::Point2d((j - (g - 1) / 2.0) * sx, (i - (g - 1) / 2.0) * sy));
    const size_t num_grid = candidates.size();
    const double people_threshold = PceThreshold(o_.people_pce_ratio, reference);
    if (!use_prior && o_.people_detector && lost_run_ >= o_.people_after_lost) {
      // At most 4 people, strongest first: each costs a correlation.
      const double radius =
          std::max(o_.people_search_radius,
                   std::min(o_.people_search_radius_max,
                            o_.people_search_radius +
                                o_.people_radius_growth * (lost_run_ - o_.people_after_lost)));
      std::vector<cv::Point2d> people = PeopleCandidates(frame, around, radius);
      if (people.size() > 4) people.resize(4);
      candidates.insert(candidates.end(), people.begin(), people.end());
    }
    Detection best;
    for (size_t i = 0; i < candidates.size(); ++i) {
      const Detection d = Detect(frame, candidates[i], nullptr);
      const bool passes =
          i < num_grid ? accepted(d) : in_image(d.centre) && d.pce >= people_threshold;
      if (passes && d.pce > best.pce && colours_match(d)) best = d;
    }
    if (best.pce > 0) {
      det = best;
      ok = true;
      out.redetected = true;
    } else if (!use_prior && o_.pce_weak_ratio < o_.pce_lost_ratio && in_image(det.centre) &&
               det.pce >= PceThreshold(o_.pce_weak_ratio, reference)) {
      ok = true;  // weak, but nothing better anywhere near: still the person
    } else if (!use_prior && o_.people_detector && o_.people_verify_ratio < o_.pce_lost_ratio &&
               in_image(det.centre) && det.pce >= PceThreshold(o_.people_verify_ratio, reference) &&
               colours_match(det)) {
      // Weak, but a person stands there: the detector confirms it.
      const double w = target_.width * scale_;
      for (const cv::Point2d& p : PeopleCandidates(frame, det.centre, 0.5)) {
        if (std::hypot(p.x - det.centre.x, p.y - det.centre.y) <= 0.25 * w) {
          ok = true;
          break;
        }
      }
    }
  }
  out.pce = det.pce;
  out.peak = det.peak;
  if (ok) {
    if (smoothing > 0) velocity_ = (1 - smoothing) * velocity_ + smoothing * (det.centre - centre_);
    centre_ = det.centre;
    double spread = 0;
    cv::Mat scale_sample_f;
    double peak_index;
    const double rel = DetectScale(frame, centre_, &spread, &scale_sample_f, &peak_index);
    out.s2d = scale_ * rel;
    out.sigma2d = std::max(1e-6, out.s2d * spread);
    out.sk = out.s2d;
    if (use_prior && prior->scale_sigma > 0) {  // eq. (scale)
      const double s3 = prior->scale, q3 = prior->scale_sigma, q2 = out.sigma2d;
      out.sk = (out.s2d / q2 + s3 / q3) * q2 * q3 / (q2 + q3);
    }
    scale_ = std::clamp(out.sk, 0.2, 5.0);
    const bool learn = det.pce >= learn_threshold;  // eq. (PCE): no update under occlusion
    // The reference is the track's confident view. Without a prior it must also follow a view
    // that fades as the walker turns (nothing else re-finds the walker), so every tracked frame
    // counts. With a prior, frames the model does not learn from (partly hidden, or clutter
    // held while the person is out of view) would drag the reference down with them: on a
    // rendered run the lost threshold fell from 0.10 to the floor within 1.5 s of the person
    // leaving the view, and the track then held the background for 10 s.
    if (use_prior && o_.pce_reference_learned ? learn : det.pce >= lost_threshold) {
      recent_pce_.push_back(det.pce);
      if (static_cast<int>(recent_pce_.size()) > o_.pce_reference_frames)
        recent_pce_.erase(recent_pce_.begin());
    }
    if (learn) Train(frame, centre_, o_.interp);
    // The scale filter learns from the sample it just searched, labelled at the scale found.
    if (learn) TrainScale(scale_sample_f, peak_index, o_.scale_interp);
    out.lost = false;
    lost_run_ = 0;
  } else {
    out.lost = true;
    ++lost_run_;
    out.s2d = out.sk = scale_;
    if (use_prior) {
      // Search where the estimate says the person is, at the size it predicts.
      centre_ = cv::Point2d(prior->uv.x(), prior->uv.y());
      if (prior->scale_sigma > 0) scale_ = std::clamp(prior->scale, 0.2, 5.0);
    }
  }
  out.box = {centre_.x, centre_.y, target_.width * scale_, target_.height * scale_};
  out.z = Eigen::Vector2d(centre_.x, centre_.y);
  // eq. (Q-Ck) in normalised image coordinates, converted to px^2.
  const double q = o_.q_c / std::max(out.pce, 1e-6);
  out.Q << q * camera_.fx * camera_.fx, 0, 0, q * camera_.fy * camera_.fy;
  return out;
}

}  // namespace camsonar
