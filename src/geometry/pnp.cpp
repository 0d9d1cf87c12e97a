#include "geometry/pnp.hpp"

#include <cmath>
#include <numeric>

#include <opencv2/calib3d.hpp>

#include "geometry/two_view.hpp"
#include "util/error.hpp"

namespace interpslam {

namespace {

SE3 fromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  const Eigen::Vector3d w(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  const Eigen::Vector3d t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return SE3(expSO3(w), t);
}

// Inliers by reprojection error (and positive depth); returns the count and sets rms.
int selectInliers(const SE3& T, const std::vector<Eigen::Vector3d>& X, const std::vector<Eigen::Vector2d>& uv,
                  const PinholeCamera& cam, double maxErr, std::vector<bool>& mask, double& rms) {
  mask.assign(X.size(), false);
  int n = 0;
  double sum = 0;
  for (size_t i = 0; i < X.size(); ++i) {
    const Eigen::Vector3d Xc = T * X[i];
    if (!(Xc.z() > 0)) continue;
    const double e2 = (cam.project(Xc) - uv[i]).squaredNorm();
    if (!(e2 <= maxErr * maxErr)) continue;
    mask[i] = true;
    ++n;
    sum += e2;
  }
  rms = n > 0 ? std::sqrt(sum / n) : 0.0;
  return n;
}

}  // namespace

PnPResult estimatePosePnP(const std::vector<Eigen::Vector3d>& points_w, const std::vector<Eigen::Vector2d>& pixels,
                          const PinholeCamera& camera, const PnPParams& params) {
  if (points_w.size() != pixels.size())
    throw Error("estimatePosePnP: " + std::to_string(points_w.size()) + " points but " +
                std::to_string(pixels.size()) + " pixels");
  PnPResult r;
  const size_t n = points_w.size();
  r.inliers.assign(n, false);
  const size_t minN = static_cast<size_t>(std::max(6, params.minInliers));
  if (n < minN) {
    r.message = "too few correspondences: " + std::to_string(n) + ", at least " + std::to_string(minN) + " needed";
    return r;
  }

  // Seeded shuffle: OpenCV's RANSAC sampling is fixed for a given input order.
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  SplitMix64 rng(params.seed);
  for (size_t i = n; i > 1; --i) std::swap(order[i - 1], order[static_cast<size_t>(rng.uniform(i))]);
  std::vector<cv::Point3d> obj(n);
  std::vector<cv::Point2d> img(n);
  for (size_t k = 0; k < n; ++k) {
    const auto& X = points_w[order[k]];
    const auto& u = pixels[order[k]];
    obj[k] = {X.x(), X.y(), X.z()};
    img[k] = {u.x(), u.y()};
  }

  const cv::Mat K = camera.cvK();
  cv::Mat rvec, tvec;
  std::vector<int> idx;
  bool ok = false;
  try {
    ok = cv::solvePnPRansac(obj, img, K, cv::noArray(), rvec, tvec, false, params.maxIterations,
                            static_cast<float>(params.maxReprojErrorPx), params.confidence, idx, cv::SOLVEPNP_EPNP);
  } catch (const cv::Exception& e) {
    r.message = std::string("EPnP RANSAC failed: ") + e.what();
    return r;
  }
  if (!ok || rvec.empty() || static_cast<int>(idx.size()) < params.minInliers) {
    r.message = "EPnP RANSAC found " + std::to_string(idx.size()) + " inliers, " + std::to_string(params.minInliers) +
                " needed";
    return r;
  }
  rvec.convertTo(rvec, CV_64F);
  tvec.convertTo(tvec, CV_64F);

  // Inliers over the original order.
  const std::vector<Eigen::Vector3d>& X = points_w;
  SE3 T = fromRvecTvec(rvec, tvec);
  std::vector<bool> mask;
  double rms = 0;
  int count = selectInliers(T, X, pixels, camera, params.maxReprojErrorPx, mask, rms);

  if (params.refine) {
    for (int round = 0; round < 2 && count >= 6; ++round) {
      std::vector<cv::Point3d> o;
      std::vector<cv::Point2d> p;
      for (size_t i = 0; i < n; ++i)
        if (mask[i]) {
          o.emplace_back(points_w[i].x(), points_w[i].y(), points_w[i].z());
          p.emplace_back(pixels[i].x(), pixels[i].y());
        }
      cv::Mat rv = rvec.clone(), tv = tvec.clone();
      cv::solvePnPRefineLM(o, p, K, cv::noArray(), rv, tv);
      const SE3 Tn = fromRvecTvec(rv, tv);
      std::vector<bool> maskN;
      double rmsN = 0;
      const int countN = selectInliers(Tn, X, pixels, camera, params.maxReprojErrorPx, maskN, rmsN);
      if (countN < count || (countN == count && rmsN >= rms)) break;
      const bool same = maskN == mask;
      T = Tn, rvec = rv, tvec = tv, mask = std::move(maskN), count = countN, rms = rmsN;
      if (same) break;
    }
  }

  r.T_cw = T;
  r.inliers = std::move(mask);
  r.numInliers = count;
  r.rmsErrorPx = rms;
  if (count < params.minInliers) {
    r.message = "only " + std::to_string(count) + " inliers after refinement, " + std::to_string(params.minInliers) +
                " needed";
    return r;
  }
  r.success = true;
  r.message = "PnP: " + std::to_string(count) + "/" + std::to_string(n) + " inliers, rms " + std::to_string(rms) + " px";
  return r;
}

}  // namespace interpslam
