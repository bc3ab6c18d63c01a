#include "estimator/measurement_update.h"

#include <Eigen/LU>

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

}  // namespace camsonar
