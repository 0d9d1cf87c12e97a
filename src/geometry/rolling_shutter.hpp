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
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Dense>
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

// Estimates a rolling shutter's readout time from tracked frames, without ground truth (`run
// --readout-time auto`). Per frame, the reprojection residuals of its inliers (observed corrected
// keypoint minus the projection at the optimized pose) are linearized in the frame's pose (6) and
// the readout (1); the pose is eliminated (Schur complement), which leaves the Gauss-Newton step
// for the readout that fits this frame's residuals once its pose has moved with it, and the
// step's information. A yaw or roll rate shears the image, which no pose can; that is what makes
// it observable. The step of a batch of frames is the information-weighted median of theirs: a
// few frames whose residuals another error shapes (a map still being built behind a fast turn)
// do not carry it. The information grows with the squared rate; frames turning slower than
// minRate are left out, as there a small residual shear of another cause reads as a long readout
// (a global-shutter render at 0.2-0.4 rad/s: 20-45 ms).
class ReadoutEstimator {
 public:
  struct Observation {
    Eigen::Vector3d Xc;   // the map point in the camera frame at the optimized pose
    Eigen::Vector2d uv;   // the keypoint as corrected with the current readout
    double row = 0;       // its sensor row
    double weight = 1;    // information (1 / sigma^2 of its octave)
  };
  // Adds one frame turning at omega (rad/s), its keypoints corrected with the readout estimated so
  // far. Frames turning slower than minRate (rad/s) or with fewer than 20 observations add nothing.
  void addFrame(const std::vector<Observation>& obs, const Eigen::Vector3d& omega, int imageRows,
                const PinholeCamera& camera, double minRate = 0.5);
  int frames() const { return static_cast<int>(steps_.size()); }
  // current plus the weighted median of the frames' steps, clamped to a step of at most maxStep and
  // to [0, maxReadout]; current without information.
  double estimate(double current, double maxReadout, double maxStep) const;
  void clear() { steps_.clear(); }

 private:
  std::vector<std::pair<double, double>> steps_;  // (step, information) per frame
};

}  // namespace interpslam
