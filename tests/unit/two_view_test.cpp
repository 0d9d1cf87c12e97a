// Two-view geometry: triangulation, H / F estimation and decomposition, and the ORB-SLAM2-style
// monocular initializer on synthetic scenes with noise and outliers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "geometry/pinhole_camera.hpp"
#include "geometry/pnp.hpp"
#include "geometry/se3.hpp"
#include "geometry/triangulation.hpp"
#include "geometry/two_view.hpp"
#include "util/error.hpp"

using namespace interpslam;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Test-local random numbers built on the library's platform-independent PRNG.
class TestRng {
 public:
  explicit TestRng(std::uint64_t seed) : rng_(seed) {}
  double uniform(double a, double b) { return a + (b - a) * (static_cast<double>(rng_.next() >> 11) * 0x1.0p-53); }
  double gaussian(double sigma) {  // Box-Muller
    const double u1 = std::max(uniform(0, 1), 1e-300), u2 = uniform(0, 1);
    return sigma * std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
  }
  std::uint64_t index(std::uint64_t n) { return rng_.uniform(n); }

 private:
  SplitMix64 rng_;
};

PinholeCamera testCamera() {
  PinholeCamera cam;
  cam.fx = 520;
  cam.fy = 515;
  cam.cx = 320;
  cam.cy = 240;
  cam.width = 640;
  cam.height = 480;
  return cam;
}

// T_cur_ref for a camera whose centre moves to `centerCur` (reference frame) and turns ~2.6 degrees.
SE3 motionTo(const Eigen::Vector3d& centerCur) {
  const Eigen::Matrix3d R = expSO3(Eigen::Vector3d(0.01, -0.04, 0.02));
  return SE3(R, -R * centerCur);
}

// Mostly sideways (plus a little up and forward) by `baseline`.
SE3 sidewaysMotion(double baseline) { return motionTo(Eigen::Vector3d(baseline, 0.1 * baseline, 0.15 * baseline)); }

// The planar scenes: a plane through (0, 0, 6) tilted ~50 degrees (normal n, n^T X = d).
const Eigen::Vector3d kPlaneNormal = Eigen::Vector3d(0.8, -0.3, -1.0).normalized();
const double kPlaneDistance = kPlaneNormal.dot(Eigen::Vector3d(0, 0, 6));

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

Eigen::Matrix3d trueFundamental(const PinholeCamera& cam, const SE3& T) {
  const Eigen::Matrix3d Kinv = cam.K().inverse();
  return Kinv.transpose() * skew(T.t) * T.R * Kinv;
}

struct Scene {
  std::vector<Eigen::Vector2d> ref, cur;  // keypoints; the current ones are stored permuted
  std::vector<TwoViewMatch> matches;
  std::vector<bool> isOutlier;             // per match
  std::vector<Eigen::Vector3d> truePoints;  // per match (reference frame), inliers only
  SE3 T_cur_ref;
};

enum class SceneKind { General, Planar };

