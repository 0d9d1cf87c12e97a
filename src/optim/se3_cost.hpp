#pragma once
// Internal to src/optim: Ceres pieces for SE3 poses. A pose parameter block holds 7 numbers
// (qx qy qz qw tx ty tz: T_cw as Eigen quaternion + translation); its manifold updates on the left,
// T <- exp(delta) * T with delta = (omega, upsilon). The cost functions write their Jacobian with
// respect to delta into the first 6 columns of the 7-wide ambient Jacobian and the manifold's
// PlusJacobian is [I6; 0], so Ceres gets the exact tangent-space Jacobian at no extra cost.
// Include only from .cpp files (pulls in Ceres).
#include <ceres/ceres.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "geometry/pinhole_camera.hpp"
#include "geometry/right_coordinate.hpp"
#include "geometry/se3.hpp"

namespace interpslam::optim {

inline void poseToParams(const SE3& T, double* p) {
  Eigen::Quaterniond q(T.R);
  q.normalize();
  p[0] = q.x(); p[1] = q.y(); p[2] = q.z(); p[3] = q.w();
  p[4] = T.t.x(); p[5] = T.t.y(); p[6] = T.t.z();
}

inline SE3 paramsToPose(const double* p) {
  Eigen::Quaterniond q(p[3], p[0], p[1], p[2]);
  return SE3::fromQuaternion(q, {p[4], p[5], p[6]});
}

class SE3LeftManifold : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }
  bool Plus(const double* x, const double* delta, double* out) const override {
    Eigen::Map<const Eigen::Vector3d> w(delta), v(delta + 3);
    Eigen::Quaterniond q(x[3], x[0], x[1], x[2]);
    Eigen::Vector3d t(x[4], x[5], x[6]);
    double theta = w.norm();
    Eigen::Quaterniond dq = theta > 1e-12 ? Eigen::Quaterniond(Eigen::AngleAxisd(theta, w / theta))
                                          : Eigen::Quaterniond(1, 0.5 * w.x(), 0.5 * w.y(), 0.5 * w.z());
    dq.normalize();
    Eigen::Quaterniond qn = (dq * q).normalized();
    Eigen::Vector3d tn = dq * t + v;  // exp(delta) * T with the first-order (SO3 x R3) update
    out[0] = qn.x(); out[1] = qn.y(); out[2] = qn.z(); out[3] = qn.w();
    out[4] = tn.x(); out[5] = tn.y(); out[6] = tn.z();
    return true;
  }
  bool PlusJacobian(const double*, double* J) const override {
    Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> M(J);
    M.setZero();
    M.topLeftCorner<6, 6>().setIdentity();
    return true;
  }
  bool Minus(const double* y, const double* x, double* out) const override {
    SE3 Y = paramsToPose(y), X = paramsToPose(x);
    Eigen::Matrix3d dR = Y.R * X.R.transpose();
    Eigen::Vector3d w = logSO3(dR);
    Eigen::Vector3d v = Y.t - dR * X.t;
    for (int i = 0; i < 3; ++i) out[i] = w[i], out[i + 3] = v[i];
    return true;
  }
  bool MinusJacobian(const double*, double* J) const override {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> M(J);
    M.setZero();
    M.topLeftCorner<6, 6>().setIdentity();
    return true;
  }
};

// Projection of a camera-frame point and its derivative d(u, v[, ur]) / dXc.
struct Projection {
  double u, v, ur;
  Eigen::Matrix<double, 3, 3> dXc;  // rows u, v, ur
};

inline Projection project(const Eigen::Vector3d& Xc, const PinholeCamera& cam, double bf) {
  Projection p;
  double iz = 1.0 / Xc.z(), iz2 = iz * iz;
  p.u = cam.fx * Xc.x() * iz + cam.cx;
  p.v = cam.fy * Xc.y() * iz + cam.cy;
  p.ur = p.u - bf * iz;
  p.dXc << cam.fx * iz, 0, -cam.fx * Xc.x() * iz2,  //
      0, cam.fy * iz, -cam.fy * Xc.y() * iz2,       //
      cam.fx * iz, 0, -cam.fx * Xc.x() * iz2 + bf * iz2;
  return p;
}

// Reprojection error of a point observed by a camera. N = 2 (mono) or 3 (with ur).
// Parameter blocks: pose (7) [, point (3) when kPointVariable].
template <int N, bool kPointVariable>
class ReprojectionCost;

