#pragma once
// Rigid transforms on Eigen. Convention (docs/architecture.md): T_cw maps world to camera; trajectory files
// store T_wc. An SE3 is x' = R x + t.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace interpslam {

struct SE3 {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  SE3() = default;
  SE3(const Eigen::Matrix3d& R_, const Eigen::Vector3d& t_) : R(R_), t(t_) {}
  static SE3 identity() { return {}; }
  // The quaternion is normalized.
  static SE3 fromQuaternion(const Eigen::Quaterniond& q, const Eigen::Vector3d& t);
  // From a 3x4 or 4x4 matrix (top three rows used); R is projected onto SO(3).
  static SE3 fromMatrix(const Eigen::Matrix<double, 3, 4>& M);

  SE3 inverse() const { return {R.transpose(), -R.transpose() * t}; }
  SE3 operator*(const SE3& o) const { return {R * o.R, R * o.t + t}; }
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return R * p + t; }
  Eigen::Quaterniond quaternion() const;  // normalized, w >= 0
  Eigen::Matrix4d matrix() const;
  Eigen::Matrix<double, 3, 4> matrix3x4() const;
};

// Rotation angle of R in radians: acos(clamp((tr R - 1) / 2, -1, 1)) (the paper's eq. 2).
double rotationAngle(const Eigen::Matrix3d& R);
// Rodrigues: axis * angle -> rotation matrix, and back (angle in [0, pi]).
Eigen::Matrix3d expSO3(const Eigen::Vector3d& omega);
Eigen::Vector3d logSO3(const Eigen::Matrix3d& R);
// Nearest rotation matrix (SVD), for matrices read from text with rounding.
Eigen::Matrix3d projectToSO3(const Eigen::Matrix3d& M);
// Interpolates two poses: rotation by slerp, translation linearly; s in [0, 1].
SE3 interpolate(const SE3& a, const SE3& b, double s);

}  // namespace interpslam