// numInliers true correspondences (noise sigma px) plus numOutliers gross mismatches that lie at
// least 10 px off their true epipolar line.
Scene makeScene(SceneKind kind, const SE3& T, int numInliers, int numOutliers, double noise, std::uint64_t seed) {
  const PinholeCamera cam = testCamera();
  TestRng rng(seed);
  Scene s;
  s.T_cur_ref = T;
  const Eigen::Vector3d n = kPlaneNormal;
  const double d = kPlaneDistance;
  std::vector<Eigen::Vector2d> curOrdered;
  while (static_cast<int>(s.ref.size()) < numInliers) {
    const Eigen::Vector2d uv(rng.uniform(10, 630), rng.uniform(10, 470));
    Eigen::Vector3d X;
    if (kind == SceneKind::General) {
      X = cam.unproject(uv, rng.uniform(3.0, 9.0));
    } else {
      const Eigen::Vector3d ray = cam.unproject(uv, 1.0);
      X = ray * (d / n.dot(ray));
    }
    const Eigen::Vector3d Xc = T * X;
    if (X.z() <= 0.5 || Xc.z() <= 0.5) continue;
    const Eigen::Vector2d uvCur = cam.project(Xc);
    if (!cam.inImage(uvCur)) continue;
    s.ref.push_back(uv + Eigen::Vector2d(rng.gaussian(noise), rng.gaussian(noise)));
    curOrdered.push_back(uvCur + Eigen::Vector2d(rng.gaussian(noise), rng.gaussian(noise)));
    s.truePoints.push_back(X);
    s.isOutlier.push_back(false);
  }
  const Eigen::Matrix3d F = trueFundamental(cam, T);
  while (static_cast<int>(s.ref.size()) < numInliers + numOutliers) {
    const Eigen::Vector2d a(rng.uniform(0, 640), rng.uniform(0, 480)), b(rng.uniform(0, 640), rng.uniform(0, 480));
    const Eigen::Vector3d l = F * a.homogeneous();
    if (std::abs(l.dot(b.homogeneous())) / l.head<2>().norm() < 10.0) continue;
    s.ref.push_back(a);
    curOrdered.push_back(b);
    s.truePoints.push_back(Eigen::Vector3d::Zero());
    s.isOutlier.push_back(true);
  }
  // Shuffle the match order (so outliers are not all at the end) and permute the current
  // keypoints so that the matches really index two different lists.
  const size_t total = s.ref.size();
  std::vector<size_t> order(total), curSlot(total);
  for (size_t i = 0; i < total; ++i) order[i] = curSlot[i] = i;
  for (size_t i = total; i > 1; --i) std::swap(order[i - 1], order[rng.index(i)]);
  for (size_t i = total; i > 1; --i) std::swap(curSlot[i - 1], curSlot[rng.index(i)]);
  Scene out;
  out.T_cur_ref = T;
  out.cur.resize(total);
  for (size_t k = 0; k < total; ++k) {
    const size_t i = order[k];
    out.ref.push_back(s.ref[i]);
    out.cur[curSlot[k]] = curOrdered[i];
    out.matches.push_back({static_cast<int>(k), static_cast<int>(curSlot[k])});
    out.isOutlier.push_back(s.isOutlier[i]);
    out.truePoints.push_back(s.truePoints[i]);
  }
  return out;
}

double angleBetweenDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) / kDeg;
}

// Checks pose, structure and outlier rejection of a successful initialization against the truth.
void expectMatchesTruth(const TwoViewResult& r, const Scene& s) {
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_EQ(r.failure, TwoViewFailure::None);
  EXPECT_LT(rotationAngle(r.T_cur_ref.R * s.T_cur_ref.R.transpose()) / kDeg, 0.5);
  EXPECT_LT(angleBetweenDeg(r.T_cur_ref.t, s.T_cur_ref.t), 2.0);
  EXPECT_NEAR(r.T_cur_ref.t.norm(), 1.0, 1e-9);
  EXPECT_GE(r.parallaxDeg, 1.0);

  const double scale = s.T_cur_ref.t.norm();
  int inliers = 0, triangulatedInliers = 0;
  std::vector<double> relErr;
  for (size_t i = 0; i < s.matches.size(); ++i) {
    if (s.isOutlier[i]) {
      EXPECT_FALSE(r.triangulated[i]) << "outlier match " << i << " was triangulated";
      continue;
    }
    ++inliers;
    if (!r.triangulated[i]) continue;
    ++triangulatedInliers;
    relErr.push_back((r.points[i] * scale - s.truePoints[i]).norm() / s.truePoints[i].norm());
  }
  EXPECT_EQ(r.numTriangulated, triangulatedInliers);
  EXPECT_GE(triangulatedInliers, 0.8 * inliers);
  std::sort(relErr.begin(), relErr.end());
  ASSERT_FALSE(relErr.empty());
  // Depth noise grows with depth^2 / baseline: a few percent at the far end of these scenes.
  EXPECT_LT(relErr[relErr.size() / 2], 0.05) << "median relative point error";
  EXPECT_LT(relErr[relErr.size() * 9 / 10], 0.12) << "90th percentile relative point error";
}

