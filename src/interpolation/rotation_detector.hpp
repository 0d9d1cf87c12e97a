#pragma once
// Rotation detection (the paper's eq. 1-2): after a real frame t is tracked,
// T_rel = T_cw(t) * T_cw(t-1)^-1 and theta = acos(clamp((tr(R_rel) - 1) / 2, -1, 1)).
// Interpolation is on while theta exceeds beta. The threshold may also be given per second
// (theta divided by the frame interval), for datasets whose frame rate differs from the paper's.
#include <optional>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "geometry/pinhole_camera.hpp"
#include "geometry/se3.hpp"

namespace interpslam {

// Rotation angle (rad) between two camera poses T_cw.
double relativeRotation(const SE3& T_cw_prev, const SE3& T_cw_cur);

struct RotationThreshold {
  double beta = 0.03;                   // rad per frame (paper: 0.03 on KITTI)
  std::optional<double> betaPerSecond;  // rad/s; when set it replaces beta
  // The per-frame threshold for a frame interval of dt seconds.
  double perFrame(double dt) const { return betaPerSecond && dt > 0 ? *betaPerSecond * dt : beta; }
  bool exceeded(double theta, double dt) const { return theta > perFrame(dt); }
};

// The rotation between two images measured from the images alone, for when the motion model is
// wrong (a turn that starts or stops suddenly): the global shift that phase correlation finds
// between grey copies about 160 px wide, read as a pan and tilt of the camera,
// R_10 = R_y(atan(dx / fx)) R_x(-atan(dy / fy)) (x_1 = R_10 x_0, camera coordinates; roll and
// translation are not seen). The camera's intrinsics are scaled to the image size. nullopt when the
// correlation gives no finite peak.
std::optional<Eigen::Matrix3d> rotationFromImageShift(const cv::Mat& image0, const cv::Mat& image1,
                                                      const PinholeCamera& camera);

}  // namespace interpslam
