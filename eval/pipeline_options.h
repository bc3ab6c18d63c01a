// Everything a `track` run is configured by, in one struct and one YAML file (--config, a
// cv::FileStorage YAML with a section per component; docs/configuration.md). Defaults live in
// the component structs only; a section or field left out keeps them. The effective options
// are printed at start (as a --config file) and written into metrics.json.
#pragma once

#include <optional>
#include <string>

#include "estimator/ekf_steering_filter.h"
#include "estimator/estimator_runs.h"
#include "frontend/front_end.h"
#include "io/json_writer.h"

namespace camsonar {

struct PipelineOptions {
  FrontEndOptions front_end;       // sections front_end, tracker, sonar_localiser
  EstimatorRunOptions estimators;  // sections estimator, fixed_lag, solve
  // The tracker's steering filter (section steering): the estimators' motion model, process
  // noise and gate unless set here. Its height noise is its own: the tracker searches and a
  // following robot drives where this filter predicts, and with the estimators' default (the
  // paper's noise, alike on every axis) its height slides along the sonar's circle while the
  // camera is blind, taking the search window off the person (docs/scenes.md, "The steering
  // filter's height"). 0.04 of q: 0.1 m of spread after 1 s at the default q, where sitting
  // down takes the pod 0.5 m in a second and the camera follows that within frames.
  struct Steering {
    std::optional<MotionModel> motion;
    std::optional<double> q, gate_probability;
    double vertical_q_ratio = 0.04;
    double reset_after_s = EkfSteeringOptions().reset_after_s;
  } steering;

  // The steering filter's options: the estimator section's, with the steering section on top.
  EkfSteeringOptions EffectiveSteering() const;
};

// The front ends as `track` runs them: the tracker steered by the paper's EKF
// (EkfSteeringFilter with EffectiveSteering(), started at the run's initial position) over
// `sensors`. `front_end` says which front ends run and how.
std::vector<Measurement> RunSteeredFrontEnds(const Run& run, const std::string& sonar_model,
                                             const PipelineOptions& options,
                                             const FrontEndOptions& front_end,
                                             const SensorSuite& sensors, FrontEndStats* stats);

// Reads a --config file; InputError naming the file and field on a bad or unknown one.
PipelineOptions LoadPipelineOptions(const std::string& path);
// The effective options as a --config file, and as a JSON object ("options").
std::string PipelineOptionsYaml(const PipelineOptions& o);
void AddPipelineOptionsJson(JsonWriter* json, const PipelineOptions& o);

}  // namespace camsonar
