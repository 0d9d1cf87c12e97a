#pragma once
// Least-squares similarity (or rigid) alignment of two point sets: dst ~ scale * R * src + t
// (Umeyama, "Least-squares estimation of transformation parameters between two point patterns",
// PAMI 1991).
#include <vector>

#include <Eigen/Core>

namespace interpslam {

struct Similarity {
  double scale = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return scale * (R * p) + t; }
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
