#pragma once
// Linear two-view triangulation (DLT) and the checks ORB-SLAM2 applies to a freshly triangulated
// point: finite, in front of both cameras, enough parallax, small reprojection error in both views.
#include <Eigen/Core>

#include "geometry/pinhole_camera.hpp"
#include "geometry/se3.hpp"

namespace interpslam {

using Matrix34d = Eigen::Matrix<double, 3, 4>;

// P = K [R | t] for a camera with pose T_cw (world -> camera).
Matrix34d projectionMatrix(const Eigen::Matrix3d& K, const SE3& T_cw);

// Linear (DLT, SVD) triangulation of one point seen at pixel x1 by P1 and at pixel x2 by P2.
// Returns the inhomogeneous point in the frame the projection matrices map from. A point at
// infinity (homogeneous w == 0) comes back with non-finite components: test with allFinite().
Eigen::Vector3d triangulateLinear(const Matrix34d& P1, const Matrix34d& P2, const Eigen::Vector2d& x1,
                                  const Eigen::Vector2d& x2);

// Cosine of the angle between the two viewing rays of X_ref (reference camera at the origin, the
// current camera at T_cur_ref). 1 for a point at infinity or on the baseline.
double parallaxCosine(const Eigen::Vector3d& X_ref, const SE3& T_cur_ref);

struct PointCheckParams {
  // Max squared reprojection error, in units of the level's sigma^2 (ORB-SLAM2 Initializer: 4,
  // LocalMapping: 5.991).
  double chi2 = 4.0;
  double sigma2Ref = 1.0;  // sigma^2 of the pyramid level of each observation
  double sigma2Cur = 1.0;
  // Rays with a parallax cosine at or above this are "low parallax" (0.99998 ~ 0.36 degrees).
  double maxCosParallax = 0.99998;
  // ORB-SLAM2's Initializer does not reject a low-parallax point for its depth sign (the sign is
  // meaningless for nearly parallel rays); such points still fail hasParallax(). false: the
  // depth must be positive in both cameras whatever the parallax.
  bool lowParallaxIgnoresDepthSign = true;
};

enum class PointRejection { None, NonFinite, BehindReference, BehindCurrent, ReprojectionReference, ReprojectionCurrent };

struct PointCheck {
  PointRejection rejection = PointRejection::None;
  double cosParallax = 1.0;
  double errSqRef = 0.0;  // squared reprojection errors in pixels^2 (when computed)
  double errSqCur = 0.0;
  bool lowParallax = true;

  bool accepted() const { return rejection == PointRejection::None; }
  // Accepted and with enough parallax: what ORB-SLAM2 keeps as a triangulated map point.
  bool good() const { return accepted() && !lowParallax; }
};

// Checks X_ref (in the reference camera frame) against its two observations (undistorted pixels).
PointCheck checkTriangulatedPoint(const Eigen::Vector3d& X_ref, const SE3& T_cur_ref, const PinholeCamera& camRef,
                                  const PinholeCamera& camCur, const Eigen::Vector2d& uvRef,
                                  const Eigen::Vector2d& uvCur, const PointCheckParams& params = {});

inline PointCheck checkTriangulatedPoint(const Eigen::Vector3d& X_ref, const SE3& T_cur_ref,
                                         const PinholeCamera& cam, const Eigen::Vector2d& uvRef,
                                         const Eigen::Vector2d& uvCur, const PointCheckParams& params = {}) {
  return checkTriangulatedPoint(X_ref, T_cur_ref, cam, cam, uvRef, uvCur, params);
}

const char* pointRejectionName(PointRejection r);

}  // namespace interpslam
