#include "geometry/umeyama.hpp"

#include <limits>
#include <string>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "util/error.hpp"

namespace interpslam {

Similarity alignUmeyama(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                        bool withScale) {
  if (src.size() != dst.size())
    throw Error("alignment: " + std::to_string(src.size()) + " source points but " +
                std::to_string(dst.size()) + " target points");
  if (src.empty()) throw Error("alignment: no points to align");
  const double n = static_cast<double>(src.size());

  Eigen::Vector3d meanSrc = Eigen::Vector3d::Zero(), meanDst = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < src.size(); ++i) {
    meanSrc += src[i];
    meanDst += dst[i];
  }
  meanSrc /= n;
  meanDst /= n;

  double varSrc = 0.0;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  // (1/n) sum (dst - meanDst)(src - meanSrc)^T
  for (std::size_t i = 0; i < src.size(); ++i) {
    Eigen::Vector3d a = src[i] - meanSrc;
    Eigen::Vector3d b = dst[i] - meanDst;
    varSrc += a.squaredNorm();
    cov += b * a.transpose();
  }
  varSrc /= n;
  cov /= n;

  Similarity S;
  const double eps = std::numeric_limits<double>::epsilon();
  if (varSrc <= eps * eps * (1.0 + meanSrc.squaredNorm())) {
    // All source points coincide: only the translation is determined.
    S.t = meanDst - meanSrc;
    return S;
  }

  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& U = svd.matrixU();
  const Eigen::Matrix3d& V = svd.matrixV();
  Eigen::Vector3d d = Eigen::Vector3d::Ones();
  if (U.determinant() * V.determinant() < 0.0) d(2) = -1.0;  // avoid a reflection
  S.R = U * d.asDiagonal() * V.transpose();
  S.scale = withScale ? svd.singularValues().dot(d) / varSrc : 1.0;
  S.t = meanDst - S.scale * S.R * meanSrc;
  return S;
}

}  // namespace interpslam