bool sameResult(const TwoViewResult& a, const TwoViewResult& b) {
  return a.success == b.success && a.failure == b.failure && a.model == b.model && a.scoreH == b.scoreH &&
         a.scoreF == b.scoreF && a.inliersH == b.inliersH && a.inliersF == b.inliersF &&
         a.T_cur_ref.R == b.T_cur_ref.R && a.T_cur_ref.t == b.T_cur_ref.t && a.points == b.points &&
         a.triangulated == b.triangulated && a.inliers == b.inliers && a.hypothesisGood == b.hypothesisGood &&
         a.message == b.message;
}

std::vector<Eigen::Vector3d> exactPlanePoints(int count) {
  std::vector<Eigen::Vector3d> X;
  TestRng rng(7);
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, 0.3, -1.0).normalized();
  const double d = n.dot(Eigen::Vector3d(0, 0, 5));
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d ray(rng.uniform(-0.5, 0.5), rng.uniform(-0.4, 0.4), 1.0);
    X.push_back(ray * (d / n.dot(ray)));
  }
  return X;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

TEST(SplitMix64, MatchesReferenceSequenceAndIsUnbiasedInRange) {
  SplitMix64 a(0);
  EXPECT_EQ(a.next(), 0xE220A8397B1DCDAFull);  // reference splitmix64, seed 0
  SplitMix64 b(42), c(42);
  for (int i = 0; i < 100; ++i) {
    const auto v = b.uniform(7);
    EXPECT_LT(v, 7u);
    EXPECT_EQ(v, c.uniform(7));
  }
}

TEST(Triangulation, LinearIsExactOnExactData) {
  const PinholeCamera cam = testCamera();
  const SE3 T = sidewaysMotion(0.5);
  const Matrix34d P1 = projectionMatrix(cam.K(), SE3::identity()), P2 = projectionMatrix(cam.K(), T);
  for (const Eigen::Vector3d& X : {Eigen::Vector3d(0.3, -0.2, 4.0), Eigen::Vector3d(-1.5, 1.0, 9.0),
                                  Eigen::Vector3d(2.0, 0.5, 3.0)}) {
    const Eigen::Vector3d Xt = triangulateLinear(P1, P2, cam.project(X), cam.project(T * X));
    EXPECT_LT((Xt - X).norm(), 1e-9);
    const PointCheck c = checkTriangulatedPoint(Xt, T, cam, cam.project(X), cam.project(T * X));
    EXPECT_TRUE(c.good()) << pointRejectionName(c.rejection);
    EXPECT_LT(c.errSqRef, 1e-12);
    EXPECT_LT(c.errSqCur, 1e-12);
    EXPECT_NEAR(c.cosParallax, parallaxCosine(X, T), 1e-12);
  }
}

TEST(Triangulation, CheckRejectsBadPoints) {
  const PinholeCamera cam = testCamera();
  const SE3 T = sidewaysMotion(0.5);
  const Eigen::Vector3d X(0.3, -0.2, 4.0);
  const Eigen::Vector2d u1 = cam.project(X), u2 = cam.project(T * X);

  EXPECT_EQ(checkTriangulatedPoint(Eigen::Vector3d::Constant(NAN), T, cam, u1, u2).rejection,
            PointRejection::NonFinite);
  // Behind the reference camera (its projection is the same pixel).
  EXPECT_EQ(checkTriangulatedPoint(-X, T, cam, cam.project(-X), cam.project(T * -X)).rejection,
            PointRejection::BehindReference);
  // 3 px off in the current view: above 4 * sigma2 = 4 px^2, but accepted with a larger sigma2.
  const Eigen::Vector2d off = u2 + Eigen::Vector2d(3, 0);
  EXPECT_EQ(checkTriangulatedPoint(X, T, cam, u1, off).rejection, PointRejection::ReprojectionCurrent);
  PointCheckParams loose;
  loose.sigma2Cur = 4.0;
  EXPECT_TRUE(checkTriangulatedPoint(X, T, cam, u1, off, loose).accepted());
  EXPECT_EQ(checkTriangulatedPoint(X, T, cam, u1 + Eigen::Vector2d(0, 2.5), u2).rejection,
            PointRejection::ReprojectionReference);
  // A very distant point has no parallax: accepted (ORB-SLAM2's rule) but not good.
  const Eigen::Vector3d far = X * 1e5;
  const PointCheck c = checkTriangulatedPoint(far, T, cam, cam.project(far), cam.project(T * far));
  EXPECT_TRUE(c.accepted());
  EXPECT_TRUE(c.lowParallax);
  EXPECT_FALSE(c.good());
}

