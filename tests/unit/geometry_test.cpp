#include <gtest/gtest.h>

#include <cmath>

#include "geometry/pinhole_camera.hpp"
#include "geometry/se3.hpp"

using namespace interpslam;

TEST(SE3, InverseAndComposeAreConsistent) {
  SE3 a(expSO3({0.1, -0.2, 0.3}), {1, 2, 3});
  SE3 b(expSO3({-0.4, 0.05, 0.2}), {-1, 0.5, 2});
  SE3 id = a * a.inverse();
  EXPECT_LT((id.R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_LT(id.t.norm(), 1e-12);
  Eigen::Vector3d p(0.3, -0.7, 1.1);
  EXPECT_LT(((a * b) * p - a * (b * p)).norm(), 1e-12);
}

TEST(SE3, RotationAngleMatchesPaperFormula) {
  for (double angle : {0.0, 0.01, 0.03, 0.5, 1.5, 3.0}) {
    Eigen::Matrix3d R = expSO3(Eigen::Vector3d(1, 2, -1).normalized() * angle);
    EXPECT_NEAR(rotationAngle(R), angle, 1e-7) << angle;
  }
}

TEST(SE3, LogExpRoundTrip) {
  Eigen::Vector3d w(0.3, -0.1, 0.7);
  EXPECT_LT((logSO3(expSO3(w)) - w).norm(), 1e-12);
}

TEST(SE3, QuaternionRoundTripAndSign) {
  SE3 a(expSO3({2.5, 0.4, -0.3}), {0, 0, 1});
  auto q = a.quaternion();
  EXPECT_GE(q.w(), 0.0);
  EXPECT_NEAR(q.norm(), 1.0, 1e-12);
  EXPECT_LT((SE3::fromQuaternion(q, a.t).R - a.R).norm(), 1e-12);
}

TEST(SE3, ProjectToSO3FixesRoundedMatrix) {
  Eigen::Matrix3d R = expSO3({0.2, 0.3, 0.1});
  Eigen::Matrix3d noisy = R;
  noisy(0, 1) += 1e-4;
  Eigen::Matrix3d P = projectToSO3(noisy);
  EXPECT_NEAR(P.determinant(), 1.0, 1e-12);
  EXPECT_LT((P * P.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_LT((P - R).norm(), 1e-4);
}

TEST(SE3, InterpolateMidpoint) {
  SE3 a(Eigen::Matrix3d::Identity(), {0, 0, 0});
  SE3 b(expSO3({0, 0.2, 0}), {2, 0, 0});
  SE3 m = interpolate(a, b, 0.5);
  EXPECT_NEAR(rotationAngle(m.R), 0.1, 1e-9);
  EXPECT_LT((m.t - Eigen::Vector3d(1, 0, 0)).norm(), 1e-12);
}

TEST(PinholeCamera, ProjectUnprojectRoundTrip) {
  PinholeCamera cam;
  cam.fx = 525;
  cam.fy = 520;
  Eigen::Vector3d X(0.3, -0.2, 2.5);
  auto uv = cam.project(X);
  EXPECT_LT((cam.unproject(uv, 2.5) - X).norm(), 1e-12);
}

TEST(PinholeCamera, UndistortInvertsDistortion) {
  PinholeCamera cam;
  cam.dist = {0.2, -0.1, 0.001, -0.002, 0.0};
  // distort a known undistorted point by the model, then undistort it back
  double x = 0.2, y = -0.15, r2 = x * x + y * y;
  double radial = 1 + cam.dist[0] * r2 + cam.dist[1] * r2 * r2;
  double xd = x * radial + 2 * cam.dist[2] * x * y + cam.dist[3] * (r2 + 2 * x * x);
  double yd = y * radial + cam.dist[2] * (r2 + 2 * y * y) + 2 * cam.dist[3] * x * y;
  std::vector<cv::Point2f> raw{{float(cam.fx * xd + cam.cx), float(cam.fy * yd + cam.cy)}};
  auto und = cam.undistortPoints(raw);
  EXPECT_NEAR(und[0].x, cam.fx * x + cam.cx, 0.05);
  EXPECT_NEAR(und[0].y, cam.fy * y + cam.cy, 0.05);
}

TEST(PinholeCamera, DistortPointIsTheInverseOfUndistortPoints) {
  // TUM freiburg1's calibration (strong radial distortion), points over the whole image
  PinholeCamera cam;
  cam.fx = 517.3;
  cam.fy = 516.5;
  cam.cx = 318.6;
  cam.cy = 255.3;
  cam.dist = {0.262383, -0.953104, -0.005358, 0.002628, 1.163314};
  std::vector<cv::Point2f> raw;
  for (float v = 20; v < 480; v += 75)
    for (float u = 20; u < 640; u += 100) raw.emplace_back(u, v);
  const auto und = cam.undistortPoints(raw);
  double largestShift = 0;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const Eigen::Vector2d back = cam.distortPoint({und[i].x, und[i].y});
    EXPECT_NEAR(back.x(), raw[i].x, 0.02) << i;
    EXPECT_NEAR(back.y(), raw[i].y, 0.02) << i;
    largestShift = std::max(largestShift, std::hypot(double(und[i].x - raw[i].x), double(und[i].y - raw[i].y)));
  }
  EXPECT_GT(largestShift, 5.0);  // the test means something: distortion moves the corners
  PinholeCamera none;
  EXPECT_EQ(none.distortPoint({12.5, 7.25}), Eigen::Vector2d(12.5, 7.25));
}

#include "geometry/right_coordinate.hpp"

TEST(RightCoordinate, NegativeValuesAreValidOnlyTheSentinelMeansNoDepth) {
  // a close point near the left border: u = 10 px, bf / z = 40 / 1 = 40 px -> u_r = -30 px
  EXPECT_TRUE(hasRightCoordinate(10.0 - 40.0 / 1.0));
  EXPECT_TRUE(hasRightCoordinate(0.0));
  EXPECT_FALSE(hasRightCoordinate(kNoRightCoordinate));
}

// ---------------------------------------------------------------------------------------------
// Similarity (Sim3) and its RANSAC (loop closing)

#include "geometry/sim3_ransac.hpp"

#include <random>

namespace {

PinholeCamera sim3Camera() {
  PinholeCamera c;
  c.fx = c.fy = 500;
  c.cx = 320;
  c.cy = 240;
  return c;
}

// Points seen by camera 2, their place in camera 1 through S12, and exact keypoints in both
// images; the first `outliers` correspondences get a wrong point in camera 1.
std::vector<Sim3Correspondence> sim3Matches(const Similarity& S12, int n, int outliers, std::mt19937& rng) {
  const PinholeCamera cam = sim3Camera();
  std::uniform_real_distribution<double> U(-1, 1);
  std::vector<Sim3Correspondence> out;
  while (static_cast<int>(out.size()) < n) {
    Sim3Correspondence c;
    c.p2 = Eigen::Vector3d(2 * U(rng), 1.5 * U(rng), 4 + 2 * U(rng));
    c.p1 = S12 * c.p2;
    if (c.p1.z() <= 0.5 || !cam.inImage(cam.project(c.p1)) || !cam.inImage(cam.project(c.p2))) continue;
    c.uv1 = cam.project(c.p1);
    c.uv2 = cam.project(c.p2);
    if (static_cast<int>(out.size()) < outliers) c.p1 = S12 * Eigen::Vector3d(2 * U(rng), 1.5 * U(rng), 4 + 2 * U(rng));
    out.push_back(c);
  }
  return out;
}

Similarity someSim3(double scale) {
  return {scale, expSO3({0.05, -0.2, 0.1}), {0.3, -0.1, 0.4}};
}

}  // namespace

TEST(Similarity, ComposeInverseAndPoseAgree) {
  const Similarity S = someSim3(1.7), T(0.6, expSO3({0.3, 0.1, -0.2}), {1, 2, 3});
  const Eigen::Vector3d p(0.2, -0.4, 2.0);
  EXPECT_LT(((S * T) * p - S * (T * p)).norm(), 1e-12);
  EXPECT_LT((S.inverse() * (S * p) - p).norm(), 1e-12);
  // the pose of a scaled S_cw: same rotation, the camera centre in the scaled world
  const SE3 pose = S.toSE3();
  EXPECT_LT((pose.inverse().t - S.inverse().t).norm(), 1e-12);
  EXPECT_LT((pose.R - S.R).norm(), 1e-12);
}

TEST(Sim3Ransac, RecoversTheSimilarityAndItsInliersDespiteOutliers) {
  std::mt19937 rng(7);
  const Similarity truth = someSim3(1.7);
  const auto matches = sim3Matches(truth, 80, 30, rng);
  Sim3RansacOptions o;
  o.seed = 3;
  const Sim3RansacResult r = estimateSim3Ransac(matches, sim3Camera(), o);
  ASSERT_TRUE(r.found);
  EXPECT_NEAR(r.S12.scale, 1.7, 1e-6);
  EXPECT_LT((r.S12.R - truth.R).norm(), 1e-6);
  EXPECT_LT((r.S12.t - truth.t).norm(), 1e-6);
  EXPECT_EQ(r.inliers, 50);
  for (int i = 0; i < 30; ++i) EXPECT_FALSE(r.inlier[i]) << i;
  for (int i = 30; i < 80; ++i) EXPECT_TRUE(r.inlier[i]) << i;
}

TEST(Sim3Ransac, FixedScaleFindsTheRigidTransformAndTooFewInliersFindNothing) {
  std::mt19937 rng(11);
  const Similarity rigid = someSim3(1.0);
  Sim3RansacOptions o;
  o.fixScale = true;
  const Sim3RansacResult r = estimateSim3Ransac(sim3Matches(rigid, 40, 10, rng), sim3Camera(), o);
  ASSERT_TRUE(r.found);
  EXPECT_DOUBLE_EQ(r.S12.scale, 1.0);
  EXPECT_LT((r.S12.t - rigid.t).norm(), 1e-6);
  // a scaled truth cannot be explained with the scale fixed: its reprojections miss
  const Sim3RansacResult scaled = estimateSim3Ransac(sim3Matches(someSim3(2.0), 40, 0, rng), sim3Camera(), o);
  EXPECT_LT(scaled.inliers, 40);
  // 15 correspondences cannot reach 20 inliers
  EXPECT_FALSE(estimateSim3Ransac(sim3Matches(rigid, 15, 0, rng), sim3Camera(), {}).found);
  EXPECT_FALSE(estimateSim3Ransac({}, sim3Camera(), {}).found);
}

#include "geometry/rolling_shutter.hpp"

namespace {

PinholeCamera vgaCamera() {
  PinholeCamera cam;
  cam.fx = cam.fy = 500;
  cam.cx = 319.5;
  cam.cy = 239.5;
  cam.width = 640;
  cam.height = 480;
  return cam;
}

// Where a camera turning at omega with this shutter sees X (camera frame at the frame's time): in
// the row whose exposure time puts it there, found by fixed-point iteration.
Eigen::Vector2d seenThroughRollingShutter(const PinholeCamera& cam, const RollingShutter& shutter,
                                          const Eigen::Vector3d& omega, const Eigen::Vector3d& X) {
  Eigen::Vector2d p = cam.project(X);
  for (int it = 0; it < 30; ++it) p = cam.project(expSO3(shutter.rowTime(p.y(), cam.height) * omega) * X);
  return p;
}

}  // namespace

TEST(RollingShutter, CorrectedKeypointsAreWhereAGlobalShutterAtTheFrameTimeSeesThem) {
  // A camera turning at omega with a 30 ms readout (seenThroughRollingShutter). Corrected, every keypoint lies where the
  // camera at the frame's time (the middle row's) projects the point.
  const PinholeCamera cam = vgaCamera();
  const RollingShutter shutter{0.03};
  EXPECT_DOUBLE_EQ(shutter.rowTime(239.5, 480), 0.0);
  EXPECT_NEAR(shutter.rowTime(0, 480), -0.015, 1e-4);
  EXPECT_NEAR(shutter.rowTime(479, 480), 0.015, 1e-4);
  const Eigen::Vector3d omega(0.4, 2.5, -0.6);  // rad/s, R_cur_prev per second
  std::vector<cv::KeyPoint> keys, truth;
  std::vector<float> rows;
  double largestShift = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d X((i % 20 - 9.5) * 0.18, (i / 20 - 4.5) * 0.17, 2.0 + 0.015 * i);
    const Eigen::Vector2d p = seenThroughRollingShutter(cam, shutter, omega, X);
    keys.emplace_back(cv::Point2f(static_cast<float>(p.x()), static_cast<float>(p.y())), 8.0f);
    rows.push_back(static_cast<float>(p.y()));
    const Eigen::Vector2d g = cam.project(X);
    truth.emplace_back(cv::Point2f(static_cast<float>(g.x()), static_cast<float>(g.y())), 8.0f);
    largestShift = std::max(largestShift, (p - g).norm());
  }
  EXPECT_GT(largestShift, 10.0);  // the uncorrected keypoints are far off at the top and bottom
  std::vector<cv::KeyPoint> corrected = keys;
  correctRollingShutter(corrected, rows, 480, cam, shutter, omega);
  for (std::size_t i = 0; i < keys.size(); ++i) {
    EXPECT_NEAR(corrected[i].pt.x, truth[i].pt.x, 0.01) << i;
    EXPECT_NEAR(corrected[i].pt.y, truth[i].pt.y, 0.01) << i;
  }
  // a global shutter, or a camera that does not turn: nothing moves
  for (const auto& [s, w] : {std::pair{RollingShutter{0.0}, omega}, std::pair{shutter, Eigen::Vector3d::Zero().eval()}}) {
    std::vector<cv::KeyPoint> same = keys;
    correctRollingShutter(same, rows, 480, cam, s, w);
    for (std::size_t i = 0; i < keys.size(); ++i) EXPECT_EQ(same[i].pt, keys[i].pt);
  }
}

TEST(RollingShutter, TheReadoutIsEstimatedFromTheResidualsWithoutGroundTruth) {
  // Frames of a camera turning at about 1.5 rad/s with a 20 ms readout, tracked as if its shutter
  // were global (current readout 0, keypoints uncorrected) at the pose of the frame's time: the
  // estimator's step from 0 lands near 20 ms. A global shutter gives about 0, and frames slower
  // than 0.5 rad/s give nothing.
  const PinholeCamera cam = vgaCamera();
  auto frameObservations = [&](const Eigen::Vector3d& omega, double readout, int seed) {
    std::vector<ReadoutEstimator::Observation> obs;
    const RollingShutter shutter{readout};
    for (int i = 0; i < 300; ++i) {
      const double a = std::sin(1.7 * i + seed), b = std::cos(2.3 * i + 0.5 * seed);
      const Eigen::Vector3d X(1.6 * a, 1.2 * b, 2.0 + 1.5 * std::abs(std::sin(0.37 * i + seed)));
      const Eigen::Vector2d p = seenThroughRollingShutter(cam, shutter, omega, X);
      obs.push_back({X, p, p.y(), 1.0});
    }
    return obs;
  };
  auto turning = [](int f) { return Eigen::Vector3d(0.3 * std::sin(f), 1.4, 0.4 * std::cos(f)); };
  for (const double truth : {0.02, 0.0}) {
    ReadoutEstimator e;
    for (int f = 0; f < 10; ++f)
      e.addFrame(frameObservations(turning(f), truth, f), turning(f), 480, cam);
    EXPECT_EQ(e.frames(), 10);
    EXPECT_NEAR(e.estimate(0.0, 1.0 / 30, 0.05), truth, 0.002) << "readout " << truth;
  }
  // a few frames of a batch that say otherwise (6 of 16, as if 35 ms) do not carry its step: the
  // weighted median, not the mean (which goes to 25.6 ms)
  ReadoutEstimator mixed;
  for (int f = 0; f < 16; ++f)
    mixed.addFrame(frameObservations(turning(f), f < 10 ? 0.02 : 0.035, f), turning(f), 480, cam);
  EXPECT_NEAR(mixed.estimate(0.0, 1.0 / 30, 0.05), 0.02, 0.002);
  // a step is at most maxStep, and the readout stays in [0, maxReadout]
  EXPECT_NEAR(mixed.estimate(0.0, 1.0 / 30, 0.01), 0.01, 1e-12);
  EXPECT_NEAR(mixed.estimate(0.0, 0.015, 0.05), 0.015, 1e-12);
  EXPECT_NEAR(mixed.estimate(0.004, 1.0 / 30, 0.05), 0.024, 0.002);  // a step from the current readout
  // frames slower than 0.5 rad/s add nothing
  ReadoutEstimator slow;
  for (const Eigen::Vector3d& rate : {Eigen::Vector3d(0.05, 0.1, 0), Eigen::Vector3d(0.1, 0.4, 0.1)})
    slow.addFrame(frameObservations(rate, 0.02, 1), rate, 480, cam);
  EXPECT_EQ(slow.frames(), 0);
  EXPECT_DOUBLE_EQ(slow.estimate(0.013, 1.0 / 30, 0.01), 0.013);  // nothing learned: the readout stays
}
