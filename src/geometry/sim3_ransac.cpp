#include "geometry/sim3_ransac.hpp"

#include <algorithm>
#include <cmath>

#include "util/splitmix64.hpp"

namespace interpslam {

namespace {

bool reprojects(const Eigen::Vector3d& X, const Eigen::Vector2d& uv, double sigma2, const PinholeCamera& cam,
                double chi2) {
  if (!(X.z() > 0) || !X.allFinite()) return false;
  return (cam.project(X) - uv).squaredNorm() < chi2 * sigma2;
}

int countInliers(const std::vector<Sim3Correspondence>& m, const Similarity& S12, const PinholeCamera& cam,
                 double chi2, std::vector<char>& inlier) {
  inlier.assign(m.size(), 0);
  int n = 0;
  for (std::size_t i = 0; i < m.size(); ++i)
    if (isSim3Inlier(m[i], S12, cam, chi2)) {
      inlier[i] = 1;
      ++n;
    }
  return n;
}

}  // namespace

bool isSim3Inlier(const Sim3Correspondence& c, const Similarity& S12, const PinholeCamera& camera, double chi2) {
  return reprojects(S12 * c.p2, c.uv1, c.sigma2_1, camera, chi2) &&
         reprojects(S12.inverse() * c.p1, c.uv2, c.sigma2_2, camera, chi2);
}

Sim3RansacResult estimateSim3Ransac(const std::vector<Sim3Correspondence>& m, const PinholeCamera& cam,
                                    const Sim3RansacOptions& o) {
  Sim3RansacResult best;
  best.inlier.assign(m.size(), 0);
  const int n = static_cast<int>(m.size());
  if (n < 3 || n < o.minInliers) return best;
  SplitMix64 rng{o.seed * 0x9E3779B97F4A7C15ull + 0x5EED5113ull};
  // ORB-SLAM2's iteration bound: enough to draw an all-inlier triple with `probability` if
  // minInliers of the n were inliers
  const double w = static_cast<double>(o.minInliers) / n;
  int iterations = o.maxIterations;
  if (w < 1.0) {
    const double needed = std::ceil(std::log(1.0 - o.probability) / std::log(1.0 - w * w * w));
    if (std::isfinite(needed)) iterations = std::min(o.maxIterations, std::max(1, static_cast<int>(needed)));
  } else {
    iterations = 1;
  }
  std::vector<char> inl;
  std::vector<Eigen::Vector3d> src(3), dst(3);
  for (int it = 0; it < iterations; ++it) {
    int idx[3];
    idx[0] = static_cast<int>(rng.below(n));
    do idx[1] = static_cast<int>(rng.below(n));
    while (idx[1] == idx[0]);
    do idx[2] = static_cast<int>(rng.below(n));
    while (idx[2] == idx[0] || idx[2] == idx[1]);
    for (int k = 0; k < 3; ++k) {
      src[k] = m[idx[k]].p2;
      dst[k] = m[idx[k]].p1;
    }
    // a degenerate (collinear) triple leaves the rotation about its line free: skip it
    if ((src[1] - src[0]).cross(src[2] - src[0]).norm() < 1e-12 * (1.0 + src[0].squaredNorm())) continue;
    const Similarity S = alignUmeyama(src, dst, !o.fixScale);
    if (!(S.scale > 0) || !S.t.allFinite()) continue;
    const int k = countInliers(m, S, cam, o.chi2, inl);
    ++best.iterations;
    if (k > best.inliers) {
      best.inliers = k;
      best.S12 = S;
      best.inlier = inl;
    }
  }
  if (best.inliers < std::max(3, o.minInliers)) {
    best.found = false;
    return best;
  }
  // refit on the inliers; kept when it does not lose any
  src.clear();
  dst.clear();
  for (int i = 0; i < n; ++i)
    if (best.inlier[i]) {
      src.push_back(m[i].p2);
      dst.push_back(m[i].p1);
    }
  const Similarity refit = alignUmeyama(src, dst, !o.fixScale);
  if (refit.scale > 0 && refit.t.allFinite()) {
    const int k = countInliers(m, refit, cam, o.chi2, inl);
    if (k >= best.inliers) {
      best.inliers = k;
      best.S12 = refit;
      best.inlier = inl;
    }
  }
  best.found = true;
  return best;
}

}  // namespace interpslam
