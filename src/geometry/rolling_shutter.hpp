#pragma once
// Rolling shutter: a rolling-shutter camera exposes its rows one after another, so in a turning
// camera every row sees the scene from another orientation (the image shears under yaw, stretches
// under pitch, bends under roll). With a readout time T over H rows, row v is exposed at
// t + (v - vMid) * T / H, vMid the middle row, t the frame's timestamp. correctRollingShutter moves
// each keypoint to where a global-shutter camera at the frame's time would have seen it, for a
// camera turning at a constant angular rate omega (rad/s, camera frame: the rotation vector of
// R_cur_prev per second, as the motion model measures it): its bearing b, seen at time tau, is
// rotated back by exp(-omega tau). Translation within the readout is ignored (millimetres for a
// handheld camera). docs/how-it-works.md "Rolling shutter".
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/types.hpp>

#include "geometry/pinhole_camera.hpp"

namespace interpslam {

struct RollingShutter {
  double readoutTime = 0.0;  // seconds from the first row to the last; 0: a global shutter
  bool active() const { return readoutTime > 0.0; }
  // Exposure time of sensor row v relative to the frame's timestamp (the middle row's).
  double rowTime(double v, int rows) const { return rows > 0 ? (v - 0.5 * (rows - 1)) * readoutTime / rows : 0.0; }
};

// keysUn: undistorted keypoints, corrected in place; rows: the sensor row of each (the raw,
// distorted keypoint's y), same size; imageRows: the image height.
void correctRollingShutter(std::vector<cv::KeyPoint>& keysUn, const std::vector<float>& rows, int imageRows,
                           const PinholeCamera& camera, const RollingShutter& shutter, const Eigen::Vector3d& omega);

}  // namespace interpslam
