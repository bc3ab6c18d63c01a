// The vision front end (the paper's "Monocular Camera Sensor Tracking Model"): a KCF tracker on
// HOG + Color Names features (eqs. squared_error, alpha, tracking), the PCE criterion (eqs. PCE,
// Ey) that stops model updates under occlusion and drives re-detection, DSST scale estimation
// fused with the scale predicted from the 3-D estimate (eqs. scale_3d, scale), and the camera
// measurement with its covariance (eq. Q-Ck). It knows no estimator: an optional per-frame prior
// (pixel position, scale, covariance) is all it is told.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "io/enum_names.h"
#include "models/box_model.h"
#include "models/camera_model.h"

namespace camsonar {

// How the 10 Color Names are reduced to the 2 channels the tracker uses.
enum class ColorNamesReduction {
  kFirstColumns,  // the table's first 2 columns, as the paper
  kPcaAtInit,     // the 2 principal components of the first frame's target
  // Adaptive colour attributes (Danelljan et al., CVPR 2014): the projection is re-estimated at
  // every model update from the learned appearance's covariance, smoothed over time.
  kAdaptivePca,
};

inline const EnumNames<ColorNamesReduction>& ColorNamesReductionNames() {
  static const EnumNames<ColorNamesReduction> names = {
      {"first_columns", ColorNamesReduction::kFirstColumns},
      {"pca_init", ColorNamesReduction::kPcaAtInit},
      {"adaptive_pca", ColorNamesReduction::kAdaptivePca}};
  return names;
}

struct TrackerOptions {
  int cell = 4;  // HOG cell, pixels
  // search window = target * (1 + padding). 1.0, not KCF's 1.5: a walking person is a tall,
  // narrow target, and a window 2.5 widths wide is mostly background, which the filter learns
  // and then sticks to (static cones and kerbs on PETS 2009). Measured in docs/vision.md: mean
  // success AUC on the real development set 0.239 (1.5) -> 0.311 (1.0), rendered runs with the
  // estimator's prior 0.642 -> 0.649.
  double padding = 1.0;
  double lambda = 1e-4;              // eq. (squared_error) regularisation
  double kernel_sigma = 0.5;         // Gaussian kernel
  double output_sigma_factor = 0.1;  // regression target's width, relative to the target
  double interp = 0.02;              // linear-interpolation model update
  int template_max_cells = 32;       // the window is resampled to at most this many cells a side
  bool color_names = true;           // add 2 Color Names channels
  // first_columns | pca_init | adaptive_pca (YAML: color_names_reduction); measured in
  // docs/vision.md.
  ColorNamesReduction color_names_reduction = ColorNamesReduction::kPcaAtInit;
  // Adaptive PCA: weight of the current appearance against the smoothed past (Danelljan's
  // "compression learning rate").
  double color_names_pca_rate = 0.15;
  double pce_threshold = 0.2;  // fixed mode: below it, no update and the frame is lost (eq. PCE)
  // Relative mode: the thresholds follow the track's own PCE, the median over its last
  // pce_reference_frames tracked frames (with a prior, frames the model learned from:
  // pce_reference_learned; started from the first update's): lost below pce_lost_ratio of it, no
  // model update below pce_learn_ratio of it, never above pce_threshold nor below pce_floor. Real
  // footage's response maps are flatter than rendered ones (clear frames: PCE 0.1-0.3 on PETS 2009
  // against 0.34-0.43 rendered), so one fixed value cannot serve both; the ratio to the track's
  // own confident frames can.
  bool pce_relative = true;
  // With a prior, only frames the model learned from (pce_learn_ratio) enter the reference, so
  // clutter held while the person is out of view does not lower the bar it must pass; without a
  // prior every tracked frame does, to follow a walker's fading view. 0: every tracked frame
  // with a prior too, as before 93153f4: a wearer's change of posture is then followed, and so
  // is the background (docs/vision.md, "The PCE reference with a prior").
  bool pce_reference_learned = true;
  double pce_lost_ratio = 0.5;
  // Without a prior, a detection between pce_weak_ratio and pce_lost_ratio of the reference
  // that no re-detection window beats may count as the person (tracked, no model update).
  // Off (equal to pce_lost_ratio) by default: on the development set 0.4 cut the false alarms
  // (clear frames with the box on the person flagged lost) from 7.2% to 2.8% at mean AUC 0.345
  // against 0.343, but on the rendered camera-only runs the box then follows an occluder
  // across the person (outdoor 1: AUC 0.659 -> 0.338, no occluded frame flagged).
  double pce_weak_ratio = 0.5;
  double pce_learn_ratio = 0.6;
  int pce_reference_frames = 20;
  double pce_floor = 0.05;
  // With a prior, a detection inside its gate is accepted (not lost, no model update) from this
  // PCE: fully hidden frames measure mostly below 0.09 here, clear ones above 0.22; chosen on the
  // simulated runs of docs/vision.md (0.10 re-acquires more, flags fewer hidden frames).
  double reacquire_pce = 0.11;
  // ... and only within this many box widths of the prior's prediction (the gate alone grows
  // with the prior's uncertainty). Large: the gate alone decides.
  double reacquire_radius = 0.5;
  // Without a prior, search where the target's recent motion puts it: the window is centred on
  // the last position plus its velocity (pixels per frame, smoothed with this weight on the
  // newest displacement; 0: no prediction). People walk at nearly constant speed; at 10 frames/s
  // a walker moves a fifth of its width per frame, enough to drag a window onto the background.
  // Measured on the development set: precision 0.506 either way, mean AUC 0.291 with 0.5 against
  // 0.311 without, so off by default.
  double velocity_smoothing = 0.0;
  // The same with a prior: the window centred on the last position plus the smoothed velocity
  // (0: on the last position, as the paper's tracker searches).
  double prior_velocity_smoothing = 0.0;
  // DSST scale filter.
  // 17 scales 4% apart span the same range as DSST's 33 at 2% (x0.73-1.37) at half the cost;
  // on the real development set the coarser steps also drift less (mean AUC 0.311 -> 0.334);
  // rendered runs unchanged (0.649).
  int num_scales = 17;
  double scale_step = 1.04;
  double scale_sigma_factor = 0.25;
  double scale_lambda = 1e-2;
  double scale_interp = 0.025;
  int scale_model_max_area = 512;  // pixels of the resampled target for the scale features
  // Re-detection and the prior's gate: squared Mahalanobis distance (2 dof; 13.8 = 99.9%).
  double prior_gate = 13.8;
  int redetect_grid = 3;  // candidate windows per side while lost
  // Re-detection without a prior (camera-only use, or before the sonar has a fix): candidates
  // from OpenCV's HOG people detector (Dalal-Triggs, getDefaultPeopleDetector) in a region
  // people_search_radius box widths around the last position on every side, resampled so the
  // target stands people_detector_px tall (the height of a person inside the detector's
  // 64x128 window), each verified like a tracked frame (the filter's PCE at it) and by Color
  // Names (below).
  // The detector is asked only after people_after_lost consecutive lost frames (a short loss
  // mends itself at the last position, and a detector asked at once jumps to a passer-by). Its
  // candidates need people_pce_ratio of the reference PCE, less than a tracked frame: after a
  // gap the filter's view of the walker is old (on PETS 2009 the walker found again after five
  // frames scores 0.4 of it), and the detector and the colours carry the rest of the evidence.
  // Chosen on the development set (docs/vision.md): search radius 1, 2, 3 box widths gave mean
  // AUC 0.342, 0.342, 0.327 (3 recovers one walker and loses two to passers-by); ratio 0.35,
  // 0.45, 0.6 gave 0.343, 0.343, 0.342; asking after 1, 2, 3 lost frames 0.337, 0.338, 0.335.
  bool people_detector = true;
  int people_after_lost = 5;
  double people_search_radius = 2.0;
  // While the loss lasts the region grows by people_radius_growth box widths a frame, up to
  // people_search_radius_max: the walker does not wait where the track lost it (a walker at
  // 1.4 m/s filmed at 10 frames/s moves 0.3 of its width a frame). 0: a fixed region.
  double people_radius_growth = 0.25;
  double people_search_radius_max = 6.0;
  double people_detector_px = 96;
  double people_hit_threshold = 0;  // the SVM's own decision boundary
  double people_pce_ratio = 0.35;
  // A re-detection without a prior must also match the target's colours: the total variation
  // distance between the mean Color Names (10-D) inside the candidate's box and inside the first
  // frame's box at most this. On the development set the same person's distance to its first
  // frame exceeds 0.48 on 5% of frames, so this rejects gross mismatches only; 1: off.
  double color_names_max_distance = 0.5;
  // Without a prior, a detection between people_verify_ratio and pce_lost_ratio of the
  // reference that no re-detection beats counts as the person (tracked, no model update) when
  // OpenCV's people detector finds a person within a quarter box width of it and its colours
  // match: the filter's view of a walker fades as the pose changes, the detector's does not. 1:
  // off. On the development set (docs/vision.md) the lost flag on clear frames 0.138 -> 0.126, of
  // which with the box on the person 0.072 -> 0.056, mean AUC 0.343 -> 0.345; 0.1 to 0.4 give the
  // same (the thresholds' floor, 0.05, decides); rendered runs unchanged.
  double people_verify_ratio = 0.3;
  // eq. (Q-Ck): Q_C = diag(q_c / PCE) in normalised image coordinates, written in px^2.
  double q_c = 0.002;