template <int N>
class ReprojectionCost<N, false> : public ceres::SizedCostFunction<N, 7> {
 public:
  ReprojectionCost(const Eigen::Vector3d& Xw, const Eigen::Vector3d& obs, double sqrtInfo, const PinholeCamera* cam,
                   double bf)
      : Xw_(Xw), obs_(obs), w_(sqrtInfo), cam_(cam), bf_(bf) {}
  bool Evaluate(double const* const* params, double* residuals, double** jac) const override {
    const double* p = params[0];
    Eigen::Quaterniond q(p[3], p[0], p[1], p[2]);
    Eigen::Vector3d Xc = q * Xw_ + Eigen::Vector3d(p[4], p[5], p[6]);
    if (Xc.z() <= 1e-6) Xc.z() = 1e-6;  // behind the camera: keep finite; classified as outlier outside
    Projection pr = project(Xc, *cam_, bf_);
    double pred[3] = {pr.u, pr.v, pr.ur};
    for (int i = 0; i < N; ++i) residuals[i] = w_ * (obs_[i] - pred[i]);
    if (jac && jac[0]) {
      Eigen::Map<Eigen::Matrix<double, N, 7, Eigen::RowMajor>> J(jac[0]);
      Eigen::Matrix<double, 3, 6> dXc;
      dXc.leftCols<3>() << 0, Xc.z(), -Xc.y(), -Xc.z(), 0, Xc.x(), Xc.y(), -Xc.x(), 0;  // -[Xc]x
      dXc.rightCols<3>().setIdentity();
      J.template leftCols<6>() = -w_ * pr.dXc.template topRows<N>() * dXc;
      J.col(6).setZero();
    }
    return true;
  }

 private:
  Eigen::Vector3d Xw_, obs_;
  double w_;
  const PinholeCamera* cam_;
  double bf_;
};

// With kPointVariable (bundle adjustment) and N = 3 the third row is the disparity u - ur = bf / z
// (an RGB-D virtual right coordinate is derived from u and the depth, so u and ur are not
// independent: the independent measurements are the keypoint and the depth); its square-root
// information is disparityWeight times the keypoint's. See ReprojectionCost<N, true> below.
template <int N>
class ReprojectionCost<N, true> : public ceres::SizedCostFunction<N, 7, 3> {
 public:
  ReprojectionCost(const Eigen::Vector3d& obs, double sqrtInfo, const PinholeCamera* cam, double bf,
                   double disparityWeight = 1.0)
      : obs_(obs), w_(sqrtInfo), cam_(cam), bf_(bf), dw_(disparityWeight) {
    if constexpr (N == 3) obs_[2] = dw_ * (obs[0] - obs[2]);  // observed disparity, weighted
  }
  bool Evaluate(double const* const* params, double* residuals, double** jac) const override {
    const double* p = params[0];
    Eigen::Quaterniond q(p[3], p[0], p[1], p[2]);
    Eigen::Map<const Eigen::Vector3d> Xw(params[1]);
    Eigen::Vector3d Xc = q * Xw + Eigen::Vector3d(p[4], p[5], p[6]);
    if (Xc.z() <= 1e-6) Xc.z() = 1e-6;
    Projection pr = project(Xc, *cam_, bf_);
    if constexpr (N == 3) {  // third row: weighted disparity bf / z instead of ur
      pr.ur = dw_ * bf_ / Xc.z();
      pr.dXc.row(2) << 0, 0, -dw_ * bf_ / (Xc.z() * Xc.z());
    }
    double pred[3] = {pr.u, pr.v, pr.ur};
    for (int i = 0; i < N; ++i) residuals[i] = w_ * (obs_[i] - pred[i]);
    if (jac) {
      Eigen::Matrix<double, N, 3> dr = -w_ * pr.dXc.template topRows<N>();
      if (jac[0]) {
        Eigen::Map<Eigen::Matrix<double, N, 7, Eigen::RowMajor>> J(jac[0]);
        Eigen::Matrix<double, 3, 6> dXc;
        dXc.leftCols<3>() << 0, Xc.z(), -Xc.y(), -Xc.z(), 0, Xc.x(), Xc.y(), -Xc.x(), 0;
        dXc.rightCols<3>().setIdentity();
        J.template leftCols<6>() = dr * dXc;
        J.col(6).setZero();
      }
      if (jac[1]) {
        Eigen::Map<Eigen::Matrix<double, N, 3, Eigen::RowMajor>> J(jac[1]);
        J = dr * q.toRotationMatrix();
      }
    }
    return true;
  }

 private:
  Eigen::Vector3d obs_;
  double w_;
  const PinholeCamera* cam_;
  double bf_, dw_;
};

// Whitened squared error (chi2) of an observation at the given pose/point.
inline double reprojectionChi2(const SE3& T_cw, const Eigen::Vector3d& Xw, const Eigen::Vector2d& uv, double ur,
                               double invSigma2, const PinholeCamera& cam, double bf, bool* behind = nullptr) {
  Eigen::Vector3d Xc = T_cw * Xw;
  if (behind) *behind = Xc.z() <= 0;
  if (Xc.z() <= 1e-6) return 1e12;
  Projection pr = project(Xc, cam, bf);
  double du = uv.x() - pr.u, dv = uv.y() - pr.v;
  double e = du * du + dv * dv;
  if (hasRightCoordinate(ur)) {
    double dr = ur - pr.ur;
    e += dr * dr;
  }
  return e * invSigma2;
}

}  // namespace interpslam::optim
