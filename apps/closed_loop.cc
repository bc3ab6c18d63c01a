#include "apps/closed_loop.h"

#include <cmath>
#include <utility>

namespace camsonar {

EstimateSteering::EstimateSteering(PipelineOptions options, std::string sonar_model,
                                   double max_sigma_m)
    : options_(std::move(options)),
      sonar_model_(std::move(sonar_model)),
      max_sigma_m_(max_sigma_m) {}

EstimateSteering::~EstimateSteering() = default;

void EstimateSteering::Start(const RunConfig& config) {
  config_ = config;
  const FrontEndOptions& fo = options_.front_end;
  sensors_ = std::make_unique<SensorSuite>(SensorSuite::FromModels(config_.camera, config_.sonar));
  sensors_->Enable(fo.camera, fo.sonar);
  EkfSteeringOptions so = options_.EffectiveSteering();
  so.ekf = ForRun(so.ekf, config_);
  filter_ = std::make_unique<EkfSteeringFilter>(*sensors_, so);
  front_ends_ = std::make_unique<FrontEnds>(config_, "the simulated run's configuration",
                                            sonar_model_, fo, filter_.get(), &stats_);
}

void EstimateSteering::OnFrame(double t, const cv::Mat& frame) { front_ends_->OnFrame(t, frame); }

void EstimateSteering::OnSonar(const SonarReading& reading) {
  front_ends_->OnSonar(reading);
  // Without the camera nothing else feeds the filter.
  if (!options_.front_end.camera && !front_ends_->log().empty() &&
      front_ends_->log().back().t == reading.t)
    filter_->Add(front_ends_->log().back());
}

std::optional<ClosedLoopSteering::Target> EstimateSteering::TargetAt(double t) {
  Eigen::Vector3d x;
  Eigen::Matrix3d P;
  if (!filter_->Predict(t, &x, &P) || !x.allFinite()) {
    ++stopped_;
    return std::nullopt;
  }
  const bool confident = std::sqrt(P(0, 0) + P(1, 1)) <= max_sigma_m_;
  stopped_ += !confident;
  return Target{x, confident};
}

}  // namespace camsonar