  // Reads a cv::FileStorage YAML file of the fields above (any subset); InputError on bad values.
  static TrackerOptions Load(const std::string& path);
  // The same fields from one mapping of a larger file (`section` names it in messages).
  static TrackerOptions FromYaml(const cv::FileNode& node, const std::string& path,
                                 const std::string& section);
  std::string ToString() const;
  // Every field by its YAML name, with its range: `v` reads them (io/yaml_file.h YamlFields) or
  // records them (for the effective options printed and written into metrics.json).
  template <typename Visitor>
  static void VisitFields(TrackerOptions* o, Visitor* v);
};

template <typename Visitor>
void TrackerOptions::VisitFields(TrackerOptions* o, Visitor* f) {
  f->Integer("cell", 1, 16, &o->cell);
  f->Number("padding", 0, 5, &o->padding);
  f->Number("lambda", 0, 1, &o->lambda);
  f->Number("kernel_sigma", 0.01, 10, &o->kernel_sigma);
  f->Number("output_sigma_factor", 0.01, 1, &o->output_sigma_factor);
  f->Number("interp", 0, 1, &o->interp);
  f->Integer("template_max_cells", 8, 128, &o->template_max_cells);
  f->Bool("color_names", &o->color_names);
  f->Choice("color_names_reduction", ColorNamesReductionNames(), &o->color_names_reduction);
  f->Number("color_names_pca_rate", 0, 1, &o->color_names_pca_rate);
  f->Number("pce_threshold", 0, 1, &o->pce_threshold);
  f->Bool("pce_relative", &o->pce_relative);
  f->Bool("pce_reference_learned", &o->pce_reference_learned);
  f->Number("pce_lost_ratio", 0, 1, &o->pce_lost_ratio);
  f->Number("pce_weak_ratio", 0, 1, &o->pce_weak_ratio);
  f->Number("pce_learn_ratio", 0, 1, &o->pce_learn_ratio);
  f->Integer("pce_reference_frames", 1, 1000, &o->pce_reference_frames);
  f->Number("pce_floor", 0, 1, &o->pce_floor);
  f->Number("velocity_smoothing", 0, 1, &o->velocity_smoothing);
  f->Number("prior_velocity_smoothing", 0, 1, &o->prior_velocity_smoothing);
  f->Number("reacquire_pce", 0, 1, &o->reacquire_pce);
  f->Number("reacquire_radius", 0, 100, &o->reacquire_radius);
  f->Integer("num_scales", 1, 65, &o->num_scales);
  f->Number("scale_step", 1.0, 1.5, &o->scale_step);
  f->Number("scale_sigma_factor", 0.01, 10, &o->scale_sigma_factor);
  f->Number("scale_lambda", 0, 1, &o->scale_lambda);
  f->Number("scale_interp", 0, 1, &o->scale_interp);
  f->Integer("scale_model_max_area", 64, 4096, &o->scale_model_max_area);
  f->Number("prior_gate", 0, 1e6, &o->prior_gate);
  f->Integer("redetect_grid", 1, 9, &o->redetect_grid);
  f->Bool("people_detector", &o->people_detector);
  f->Integer("people_after_lost", 0, 1000, &o->people_after_lost);
  f->Number("people_search_radius", 0, 20, &o->people_search_radius);
  f->Number("people_radius_growth", 0, 20, &o->people_radius_growth);
  f->Number("people_search_radius_max", 0, 20, &o->people_search_radius_max);
  f->Number("people_detector_px", 48, 256, &o->people_detector_px);
  f->Number("people_hit_threshold", -10, 10, &o->people_hit_threshold);
  f->Number("people_pce_ratio", 0, 10, &o->people_pce_ratio);
  f->Number("color_names_max_distance", 0, 1, &o->color_names_max_distance);
  f->Number("people_verify_ratio", 0, 1, &o->people_verify_ratio);
  f->Number("q_c", 1e-9, 1, &o->q_c);
}

// What the estimator may tell the tracker about the next frame.
struct TrackerPrior {
  bool valid = false;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();              // predicted pod pixel
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Identity();  // px^2
  double scale = 1.0;        // s_3D, eq. (scale_3d): predicted height / initial height
  double scale_sigma = 0.0;  // its standard deviation; 0: not used
};

struct TrackerOutput {
  PixelBox box;                         // centre, width, height
  double pce = 0;                       // eq. (PCE)
  double peak = 0;                      // the response's maximum (1 for the learned view)
  double s2d = 1, sigma2d = 0, sk = 1;  // DSST scale and spread, fused scale (eq. scale)
  bool lost = true;                     // PCE below threshold, or rejected by the prior's gate
  bool redetected = false;
  Eigen::Vector2d z = Eigen::Vector2d::Zero();      // camera measurement: the box centre
  Eigen::Matrix2d Q = Eigen::Matrix2d::Identity();  // px^2, eq. (Q-Ck)
};

class KcfTracker {
 public:
  KcfTracker(const TrackerOptions& options, const CameraModel& camera);
  ~KcfTracker();
  KcfTracker(KcfTracker&&) noexcept;
  void Init(const cv::Mat& frame, const PixelBox& box);
  TrackerOutput Update(const cv::Mat& frame, const TrackerPrior* prior = nullptr);
  // The last response map (cells), for studies of the PCE.
  const cv::Mat& response() const { return response_; }

