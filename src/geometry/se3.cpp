#include "geometry/se3.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace interpslam {

SE3 SE3::fromQuaternion(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) {
  return {q.normalized().toRotationMatrix(), t};
}

SE3 SE3::fromMatrix(const Eigen::Matrix<double, 3, 4>& M) {
  return {projectToSO3(M.leftCols<3>()), M.col(3)};
}

Eigen::Quaterniond SE3::quaternion() const {
  Eigen::Quaterniond q(R);
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;
  return q;
}

Eigen::Matrix4d SE3::matrix() const {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = R;
  M.topRightCorner<3, 1>() = t;
  return M;
}

Eigen::Matrix<double, 3, 4> SE3::matrix3x4() const {
  Eigen::Matrix<double, 3, 4> M;
  M.leftCols<3>() = R;
  M.col(3) = t;
  return M;
}

double rotationAngle(const Eigen::Matrix3d& R) {
  double c = std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

Eigen::Matrix3d expSO3(const Eigen::Vector3d& omega) {
  double theta = omega.norm();
  if (theta < 1e-12) {
    Eigen::Matrix3d W;
    W << 0, -omega.z(), omega.y(), omega.z(), 0, -omega.x(), -omega.y(), omega.x(), 0;
    return Eigen::Matrix3d::Identity() + W;
  }
  return Eigen::AngleAxisd(theta, omega / theta).toRotationMatrix();
}

Eigen::Vector3d logSO3(const Eigen::Matrix3d& R) {
  Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

Eigen::Matrix3d projectToSO3(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((U * V.transpose()).determinant() < 0) D(2, 2) = -1;
  return U * D * V.transpose();
}

SE3 interpolate(const SE3& a, const SE3& b, double s) {
  Eigen::Quaterniond qa = a.quaternion(), qb = b.quaternion();
  return {qa.slerp(s, qb).toRotationMatrix(), (1.0 - s) * a.t + s * b.t};
}

}  // namespace interpslam
