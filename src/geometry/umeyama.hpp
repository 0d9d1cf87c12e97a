#pragma once
// Least-squares similarity (or rigid) alignment of two point sets: dst ~ scale * R * src + t
// (Umeyama, "Least-squares estimation of transformation parameters between two point patterns",
// PAMI 1991).
#include <vector>

#include <Eigen/Core>

#include "geometry/se3.hpp"

namespace interpslam {

// A similarity transform x' = scale * R x + t (Sim3: loop closing's keyframe poses S_cw and
// relative transforms, where a monocular map's scale may differ between its two ends).
struct Similarity {
  double scale = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Similarity() = default;
  Similarity(double s, const Eigen::Matrix3d& R_, const Eigen::Vector3d& t_) : scale(s), R(R_), t(t_) {}
  // A rigid transform (scale 1).
  explicit Similarity(const SE3& T) : R(T.R), t(T.t) {}
  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return scale * (R * p) + t; }
  Similarity operator*(const Similarity& o) const { return {scale * o.scale, R * o.R, scale * (R * o.t) + t}; }
  Similarity inverse() const {
    const Eigen::Matrix3d Rt = R.transpose();
    return {1.0 / scale, Rt, -(Rt * t) / scale};
  }
  // The camera pose a corrected S_cw stands for (ORB-SLAM2: [R t/s]): the same rotation and camera
  // centre, the world's scale taken out.
  SE3 toSE3() const { return {R, t / scale}; }
};

// Minimizes sum_i |dst_i - (s R src_i + t)|^2 over R in SO(3), t, and s > 0 when withScale (else
// s = 1). Degenerate input is handled, not rejected:
//  - one point, or all source points coincident: pure translation (R = I, s = 1);
//  - two points or collinear points: the result is still a least-squares minimizer, but the
//    rotation about the line is not determined by the data (the SVD picks one); position errors
//    after alignment are unaffected.
// Throws Error when the sets differ in size or are empty.
Similarity alignUmeyama(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                        bool withScale);

}  // namespace interpslam