 private:
  struct Detection {
    cv::Point2d centre;
    double peak = 0, pce = 0;
  };
  // HOG and Color Names of the window at `centre`, `scale`, before the cosine window; the Color
  // Names all 10 dimensions.
  void RawFeatures(const cv::Mat& frame, const cv::Point2d& centre, double scale,
                   std::vector<cv::Mat>* hog, std::vector<cv::Mat>* names) const;
  // The tracker's channels: HOG and the reduced Color Names, windowed.
  std::vector<cv::Mat> Channels(std::vector<cv::Mat> hog, const std::vector<cv::Mat>& names) const;
  std::vector<cv::Mat> Features(const cv::Mat& frame, const cv::Point2d& centre,
                                double scale) const;
  void UpdateColorNamesProjection(const std::vector<cv::Mat>& names, double rate);
  cv::Mat KernelCorrelation(const std::vector<cv::Mat>& xf, const std::vector<cv::Mat>& yf,
                            double xx, double yy) const;
  Detection Detect(const cv::Mat& frame, const cv::Point2d& centre, cv::Mat* response);
  void Train(const cv::Mat& frame, const cv::Point2d& centre, double rate);
  cv::Mat ScaleSample(const cv::Mat& frame, const cv::Point2d& centre) const;
  void TrainScale(const cv::Mat& sample_f, double peak_index, double rate);
  double DetectScale(const cv::Mat& frame, const cv::Point2d& centre, double* spread,
                     cv::Mat* sample_f, double* peak_index) const;
  // Relative mode: the median PCE of the last tracked frames (0 before the first), and `ratio` of
  // it within [pce_floor, pce_threshold]; the fixed pce_threshold otherwise.
  double ReferencePce() const;
  double PceThreshold(double ratio, double reference) const;
  // The people detector's candidate centres near `around`, strongest first.
  // `radius`: box widths around `around` on every side (people_search_radius by default).
  std::vector<cv::Point2d> PeopleCandidates(const cv::Mat& frame, const cv::Point2d& around,
                                            double radius = -1);
  // Mean Color Names (10-D) inside the target's box at `centre`, current scale.
  std::vector<double> MeanColorNames(const cv::Mat& frame, const cv::Point2d& centre) const;

