#include <gtest/gtest.h>

#include <random>

#include "optim/bundle_adjuster.hpp"
#include "optim/pose_optimizer.hpp"

using namespace interpslam;

namespace {

PinholeCamera camera() {
  PinholeCamera c;
  c.fx = c.fy = 500;
  c.cx = 320;
  c.cy = 240;
  return c;
}

// Points in front of a camera at T_cw, with observations (optionally stereo), some outliers.
std::vector<PoseObservation> makeObservations(const SE3& T_cw, int n, bool stereo, int outliers, double noisePx,
                                              std::mt19937& rng) {
  PinholeCamera cam = camera();
  double bf = 40;
  std::uniform_real_distribution<double> U(-1, 1);
  std::normal_distribution<double> N(0, noisePx);
  std::vector<PoseObservation> obs;
  SE3 T_wc = T_cw.inverse();
  while (static_cast<int>(obs.size()) < n) {
    Eigen::Vector3d Xc(U(rng) * 2, U(rng) * 1.5, 2.5 + 1.5 * U(rng));
    Eigen::Vector2d uv = cam.project(Xc);
    if (!cam.inImage(uv)) continue;
    PoseObservation o;
    o.Xw = T_wc * Xc;
    o.uv = uv + Eigen::Vector2d(N(rng), N(rng));
    o.ur = stereo ? uv.x() - bf / Xc.z() + N(rng) : kNoRightCoordinate;
    if (static_cast<int>(obs.size()) < outliers) o.uv += Eigen::Vector2d(40 + 30 * U(rng), -35);
    obs.push_back(o);
  }
  return obs;
}

}  // namespace

TEST(PoseOptimizer, RecoversPerturbedPoseMonoAndStereoWithOutliers) {
  std::mt19937 rng(7);
  SE3 truth(expSO3({0.1, -0.2, 0.05}), {0.3, -0.1, 0.5});
  for (bool stereo : {false, true}) {
    auto obs = makeObservations(truth, 300, stereo, 30, 0.5, rng);
    SE3 init = SE3(expSO3({0.02, 0.03, -0.02}), {0.05, -0.04, 0.06}) * truth;
    auto r = optimizePose(init, obs, camera(), 40, {});
    EXPECT_LT(rotationAngle(r.T_cw.R * truth.R.transpose()), 2e-3) << stereo;
    EXPECT_LT((r.T_cw.inverse().t - truth.inverse().t).norm(), 5e-3) << stereo;
    int flaggedOutliers = 0, flaggedInliers = 0;
    for (int i = 0; i < 300; ++i) (i < 30 ? flaggedOutliers : flaggedInliers) += !r.inlier[i];
    EXPECT_EQ(flaggedOutliers, 30) << stereo;
    EXPECT_LT(flaggedInliers, 20) << stereo;  // ~5% of good points exceed the 95% chi2 gate
    EXPECT_EQ(r.inliers, 300 - flaggedOutliers - flaggedInliers);
  }
}

TEST(PoseOptimizer, NegativeRightCoordinatesAreStereoObservations) {
  // points close to the camera at the left border have u - bf/z < 0: they must still be stereo
  PinholeCamera cam = camera();
  const double bf = 200;  // a wide baseline makes many right coordinates negative
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  SE3 truth(expSO3({0.02, 0.05, 0}), {0.1, 0, 0.2});
  std::vector<PoseObservation> obs;
  int negative = 0;
  while (obs.size() < 200) {
    Eigen::Vector3d Xc(U(rng) * 1.5, U(rng), 1.5 + 0.5 * U(rng));
    Eigen::Vector2d uv = cam.project(Xc);
    if (!cam.inImage(uv)) continue;
    PoseObservation o{truth.inverse() * Xc, uv, uv.x() - bf / Xc.z(), 1.0};
    negative += o.ur < 0;
    obs.push_back(o);
  }
  ASSERT_GT(negative, 20);
  SE3 init = SE3(expSO3({0.01, 0, 0}), {0.02, 0, 0}) * truth;
  auto r = optimizePose(init, obs, cam, bf, {});
  EXPECT_EQ(r.inliers, 200);
  EXPECT_LT((r.T_cw.inverse().t - truth.inverse().t).norm(), 1e-6);
}

TEST(PoseOptimizer, TooFewObservationsReturnsInitialPose) {
  std::mt19937 rng(1);
  SE3 truth;
  auto obs = makeObservations(truth, 2, false, 0, 0, rng);
  auto r = optimizePose(truth, obs, camera(), 0, {});
  EXPECT_EQ(r.inliers, 0);
  EXPECT_LT((r.T_cw.t - truth.t).norm(), 1e-15);
}

TEST(BundleAdjuster, ReducesErrorWithFixedGaugeAndFlagsOutliers) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  std::normal_distribution<double> N(0, 0.5);
  PinholeCamera cam = camera();
  std::vector<SE3> truthPoses;
  for (int k = 0; k < 5; ++k) truthPoses.push_back(SE3(expSO3({0, 0.05 * k, 0}), {-0.2 * k, 0, 0}));
  std::vector<Eigen::Vector3d> truthPts;
  for (int i = 0; i < 200; ++i) truthPts.emplace_back(U(rng) * 2, U(rng) * 1.2, 4 + U(rng));
  BundleProblem p;
  p.poses = truthPoses;
  p.poseFixed = {1, 1, 0, 0, 0};  // two fixed keyframes fix the gauge (monocular scale too)
  for (int k = 2; k < 5; ++k) p.poses[k] = SE3(expSO3({0.01, -0.01, 0.01}), {0.03, -0.02, 0.02}) * truthPoses[k];
  for (const auto& X : truthPts) p.points.push_back(X + Eigen::Vector3d(N(rng), N(rng), N(rng)) * 0.05);
  int badObs = 0;
  for (int k = 0; k < 5; ++k)
    for (int i = 0; i < 200; ++i) {
      Eigen::Vector3d Xc = truthPoses[k] * truthPts[i];
      BundleObservation o{k, i, cam.project(Xc) + Eigen::Vector2d(N(rng), N(rng)) * 0.5, kNoRightCoordinate, 1.0};
      if (k == 3 && i < 10) {
        o.uv += Eigen::Vector2d(25, 25);
        ++badObs;
      }
      p.observations.push_back(o);
    }
  auto r = bundleAdjust(p, cam, 0, {});
  EXPECT_LT(r.finalCost, r.initialCost);
  for (int k = 2; k < 5; ++k) {
    EXPECT_LT((p.poses[k].inverse().t - truthPoses[k].inverse().t).norm(), 0.01) << k;
    EXPECT_LT(rotationAngle(p.poses[k].R * truthPoses[k].R.transpose()), 2e-3) << k;
  }
  EXPECT_LT((p.poses[0].t - truthPoses[0].t).norm(), 1e-12);  // fixed stays fixed
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(r.outlier[3 * 200 + i]) << i;
  EXPECT_LT(r.outliers, badObs + 30);
  double err = 0;
  for (int i = 10; i < 200; ++i) err += (p.points[i] - truthPts[i]).norm();
  EXPECT_LT(err / 190, 0.02);
}
