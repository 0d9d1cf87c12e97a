#include "geometry/triangulation.hpp"

#include <cmath>
#include <limits>

#include <Eigen/SVD>

namespace interpslam {

Matrix34d projectionMatrix(const Eigen::Matrix3d& K, const SE3& T_cw) {
  Matrix34d Rt;
  Rt.leftCols<3>() = T_cw.R;
  Rt.col(3) = T_cw.t;
  return K * Rt;
}

Eigen::Vector3d triangulateLinear(const Matrix34d& P1, const Matrix34d& P2, const Eigen::Vector2d& x1,
                                  const Eigen::Vector2d& x2) {
  // Each view gives two equations of x ~ P X: u * p3^T X - p1^T X = 0, v * p3^T X - p2^T X = 0.
  Eigen::Matrix4d A;
  A.row(0) = x1.x() * P1.row(2) - P1.row(0);
  A.row(1) = x1.y() * P1.row(2) - P1.row(1);
  A.row(2) = x2.x() * P2.row(2) - P2.row(0);
  A.row(3) = x2.y() * P2.row(2) - P2.row(1);
  // Row scaling does not change the solution of the exact problem but balances the noisy one.
  for (int r = 0; r < 4; ++r) {
    double n = A.row(r).norm();
    if (n > 0) A.row(r) /= n;
  }
  Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  Eigen::Vector4d X = svd.matrixV().col(3);
  if (X(3) == 0.0) return Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  return X.head<3>() / X(3);
}

double parallaxCosine(const Eigen::Vector3d& X_ref, const SE3& T_cur_ref) {
  const Eigen::Vector3d centerCur = -T_cur_ref.R.transpose() * T_cur_ref.t;
  const Eigen::Vector3d ray1 = X_ref;
  const Eigen::Vector3d ray2 = X_ref - centerCur;
  const double n = ray1.norm() * ray2.norm();
  if (!(n > 0) || !std::isfinite(n)) return 1.0;
  return ray1.dot(ray2) / n;
}

PointCheck checkTriangulatedPoint(const Eigen::Vector3d& X_ref, const SE3& T_cur_ref, const PinholeCamera& camRef,
                                  const PinholeCamera& camCur, const Eigen::Vector2d& uvRef,
                                  const Eigen::Vector2d& uvCur, const PointCheckParams& params) {
  PointCheck c;
  if (!X_ref.allFinite()) {
    c.rejection = PointRejection::NonFinite;
    return c;
  }
  c.cosParallax = parallaxCosine(X_ref, T_cur_ref);
  c.lowParallax = !(c.cosParallax < params.maxCosParallax);
  const bool checkDepth = !(params.lowParallaxIgnoresDepthSign && c.lowParallax);

  const Eigen::Vector3d X_cur = T_cur_ref * X_ref;
  if (checkDepth && !(X_ref.z() > 0)) {
    c.rejection = PointRejection::BehindReference;
    return c;
  }
  if (checkDepth && !(X_cur.z() > 0)) {
    c.rejection = PointRejection::BehindCurrent;
    return c;
  }
  c.errSqRef = (camRef.project(X_ref) - uvRef).squaredNorm();
  if (!(c.errSqRef <= params.chi2 * params.sigma2Ref)) {
    c.rejection = PointRejection::ReprojectionReference;
    return c;
  }
  c.errSqCur = (camCur.project(X_cur) - uvCur).squaredNorm();
  if (!(c.errSqCur <= params.chi2 * params.sigma2Cur)) {
    c.rejection = PointRejection::ReprojectionCurrent;
    return c;
  }
  return c;
}

const char* pointRejectionName(PointRejection r) {
  switch (r) {
    case PointRejection::None: return "none";
    case PointRejection::NonFinite: return "non-finite";
    case PointRejection::BehindReference: return "behind reference camera";
    case PointRejection::BehindCurrent: return "behind current camera";
    case PointRejection::ReprojectionReference: return "reprojection error in reference view";
    case PointRejection::ReprojectionCurrent: return "reprojection error in current view";
  }
  return "unknown";
}

}  // namespace interpslam