  TrackerOptions o_;
  CameraModel camera_;
  cv::Size2d target_;     // initial target size, px
  cv::Size2d window_;     // search window at scale 1, px
  cv::Size template_px_;  // resampled window, px (multiple of cell)
  cv::Size cells_;
  double scale_ = 1.0;  // current scale relative to the initial box
  cv::Point2d centre_;
  cv::Mat hann_, yf_;
  std::vector<cv::Mat> model_xf_;
  double model_xx_ = 0;
  cv::Mat model_alphaf_;
  cv::Mat response_;
  // DSST.
  std::vector<double> scale_factors_;
  cv::Mat scale_hann_, scale_num_, scale_den_;
  cv::Mat cn_projection_;  // 10 x 2, or empty for the first 2 columns
  // Adaptive PCA: the learned appearance's 10 Color Names maps and the smoothed covariance.
  std::vector<cv::Mat> cn_appearance_;
  Eigen::Matrix<double, 10, 10> cn_covariance_ = Eigen::Matrix<double, 10, 10>::Zero();
  cv::Size scale_model_px_;
  std::vector<double> recent_pce_;    // PCE of the last tracked frames (relative mode)
  cv::Point2d velocity_;              // px per frame, from tracked frames
  std::vector<double> cn_reference_;  // mean Color Names in the first frame's box
  int lost_run_ = 0;                  // consecutive lost frames
  struct PeopleDetector;
  std::unique_ptr<PeopleDetector> people_;  // built on first use
};

}  // namespace camsonar
