#include "estimator/measurement_update.h"

#include <Eigen/LU>
#include <algorithm>

namespace camsonar {

Innovation ComputeInnovation(const SensorModel& model, const Measurement& m,
                             const Eigen::Vector3d& x, const Eigen::Matrix3d& P3,
                             double threshold) {
  Innovation in;
  Eigen::Vector2d h;
  if (!model.Predict(x, &h, &in.H)) return in;
  in.defined = true;
  in.y = m.z - h;
  const Eigen::Matrix<double, 3, 2> PHt = P3 * in.H.transpose();
  in.S_inverse = (in.H * PHt + m.covariance).inverse();
  in.passes = in.y.dot(in.S_inverse * in.y) <= threshold;
  return in;
}

EstimatorOptions RestartOptions(const EstimatorOptions& o, const SensorModel& model,
                                const Measurement& m, const Eigen::Vector3d& p) {
  EstimatorOptions restart = o;
  restart.initial_position = p;
  Eigen::Vector2d h;
  Eigen::Matrix<double, 2, 3> H;
  if (model.Predict(p, &h, &H))
    restart.initial_sigma_m = std::max(o.initial_sigma_m, (m.z - h).norm());
  return restart;
}

EstimatorOptions LocatedRestartOptions(const EstimatorOptions& o, const SensorModel& model,
                                       const Measurement& m, const Eigen::Vector3d& p) {
  Eigen::Vector3d located;
  if (!model.Locate(m, p, &located)) return RestartOptions(o, model, m, p);
  EstimatorOptions restart = o;
  restart.initial_position = located;
  return restart;
}

}  // namespace camsonar
