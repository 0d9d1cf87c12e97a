#include "eval/rotation_error.hpp"

#include <cmath>

namespace interpslam {

double rotationErrorAngle(const Eigen::Matrix3d& R) {
  const Eigen::Vector3d v(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * v.norm(), 0.5 * (R.trace() - 1.0));
}

}  // namespace interpslam
