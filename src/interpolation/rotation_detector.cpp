#include "interpolation/rotation_detector.hpp"

namespace interpslam {

double relativeRotation(const SE3& T_cw_prev, const SE3& T_cw_cur) {
  return rotationAngle(T_cw_cur.R * T_cw_prev.R.transpose());
}

}  // namespace interpslam
