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

// ---------------------------------------------------------------------------------------------
// Sim3 optimization and the essential graph (loop closing)

#include "optim/sim3_optimizer.hpp"

TEST(Sim3Optimizer, RefinesAPerturbedSimilarityAndDropsOutliers) {
  std::mt19937 rng(5);
  const PinholeCamera cam = camera();
  const Similarity truth(1.4, expSO3({0.1, 0.2, -0.05}), {0.2, 0.1, -0.3});
  std::uniform_real_distribution<double> U(-1, 1);
  std::normal_distribution<double> N(0, 0.5);
  std::vector<Sim3Correspondence> m;
  while (m.size() < 60) {
    Sim3Correspondence c;
    c.p2 = Eigen::Vector3d(2 * U(rng), 1.5 * U(rng), 4 + 2 * U(rng));
    c.p1 = truth * c.p2;
    if (c.p1.z() <= 0.5 || !cam.inImage(cam.project(c.p1)) || !cam.inImage(cam.project(c.p2))) continue;
    c.uv1 = cam.project(c.p1) + Eigen::Vector2d(N(rng), N(rng));
    c.uv2 = cam.project(c.p2) + Eigen::Vector2d(N(rng), N(rng));
    if (m.size() < 8) c.uv1 += Eigen::Vector2d(30, -25);  // outliers
    m.push_back(c);
  }
  Similarity S(1.2, expSO3({0.12, 0.17, -0.02}), {0.25, 0.05, -0.2});
  std::vector<char> inlier;
  const int n = optimizeSim3(S, m, inlier, cam);
  EXPECT_EQ(n, 52);
  for (int i = 0; i < 8; ++i) EXPECT_FALSE(inlier[i]);
  EXPECT_NEAR(S.scale, 1.4, 0.02);
  EXPECT_LT(rotationAngle(S.R * truth.R.transpose()), 0.005);
  EXPECT_LT((S.t - truth.t).norm(), 0.03);
}

TEST(PoseGraph, ALoopEdgeSpreadsTheDriftOverTheChainAndTheFixedVertexStays) {
  // 12 poses on a circle; odometry edges from the truth, the estimates drifted (a yaw and a scale
  // error per step, as a monocular chain), one loop edge from the truth between the last and the first
  constexpr int n = 12;
  std::vector<Similarity> truth, drifted;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    const SE3 T_wc(expSO3({0, a, 0}), {5 * std::sin(a), 0, 5 * std::cos(a)});
    truth.push_back(Similarity(T_wc.inverse()));
  }
  PoseGraph g;
  g.S_iw.push_back(truth[0]);
  for (int i = 1; i < n; ++i) {
    const Similarity step = truth[i] * truth[i - 1].inverse();
    const Similarity noisy = Similarity(1.03, expSO3({0, 0.02, 0}), {0, 0, 0}) * step;
    g.S_iw.push_back(noisy * g.S_iw.back());
  }
  drifted = g.S_iw;
  g.fixed.assign(n, 0);
  g.fixed[0] = 1;
  for (int i = 1; i < n; ++i) g.edges.push_back({i - 1, i, truth[i] * truth[i - 1].inverse()});
  g.edges.push_back({n - 1, 0, truth[0] * truth[n - 1].inverse()});
  auto centreError = [&](const std::vector<Similarity>& est) {
    double worst = 0;
    for (int i = 0; i < n; ++i) worst = std::max(worst, (est[i].inverse().t - truth[i].inverse().t).norm());
    return worst;
  };
  const double before = centreError(g.S_iw);
  const PoseGraphResult r = optimizePoseGraph(g);
  EXPECT_LT(r.finalCost, 1e-3 * r.initialCost);
  EXPECT_GT(before, 1.0);
  EXPECT_LT(centreError(g.S_iw), 0.01);
  EXPECT_LT((g.S_iw[0].t - drifted[0].t).norm(), 1e-12);
  // with the scale fixed the scales stay as they were
  PoseGraph rigid = g;
  rigid.S_iw = drifted;
  PoseGraphOptions o;
  o.fixScale = true;
  optimizePoseGraph(rigid, o);
  for (int i = 0; i < n; ++i) EXPECT_DOUBLE_EQ(rigid.S_iw[i].scale, drifted[i].scale);
}