TEST(TwoViewEstimation, HomographyIsExactOnExactData) {
  const PinholeCamera cam = testCamera();
  const SE3 T = sidewaysMotion(0.6);
  std::vector<Eigen::Vector2d> ref, cur;
  for (const auto& X : exactPlanePoints(30)) {
    ref.push_back(cam.project(X));
    cur.push_back(cam.project(T * X));
  }
  const Eigen::Matrix3d H = computeHomography(ref, cur);
  EXPECT_NEAR(H.norm(), 1.0, 1e-12);
  double maxErr = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    maxErr = std::max(maxErr, ((H * ref[i].homogeneous()).hnormalized() - cur[i]).norm());
    maxErr = std::max(maxErr, ((H.inverse() * cur[i].homogeneous()).hnormalized() - ref[i]).norm());
  }
  EXPECT_LT(maxErr, 1e-8);
  const ModelScore s = scoreHomography(H, ref, cur, 1.0);
  EXPECT_EQ(s.inliers, 30);
  EXPECT_NEAR(s.score, 30 * 2 * 5.991, 1e-6);
}

TEST(TwoViewEstimation, FundamentalIsExactOnExactDataAndRankTwo) {
  const PinholeCamera cam = testCamera();
  const SE3 T = sidewaysMotion(0.6);
  TestRng rng(3);
  std::vector<Eigen::Vector2d> ref, cur;
  for (int i = 0; i < 40; ++i) {
    const Eigen::Vector3d X(rng.uniform(-2, 2), rng.uniform(-1.5, 1.5), rng.uniform(3, 9));
    ref.push_back(cam.project(X));
    cur.push_back(cam.project(T * X));
  }
  const Eigen::Matrix3d F = computeFundamental(ref, cur);
  EXPECT_NEAR(F.norm(), 1.0, 1e-12);
  EXPECT_LT(std::abs(F.determinant()), 1e-12);
  double maxDist = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    const Eigen::Vector3d l = F * ref[i].homogeneous();
    maxDist = std::max(maxDist, std::abs(l.dot(cur[i].homogeneous())) / l.head<2>().norm());
  }
  EXPECT_LT(maxDist, 1e-8);
  // Equal to the true F up to scale and sign.
  Eigen::Matrix3d Ft = trueFundamental(cam, T).normalized();
  if (Ft.cwiseProduct(F).sum() < 0) Ft = -Ft;
  EXPECT_LT((F - Ft).norm(), 1e-8);
  EXPECT_EQ(scoreFundamental(F, ref, cur, 1.0).inliers, 40);
}

TEST(TwoViewEstimation, EssentialDecompositionContainsTruth) {
  const SE3 T = sidewaysMotion(0.6);
  const auto hyps = decomposeEssential(skew(T.t) * T.R);
  ASSERT_EQ(hyps.size(), 4u);
  int found = 0;
  for (const auto& h : hyps) {
    EXPECT_NEAR(h.R.determinant(), 1.0, 1e-12);
    if (rotationAngle(h.R * T.R.transpose()) < 1e-9 && angleBetweenDeg(h.t, T.t) < 1e-6) ++found;
  }
  EXPECT_EQ(found, 1);
}

TEST(TwoViewEstimation, HomographyDecompositionContainsTruth) {
  const PinholeCamera cam = testCamera();
  const SE3 T = sidewaysMotion(0.6);
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, 0.3, -1.0).normalized();
  const double d = n.dot(Eigen::Vector3d(0, 0, 5));
  // X_cur = R X + t and n^T X = d  =>  X_cur = (R + t n^T / d) X.
  const Eigen::Matrix3d H = cam.K() * (T.R + T.t * n.transpose() / d) * cam.K().inverse();
  const auto hyps = decomposeHomography(H, cam.K());
  ASSERT_EQ(hyps.size(), 8u);
  int found = 0;
  for (const auto& h : hyps) {
    EXPECT_NEAR(h.R.determinant(), 1.0, 1e-9);
    const Eigen::Vector3d nTrue = n.z() < 0 ? Eigen::Vector3d(-n) : n;
    if (rotationAngle(h.R * T.R.transpose()) < 1e-7 && angleBetweenDeg(h.t, T.t) < 1e-5 &&
        angleBetweenDeg(h.n, nTrue) < 1e-5)
      ++found;
  }
  EXPECT_EQ(found, 1);
  // A pure rotation has three equal singular values: no decomposition.
  EXPECT_TRUE(decomposeHomography(cam.K() * T.R * cam.K().inverse(), cam.K()).empty());
}

