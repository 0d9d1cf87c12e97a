#pragma once
// Rotation angle of an error rotation, accurate near zero: atan2(|vee(R - R^T)| / 2, (tr R - 1) / 2).
// (acos of the trace loses about 8 digits for small angles.)
#include <Eigen/Core>

namespace interpslam {

double rotationErrorAngle(const Eigen::Matrix3d& R);

}  // namespace interpslam