TEST(TwoViewInit, GeneralSceneSelectsFundamentalAndRecoversMotion) {
  const Scene s = makeScene(SceneKind::General, sidewaysMotion(0.5), 300, 50, 0.8, 11);
  const TwoViewResult r = initializeTwoView(s.ref, s.cur, s.matches, testCamera());
  EXPECT_EQ(r.model, TwoViewModel::Fundamental) << r.message;
  EXPECT_LT(r.ratioH, 0.40);
  expectMatchesTruth(r, s);
  EXPECT_GT(r.inliersF, r.inliersH);
}

TEST(TwoViewInit, PlanarSceneSelectsHomographyAndRecoversMotion) {
  const Scene s = makeScene(SceneKind::Planar, motionTo({0.8, 0, 0}), 300, 50, 0.5, 12);
  const TwoViewResult r = initializeTwoView(s.ref, s.cur, s.matches, testCamera());
  EXPECT_EQ(r.model, TwoViewModel::Homography) << r.message;
  EXPECT_GT(r.ratioH, 0.40);
  EXPECT_EQ(r.hypothesisGood.size(), 8u);
  expectMatchesTruth(r, s);
  // The plane is recovered: points on n^T X = d up to scale.
  const double d = kPlaneDistance / s.T_cur_ref.t.norm();
  for (size_t i = 0; i < s.matches.size(); ++i)
    if (r.triangulated[i]) {
      EXPECT_NEAR(kPlaneNormal.dot(r.points[i]) / d, 1.0, 0.05) << i;
    }
}

TEST(TwoViewInit, PlanarTwinSolutionsAreReportedAmbiguous) {
  // Moving towards a plane that faces the camera at an angle: the two physically valid
  // homography decompositions both put every point in front of both cameras.
  const Scene s = makeScene(SceneKind::Planar, motionTo({0.5, 0.2, 0.5}), 300, 50, 0.5, 14);
  const TwoViewResult r = initializeTwoView(s.ref, s.cur, s.matches, testCamera());
  EXPECT_EQ(r.model, TwoViewModel::Homography);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failure, TwoViewFailure::Ambiguous) << r.message;
  EXPECT_GE(r.secondBestGood, 0.75 * r.bestGood);
  EXPECT_EQ(r.numTriangulated, 0);
}

TEST(TwoViewInit, CvPointOverloadGivesSameResult) {
  const Scene s = makeScene(SceneKind::General, sidewaysMotion(0.5), 200, 30, 0.8, 13);
  std::vector<cv::Point2f> ref, cur;
  std::vector<Eigen::Vector2d> refF, curF;  // the same float-rounded positions
  for (const auto& p : s.ref) {
    ref.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
    refF.emplace_back(ref.back().x, ref.back().y);
  }
  for (const auto& p : s.cur) {
    cur.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
    curF.emplace_back(cur.back().x, cur.back().y);
  }
  const TwoViewResult a = initializeTwoView(ref, cur, s.matches, testCamera());
  const TwoViewResult b = initializeTwoView(refF, curF, s.matches, testCamera());
  EXPECT_TRUE(a.success) << a.message;
  EXPECT_TRUE(sameResult(a, b));
}

TEST(TwoViewInit, PureRotationFailsWithLowParallax) {
  const SE3 T(expSO3(Eigen::Vector3d(0.01, -0.04, 0.02)), Eigen::Vector3d::Zero());
  for (SceneKind kind : {SceneKind::General, SceneKind::Planar}) {
    const Scene s = makeScene(kind, T, 300, 40, 0.7, 21);
    const TwoViewResult r = initializeTwoView(s.ref, s.cur, s.matches, testCamera());
    EXPECT_FALSE(r.success);
    EXPECT_EQ(r.failure, TwoViewFailure::LowParallax) << r.message;
    EXPECT_EQ(r.numTriangulated, 0);
    EXPECT_EQ(std::count(r.triangulated.begin(), r.triangulated.end(), true), 0);
  }
}

TEST(TwoViewInit, TooFewMatchesFails) {
  const Scene s = makeScene(SceneKind::General, sidewaysMotion(0.5), 40, 5, 0.7, 22);
  const TwoViewResult r = initializeTwoView(s.ref, s.cur, s.matches, testCamera());
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failure, TwoViewFailure::TooFewMatches);
  EXPECT_NE(r.message.find("45 matches"), std::string::npos) << r.message;
  EXPECT_EQ(r.triangulated.size(), s.matches.size());
}

TEST(TwoViewInit, TinyBaselineFailsWithLowParallax) {
  // 2 cm at 3-9 m: well under one degree of parallax.
  const Scene s = makeScene(SceneKind::General, sidewaysMotion(0.02), 300, 40, 0.5, 23);
  const TwoViewResult r = initializeTwoView(s.ref, s.cur, s.matches, testCamera());
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failure, TwoViewFailure::LowParallax) << r.message;
}

TEST(TwoViewInit, OutOfRangeMatchThrows) {
  const Scene s = makeScene(SceneKind::General, sidewaysMotion(0.5), 100, 0, 0.5, 24);
  auto matches = s.matches;
  matches[3].second = static_cast<int>(s.cur.size());
  EXPECT_THROW(initializeTwoView(s.ref, s.cur, matches, testCamera()), Error);
}

TEST(TwoViewInit, SameSeedSameResultAndThreadingIndependent) {
  for (SceneKind kind : {SceneKind::General, SceneKind::Planar}) {
    const SE3 T = kind == SceneKind::General ? sidewaysMotion(0.6) : motionTo({0.7, 0.05, 0});
    const Scene s = makeScene(kind, T, 250, 40, 0.6, 31);
    TwoViewParams p;
    p.seed = 1234;
    const TwoViewResult a = initializeTwoView(s.ref, s.cur, s.matches, testCamera(), p);
    const TwoViewResult b = initializeTwoView(s.ref, s.cur, s.matches, testCamera(), p);
    EXPECT_TRUE(a.success) << a.message;
    EXPECT_TRUE(sameResult(a, b));
    p.parallel = false;
    const TwoViewResult c = initializeTwoView(s.ref, s.cur, s.matches, testCamera(), p);
    EXPECT_TRUE(sameResult(a, c));
    // Another seed draws other sample sets (different scores) and still initializes.
    p.seed = 99;
    const TwoViewResult d = initializeTwoView(s.ref, s.cur, s.matches, testCamera(), p);
    EXPECT_TRUE(d.success) << d.message;
    EXPECT_EQ(d.model, a.model);
  }
}

TEST(TwoViewInit, SucceedsOverManySeeds) {
  // Robustness: the same general scene initializes, with an accurate pose, for every seed.
  const Scene s = makeScene(SceneKind::General, sidewaysMotion(0.5), 300, 60, 1.0, 41);
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    TwoViewParams p;
    p.seed = seed;
    const TwoViewResult r = initializeTwoView(s.ref, s.cur, s.matches, testCamera(), p);
    ASSERT_TRUE(r.success) << "seed " << seed << ": " << r.message;
    EXPECT_EQ(r.model, TwoViewModel::Fundamental);
    EXPECT_LT(rotationAngle(r.T_cur_ref.R * s.T_cur_ref.R.transpose()) / kDeg, 0.5) << seed;
    EXPECT_LT(angleBetweenDeg(r.T_cur_ref.t, s.T_cur_ref.t), 2.0) << seed;
  }
}

// --- PnP (relocalization) ---------------------------------------------------------------------

namespace {

struct PnPScene {
  std::vector<Eigen::Vector3d> points_w;
  std::vector<Eigen::Vector2d> pixels;
  std::vector<bool> isOutlier;
  SE3 T_cw;
};

PnPScene makePnPScene(int numInliers, int numOutliers, double noise, std::uint64_t seed) {
  const PinholeCamera cam = testCamera();
  TestRng rng(seed);
  PnPScene s;
  s.T_cw = SE3(expSO3(Eigen::Vector3d(0.2, -0.5, 0.1)), Eigen::Vector3d(0.3, -0.2, 1.5));
  const SE3 T_wc = s.T_cw.inverse();
  for (int i = 0; i < numInliers + numOutliers; ++i) {
    const Eigen::Vector2d uv(rng.uniform(10, 630), rng.uniform(10, 470));
    const Eigen::Vector3d X = T_wc * cam.unproject(uv, rng.uniform(2.0, 8.0));
    const bool outlier = i >= numInliers;
    Eigen::Vector2d obs = uv + Eigen::Vector2d(rng.gaussian(noise), rng.gaussian(noise));
    if (outlier) obs = Eigen::Vector2d(rng.uniform(0, 640), rng.uniform(0, 480));
    if (outlier && (obs - uv).norm() < 20) obs = uv + Eigen::Vector2d(40, -30);
    s.points_w.push_back(X);
    s.pixels.push_back(obs);
    s.isOutlier.push_back(outlier);
  }
  return s;
}

}  // namespace

TEST(PnP, RecoversPoseWithOutliersAndFlagsThem) {
  const PnPScene s = makePnPScene(150, 50, 0.7, 51);
  const PnPResult r = estimatePosePnP(s.points_w, s.pixels, testCamera());
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_LT(rotationAngle(r.T_cw.R * s.T_cw.R.transpose()) / kDeg, 0.3);
  EXPECT_LT((r.T_cw.inverse().t - s.T_cw.inverse().t).norm(), 0.02);
  int falseInliers = 0, missed = 0;
  for (size_t i = 0; i < s.isOutlier.size(); ++i) {
    if (s.isOutlier[i] && r.inliers[i]) ++falseInliers;
    if (!s.isOutlier[i] && !r.inliers[i]) ++missed;
  }
  EXPECT_EQ(falseInliers, 0);
  EXPECT_LT(missed, 15);
  EXPECT_EQ(r.numInliers, static_cast<int>(std::count(r.inliers.begin(), r.inliers.end(), true)));
  EXPECT_LT(r.rmsErrorPx, 1.5);
}

TEST(PnP, SameSeedSameResultAndOtherSeedsAgree) {
  const PnPScene s = makePnPScene(100, 40, 0.7, 52);
  PnPParams p;
  p.seed = 5;
  const PnPResult a = estimatePosePnP(s.points_w, s.pixels, testCamera(), p);
  const PnPResult b = estimatePosePnP(s.points_w, s.pixels, testCamera(), p);
  ASSERT_TRUE(a.success) << a.message;
  EXPECT_EQ(a.T_cw.R, b.T_cw.R);
  EXPECT_EQ(a.T_cw.t, b.T_cw.t);
  EXPECT_EQ(a.inliers, b.inliers);
  for (std::uint64_t seed : {0, 1, 2, 3}) {
    p.seed = seed;
    const PnPResult c = estimatePosePnP(s.points_w, s.pixels, testCamera(), p);
    ASSERT_TRUE(c.success) << c.message;
    EXPECT_LT(rotationAngle(c.T_cw.R * a.T_cw.R.transpose()) / kDeg, 0.1);
  }
}

TEST(PnP, FailsOnTooFewOrGarbageCorrespondences) {
  const PnPScene few = makePnPScene(5, 0, 0.5, 53);
  const PnPResult r1 = estimatePosePnP(few.points_w, few.pixels, testCamera());
  EXPECT_FALSE(r1.success);
  EXPECT_NE(r1.message.find("too few"), std::string::npos) << r1.message;

  const PnPScene garbage = makePnPScene(0, 100, 0.5, 54);
  const PnPResult r2 = estimatePosePnP(garbage.points_w, garbage.pixels, testCamera());
  EXPECT_FALSE(r2.success) << r2.message;

  std::vector<Eigen::Vector2d> shorter(few.pixels.begin(), few.pixels.end() - 1);
  EXPECT_THROW(estimatePosePnP(few.points_w, shorter, testCamera()), Error);
}
