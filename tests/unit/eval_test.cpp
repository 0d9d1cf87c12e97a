// Evaluation module: Umeyama alignment, association, ATE, RPE, KITTI metric, reports.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <set>
#include <tuple>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "eval/association.hpp"
#include "eval/ate.hpp"
#include "eval/kitti_metric.hpp"
#include "eval/place_recognition.hpp"
#include "eval/report.hpp"
#include "eval/rpe.hpp"
#include "eval/scale_drift.hpp"
#include "geometry/se3.hpp"
#include "geometry/umeyama.hpp"
#include "util/error.hpp"

using namespace interpslam;

namespace {

Eigen::Matrix3d rotZ(double a) { return expSO3({0, 0, a}); }

std::vector<Eigen::Vector3d> randomPoints(std::mt19937& rng, int n, double spread = 3.0) {
  std::normal_distribution<double> N(0.0, spread);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(N(rng), N(rng), N(rng));
  return pts;
}

// A wandering trajectory (random walk with smooth rotations), timestamps 0.1 s apart.
Trajectory randomTrajectory(std::mt19937& rng, int n) {
  std::normal_distribution<double> N(0.0, 1.0);
  Trajectory traj;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  for (int i = 0; i < n; ++i) {
    traj.push_back({0.1 * i, SE3(R, p)});
    p += Eigen::Vector3d(0.3 + 0.1 * N(rng), 0.2 * N(rng), 0.05 * N(rng));
    R = R * expSO3({0.02 * N(rng), 0.02 * N(rng), 0.05 * N(rng)});
  }
  return traj;
}

Similarity knownSim3() {
  Similarity S;
  S.scale = 2.5;
  S.R = expSO3(Eigen::Vector3d(0.3, -1.1, 0.7));
  S.t = Eigen::Vector3d(4.0, -2.0, 1.5);
  return S;
}

// Independent reference: Horn's closed form with unit quaternions (1987). R from the eigenvector of
// the largest eigenvalue of the symmetric 4x4 matrix N; the scale as Umeyama defines it
// (sum dst_c . R src_c / sum |src_c|^2), which is Horn's asymmetric scale.
Similarity hornReference(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                         bool withScale) {
  const double n = static_cast<double>(src.size());
  Eigen::Vector3d ms = Eigen::Vector3d::Zero(), md = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < src.size(); ++i) {
    ms += src[i] / n;
    md += dst[i] / n;
  }
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < src.size(); ++i) M += (src[i] - ms) * (dst[i] - md).transpose();
  const double Sxx = M(0, 0), Sxy = M(0, 1), Sxz = M(0, 2), Syx = M(1, 0), Syy = M(1, 1), Syz = M(1, 2),
               Szx = M(2, 0), Szy = M(2, 1), Szz = M(2, 2);
  Eigen::Matrix4d N;
  N << Sxx + Syy + Szz, Syz - Szy, Szx - Sxz, Sxy - Syx,  //
      Syz - Szy, Sxx - Syy - Szz, Sxy + Syx, Szx + Sxz,   //
      Szx - Sxz, Sxy + Syx, -Sxx + Syy - Szz, Syz + Szy,  //
      Sxy - Syx, Szx + Sxz, Syz + Szy, -Sxx - Syy + Szz;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(N);
  Eigen::Vector4d q = es.eigenvectors().col(3);  // eigenvalues ascending
  Similarity S;
  S.R = Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized().toRotationMatrix();
  if (withScale) {
    double num = 0.0, den = 0.0;
    for (std::size_t i = 0; i < src.size(); ++i) {
      num += (dst[i] - md).dot(S.R * (src[i] - ms));
      den += (src[i] - ms).squaredNorm();
    }
    S.scale = num / den;
  }
  S.t = md - S.scale * S.R * ms;
  return S;
}

}  // namespace

// ---------------------------------------------------------------- Umeyama

TEST(Umeyama, RecoversKnownSim3) {
  std::mt19937 rng(1);
  auto src = randomPoints(rng, 50);
  Similarity T = knownSim3();
  std::vector<Eigen::Vector3d> dst;
  for (const auto& p : src) dst.push_back(T * p);
  Similarity S = alignUmeyama(src, dst, true);
  EXPECT_NEAR(S.scale, T.scale, 1e-12);
  EXPECT_LT((S.R - T.R).norm(), 1e-12);
  EXPECT_LT((S.t - T.t).norm(), 1e-11);
}

TEST(Umeyama, RigidModeKeepsUnitScale) {
  std::mt19937 rng(2);
  auto src = randomPoints(rng, 20);
  Similarity T = knownSim3();
  T.scale = 1.0;
  std::vector<Eigen::Vector3d> dst;
  for (const auto& p : src) dst.push_back(T * p);
  Similarity S = alignUmeyama(src, dst, false);
  EXPECT_EQ(S.scale, 1.0);
  EXPECT_LT((S.R - T.R).norm(), 1e-12);
  EXPECT_LT((S.t - T.t).norm(), 1e-12);
}

TEST(Umeyama, ReflectionIsNotReturned) {
  // dst is a mirror image of src: the best proper rotation, never a reflection.
  std::mt19937 rng(3);
  auto src = randomPoints(rng, 30);
  std::vector<Eigen::Vector3d> dst;
  for (const auto& p : src) dst.emplace_back(p.x(), p.y(), -p.z());
  Similarity S = alignUmeyama(src, dst, true);
  EXPECT_NEAR(S.R.determinant(), 1.0, 1e-12);
  EXPECT_GT(S.scale, 0.0);
}

TEST(Umeyama, SinglePointIsPureTranslation) {
  Similarity S = alignUmeyama({{1, 2, 3}}, {{4, 6, 8}}, true);
  EXPECT_EQ(S.scale, 1.0);
  EXPECT_LT((S.R - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_LT((S.t - Eigen::Vector3d(3, 4, 5)).norm(), 1e-15);
}

TEST(Umeyama, CoincidentPointsArePureTranslation) {
  std::vector<Eigen::Vector3d> src(5, Eigen::Vector3d(1, 1, 1));
  std::vector<Eigen::Vector3d> dst = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 0, 2}, {-2, 0, 0}};
  Similarity S = alignUmeyama(src, dst, true);
  EXPECT_EQ(S.scale, 1.0);
  EXPECT_LT((S * src[0] - Eigen::Vector3d(0, 0.4, 0.4)).norm(), 1e-12);  // onto the mean of dst
}

TEST(Umeyama, CollinearAndTwoPointInputStillFitExactly) {
  Similarity T = knownSim3();
  for (int n : {2, 3, 10}) {
    std::vector<Eigen::Vector3d> src, dst;
    for (int i = 0; i < n; ++i) {
      src.push_back(Eigen::Vector3d(1, 2, -1) * (0.5 * i) + Eigen::Vector3d(0.1, 0.2, 0.3));
      dst.push_back(T * src.back());
    }
    Similarity S = alignUmeyama(src, dst, true);
    EXPECT_NEAR(S.R.determinant(), 1.0, 1e-12) << n;
    EXPECT_NEAR(S.scale, T.scale, 1e-12) << n;
    for (int i = 0; i < n; ++i) EXPECT_LT((S * src[i] - dst[i]).norm(), 1e-11) << n;
  }
}

TEST(Umeyama, BadInputThrows) {
  EXPECT_THROW(alignUmeyama({}, {}, true), Error);
  EXPECT_THROW(alignUmeyama({{0, 0, 0}}, {{0, 0, 0}, {1, 1, 1}}, false), Error);
}

// ---------------------------------------------------------------- association

namespace {

// associate.py written out literally: all candidates, sort by (diff, a, b), greedy, sort result.
std::vector<std::pair<std::size_t, std::size_t>> associateReference(const std::vector<double>& a,
                                                                    const std::vector<double>& b, double maxDiff) {
  std::vector<std::tuple<double, double, double, std::size_t, std::size_t>> cand;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j)
      if (std::abs(a[i] - b[j]) < maxDiff) cand.emplace_back(std::abs(a[i] - b[j]), a[i], b[j], i, j);
  std::sort(cand.begin(), cand.end());
  std::set<std::size_t> ua, ub;
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (auto& [d, va, vb, i, j] : cand) {
    if (ua.count(i) || ub.count(j)) continue;
    ua.insert(i);
    ub.insert(j);
    out.emplace_back(i, j);
  }
  std::sort(out.begin(), out.end(), [&](auto x, auto y) { return a[x.first] < a[y.first]; });
  return out;
}

std::vector<std::pair<std::size_t, std::size_t>> pairsOf(const std::vector<Association>& m) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (const auto& x : m) out.emplace_back(x.first, x.second);
  return out;
}

using Pairs = std::vector<std::pair<std::size_t, std::size_t>>;

}  // namespace

TEST(Association, OffsetsWithinMaxDiffAreMatched) {
  std::vector<double> a = {0.0, 1.0, 2.0, 3.0};
  std::vector<double> b = {0.005, 1.01, 2.5, 3.019};
  EXPECT_EQ(pairsOf(matchTimestamps(a, b, 0.02)), (Pairs{{0, 0}, {1, 1}, {3, 3}}));
}

TEST(Association, ContestedPoseGoesToTheClosestAndGreedyIsNotOptimal) {
  // b0 is wanted by a0 (0.010) and a1 (0.005): a1 gets it; then a0-b0 and a1-b1 are both gone, so
  // only one pair results although a perfect matching (a0-b0, a1-b1) exists: associate.py is greedy.
  std::vector<double> a = {1.000, 1.015};
  std::vector<double> b = {1.010, 1.025};
  EXPECT_EQ(pairsOf(matchTimestamps(a, b, 0.02)), (Pairs{{1, 0}}));
  EXPECT_EQ(pairsOf(matchTimestamps(a, b, 0.02)), associateReference(a, b, 0.02));
}

TEST(Association, ResultIsSortedByFirstTimestampEvenWhenPairsCross) {
  std::vector<double> a = {0.0, 0.011};
  std::vector<double> b = {0.010, 0.015};
  EXPECT_EQ(pairsOf(matchTimestamps(a, b, 0.02)), (Pairs{{0, 1}, {1, 0}}));
}

TEST(Association, MaxDiffIsAStrictBound) {
  // 0.25 and 1.25 are exact in binary: the difference is exactly maxDiff, which is not < maxDiff.
  EXPECT_TRUE(matchTimestamps({1.0}, {1.25}, 0.25).empty());
  EXPECT_EQ(matchTimestamps({1.0}, {1.2499}, 0.25).size(), 1u);
  EXPECT_EQ(matchTimestamps({1.25}, {1.0}, 0.25).size(), 0u);
}

TEST(Association, OffsetShiftsTheSecondSequence) {
  EXPECT_EQ(pairsOf(matchTimestamps({10.0, 11.0}, {0.0, 1.0}, 0.02, 10.0)), (Pairs{{0, 0}, {1, 1}}));
}

TEST(Association, MatchesLiteralAssociatePyOnRandomStreams) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.02, 0.02);
  std::bernoulli_distribution drop(0.2);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> a, b;
    for (int i = 0; i < 300; ++i) {
      if (!drop(rng)) a.push_back(i * 0.033 + jitter(rng) * 0.1);
      if (!drop(rng)) b.push_back(i * 0.03 + 0.01 + jitter(rng));
    }
    std::sort(a.begin(), a.end());
    std::shuffle(b.begin(), b.end(), rng);  // order of the second list does not matter
    EXPECT_EQ(pairsOf(matchTimestamps(a, b, 0.02)), associateReference(a, b, 0.02)) << trial;
  }
}

TEST(Association, BadMaxDiffThrows) {
  EXPECT_THROW(matchTimestamps({0.0}, {0.0}, 0.0), Error);
  EXPECT_THROW(matchTimestamps({0.0}, {0.0}, -1.0), Error);
  EXPECT_THROW(matchTimestamps({0.0}, {0.0}, std::nan("")), Error);
}

// ---------------------------------------------------------------- ATE

TEST(Ate, KnownSim3IsRecoveredExactly) {
  std::mt19937 rng(11);
  Trajectory gt = randomTrajectory(rng, 200);
  Similarity T = knownSim3();
  Trajectory est = applySimilarity(T, gt);  // est = T * gt, so aligning est to gt needs T^-1
  AteResult r = computeAte(gt, est, AlignMode::Sim3);
  EXPECT_EQ(r.stats.count, 200u);
  EXPECT_LT(r.stats.rmse, 1e-9);
  EXPECT_NEAR(r.scale * T.scale, 1.0, 1e-12);
  // the aligned estimate coincides with the ground truth, orientations included
  for (std::size_t i = 0; i < gt.size(); ++i) {
    EXPECT_LT((r.alignedEstimate[i].T_wc.t - gt[i].T_wc.t).norm(), 1e-9);
    EXPECT_LT((r.alignedEstimate[i].T_wc.R - gt[i].T_wc.R).norm(), 1e-9);
  }
  // SE3 alignment cannot undo the scale
  AteResult se3 = computeAte(gt, est, AlignMode::Se3);
  EXPECT_EQ(se3.scale, 1.0);
  EXPECT_GT(se3.stats.rmse, 0.1);
}

TEST(Ate, KnownRigidTransformIsRecoveredBySe3) {
  std::mt19937 rng(12);
  Trajectory gt = randomTrajectory(rng, 100);
  Similarity T = knownSim3();
  T.scale = 1.0;
  AteResult r = computeAte(gt, applySimilarity(T, gt), AlignMode::Se3);
  EXPECT_LT(r.stats.rmse, 1e-9);
  EXPECT_EQ(r.scale, 1.0);
}

TEST(Ate, RotationErrorSeesAWrongOrientationThatPositionsDoNot) {
  // a camera turning on the spot: the estimate has every position right, and its orientation is
  // 10 degrees off about the camera's y axis from frame 50 on (a map re-initialized turned)
  std::mt19937 rng(14);
  Trajectory gt = randomTrajectory(rng, 100);
  Trajectory est = gt;
  const Eigen::Matrix3d off = expSO3(Eigen::Vector3d(0, 10.0 * std::numbers::pi / 180.0, 0));
  for (std::size_t i = 50; i < est.size(); ++i) est[i].T_wc.R = est[i].T_wc.R * off;
  AteResult r = computeAte(gt, est, AlignMode::Se3);
  EXPECT_LT(r.stats.rmse, 1e-9);
  ASSERT_EQ(r.rotationErrorsDeg.size(), 100u);
  EXPECT_LT(r.rotationErrorsDeg[10], 1e-4);
  EXPECT_NEAR(r.rotationErrorsDeg[70], 10.0, 1e-4);
  EXPECT_NEAR(r.rotationDeg.rmse, std::sqrt(50 * 100.0 / 100), 1e-4);
  // the alignment's rotation is undone: a rotated copy of the whole trajectory has no error
  Similarity T = knownSim3();
  T.scale = 1.0;
  AteResult same = computeAte(gt, applySimilarity(T, gt), AlignMode::Se3);
  EXPECT_LT(same.rotationDeg.max, 1e-4);
}

TEST(Ate, MatchesIndependentHornImplementationOnNoisyTrajectory) {
  std::mt19937 rng(13);
  Trajectory gt = randomTrajectory(rng, 300);
  Similarity T = knownSim3();
  Trajectory est = applySimilarity(T, gt);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (auto& p : est) p.T_wc.t += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  for (bool withScale : {false, true}) {
    AteResult r = computeAte(gt, est, withScale ? AlignMode::Sim3 : AlignMode::Se3);
    std::vector<Eigen::Vector3d> src, dst;
    for (std::size_t i = 0; i < gt.size(); ++i) {
      src.push_back(est[i].T_wc.t);
      dst.push_back(gt[i].T_wc.t);
    }
    Similarity H = hornReference(src, dst, withScale);
    double sumSq = 0.0;
    std::vector<double> e;
    for (std::size_t i = 0; i < src.size(); ++i) {
      e.push_back((dst[i] - H * src[i]).norm());
      sumSq += e.back() * e.back();
    }
    const double rmse = std::sqrt(sumSq / static_cast<double>(src.size()));
    EXPECT_GT(rmse, 0.01);  // the noise is really there
    EXPECT_NEAR(r.stats.rmse, rmse, 1e-6) << withScale;
    EXPECT_NEAR(r.scale, H.scale, 1e-9) << withScale;
    EXPECT_LT((r.alignment.R - H.R).norm(), 1e-9) << withScale;
    for (std::size_t i = 0; i < e.size(); ++i) ASSERT_NEAR(r.errors[i], e[i], 1e-6);
  }
}

TEST(Ate, StatisticsAreNumpyStyle) {
  // No alignment: errors are exactly 1, 2, 3, 4.
  Trajectory gt, est;
  for (int i = 0; i < 4; ++i) {
    gt.push_back({double(i), SE3()});
    est.push_back({double(i), SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, i + 1.0, 0))});
  }
  AteResult r = computeAte(gt, est, AlignMode::None);
  EXPECT_DOUBLE_EQ(r.stats.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(r.stats.mean, 2.5);
  EXPECT_DOUBLE_EQ(r.stats.median, 2.5);
  EXPECT_DOUBLE_EQ(r.stats.std, std::sqrt(1.25));  // population std
  EXPECT_DOUBLE_EQ(r.stats.min, 1.0);
  EXPECT_DOUBLE_EQ(r.stats.max, 4.0);
  EXPECT_EQ(r.stats.count, 4u);
  EXPECT_EQ(r.scale, 1.0);
  ErrorStats odd = computeErrorStats({5.0, 1.0, 3.0});
  EXPECT_DOUBLE_EQ(odd.median, 3.0);
}

TEST(Ate, UsesOnlyAssociatedPairs) {
  Trajectory gt, est;
  for (int i = 0; i < 10; ++i) gt.push_back({0.1 * i, SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(i, 0, 0))});
  // estimate only on every second frame, 5 ms late, and one far-off stamp that matches nothing
  for (int i = 0; i < 10; i += 2)
    est.push_back({0.1 * i + 0.005, SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(i, 0, 0))});
  est.push_back({5.0, SE3()});
  AteResult r = computeAte(gt, est, AlignMode::Se3);
  EXPECT_EQ(r.stats.count, 5u);
  EXPECT_LT(r.stats.rmse, 1e-12);
  EXPECT_EQ(r.alignedEstimate.size(), est.size());
}

TEST(Ate, NoOverlapAndBadModeThrow) {
  Trajectory gt = {{0.0, SE3()}, {1.0, SE3()}};
  Trajectory est = {{5.0, SE3()}};
  EXPECT_THROW(computeAte(gt, est, AlignMode::Se3), Error);
  EXPECT_THROW(parseAlignMode("SE3x"), Error);
  EXPECT_EQ(parseAlignMode("sim3"), AlignMode::Sim3);
}

// ---------------------------------------------------------------- RPE

namespace {

std::vector<Association> identityMatches(std::size_t n) {
  std::vector<Association> m;
  for (std::size_t i = 0; i < n; ++i) m.push_back({i, i});
  return m;
}

}  // namespace

TEST(Rpe, ConstantTranslationalDrift) {
  // gt moves 1 m a frame along its (constant, tilted) heading, the estimate 1.1 m: every 1-frame
  // pair is off by 0.1 m, every 3-frame pair by 0.3 m.
  const Eigen::Matrix3d R = expSO3({0.2, -0.4, 0.7});
  Trajectory gt, est;
  for (int i = 0; i < 20; ++i) {
    gt.push_back({0.1 * i, SE3(R, R * Eigen::Vector3d(1.0 * i, 0, 0))});
    est.push_back({0.1 * i, SE3(R, R * Eigen::Vector3d(1.1 * i, 0, 0))});
  }
  RpeResult r1 = computeRpe(gt, est, identityMatches(20), {1.0, DeltaUnit::Frames});
  EXPECT_EQ(r1.translation.count, 19u);
  EXPECT_NEAR(r1.translation.rmse, 0.1, 1e-12);
  EXPECT_NEAR(r1.translation.std, 0.0, 1e-12);
  EXPECT_NEAR(r1.rotationRad.max, 0.0, 1e-12);
  RpeResult r3 = computeRpe(gt, est, identityMatches(20), {3.0, DeltaUnit::Frames});
  EXPECT_EQ(r3.translation.count, 17u);
  EXPECT_NEAR(r3.translation.mean, 0.3, 1e-12);
  EXPECT_NEAR(r3.translation.min, 0.3, 1e-12);
  EXPECT_NEAR(r3.translation.max, 0.3, 1e-12);
}

TEST(Rpe, DriftOnATurningPathIsTheChordDifference) {
  // Steps of 1 m (gt) and 1.1 m (estimate) while turning 0.05 rad a step: over 3 steps the
  // relative translations differ by 0.1 * |sum_k Rz(0.05 k) x|.
  Trajectory gt, est;
  Eigen::Vector3d pg = Eigen::Vector3d::Zero(), pe = Eigen::Vector3d::Zero();
  for (int i = 0; i < 12; ++i) {
    gt.push_back({0.1 * i, SE3(rotZ(0.05 * i), pg)});
    est.push_back({0.1 * i, SE3(rotZ(0.05 * i), pe)});
    pg += rotZ(0.05 * i) * Eigen::Vector3d(1.0, 0, 0);
    pe += rotZ(0.05 * i) * Eigen::Vector3d(1.1, 0, 0);
  }
  const double chord = (Eigen::Vector3d(1, 0, 0) + rotZ(0.05) * Eigen::Vector3d(1, 0, 0) +
                        rotZ(0.10) * Eigen::Vector3d(1, 0, 0)).norm();
  RpeResult r = computeRpe(gt, est, identityMatches(12), {3.0, DeltaUnit::Frames});
  EXPECT_NEAR(r.translation.min, 0.1 * chord, 1e-12);
  EXPECT_NEAR(r.translation.max, 0.1 * chord, 1e-12);
  EXPECT_LT(r.translation.max, 0.3);
}

TEST(Rpe, ConstantRotationalDrift) {
  Trajectory gt, est;
  for (int i = 0; i < 10; ++i) {
    gt.push_back({double(i), SE3(rotZ(0.10 * i), Eigen::Vector3d::Zero())});
    est.push_back({double(i), SE3(rotZ(0.11 * i), Eigen::Vector3d::Zero())});
  }
  RpeResult r = computeRpe(gt, est, identityMatches(10), {2.0, DeltaUnit::Frames});
  EXPECT_NEAR(r.rotationRad.rmse, 0.02, 1e-12);
  EXPECT_NEAR(r.rotationDeg.mean, 0.02 * 180.0 / std::numbers::pi, 1e-10);
  EXPECT_NEAR(r.translation.max, 0.0, 1e-12);
}

TEST(Rpe, HandComputedSinglePair) {
  // G_i = I, G_j = translate x by 1; E_i = I, E_j = rotate z by 90 deg and translate (1, 1, 0):
  // E = G_j^-1 E_j = (Rz(90), (0, 1, 0)): 1 m and pi/2 rad.
  Trajectory gt = {{0.0, SE3()}, {1.0, SE3(Eigen::Matrix3d::Identity(), {1, 0, 0})}};
  Trajectory est = {{0.0, SE3()}, {1.0, SE3(rotZ(std::numbers::pi / 2), {1, 1, 0})}};
  RpeResult r = computeRpe(gt, est, identityMatches(2));
  ASSERT_EQ(r.translation.count, 1u);
  EXPECT_NEAR(r.translation.rmse, 1.0, 1e-12);
  EXPECT_NEAR(r.rotationRad.rmse, std::numbers::pi / 2, 1e-12);
  EXPECT_NEAR(r.rotationDeg.rmse, 90.0, 1e-10);
}

TEST(Rpe, DeltaInSecondsPicksTheClosestPose) {
  Trajectory gt, est;
  for (int i = 0; i < 30; ++i) {
    gt.push_back({0.1 * i, SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(i * 1.0, 0, 0))});
    est.push_back({0.1 * i, SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(i * 1.2, 0, 0))});
  }
  RpeResult rs = computeRpe(gt, est, identityMatches(30), {0.51, DeltaUnit::Seconds});  // closest: 5 frames
  RpeResult rf = computeRpe(gt, est, identityMatches(30), {5.0, DeltaUnit::Frames});
  EXPECT_EQ(rs.translation.count, rf.translation.count);
  EXPECT_NEAR(rs.translation.rmse, 1.0, 1e-12);
  EXPECT_NEAR(rf.translation.rmse, 1.0, 1e-12);
}

TEST(Rpe, BadDeltaThrows) {
  Trajectory gt = {{0.0, SE3()}, {1.0, SE3()}};
  EXPECT_THROW(computeRpe(gt, gt, identityMatches(2), {2.0, DeltaUnit::Frames}), Error);  // no pair
  EXPECT_THROW(computeRpe(gt, gt, identityMatches(2), {1.5, DeltaUnit::Frames}), Error);
  EXPECT_THROW(computeRpe(gt, gt, identityMatches(2), {0.0, DeltaUnit::Seconds}), Error);
  EXPECT_THROW(parseDeltaUnit("meters"), Error);
}

// ---------------------------------------------------------------- KITTI metric

namespace {

Trajectory straightLine(int frames, double step) {
  Trajectory t;
  for (int i = 0; i < frames; ++i) t.push_back({0.1 * i, SE3(Eigen::Matrix3d::Identity(), {0, 0, step * i})});
  return t;
}

}  // namespace

TEST(KittiMetric, ScaledEstimateGivesOnePercent) {
  Trajectory gt = straightLine(1001, 1.0);  // 1000 m, 1 m a frame (exact in binary)
  Trajectory est = straightLine(1001, 1.01);
  KittiResult r = computeKittiMetric(gt, est);
  EXPECT_FALSE(r.pathTooShort);
  EXPECT_DOUBLE_EQ(r.pathLength, 1000.0);
  // Each segment spans L + 1 m (devkit: first frame beyond L), and the error is divided by the
  // nominal L: 1.01 scale gives 1% * (L + 1) / L on each segment.
  double expected = 0.0;
  std::size_t n = 0;
  for (double L : {100, 200, 300, 400, 500, 600, 700, 800}) {
    const std::size_t segs = (999 - static_cast<std::size_t>(L)) / 10 + 1;
    expected += segs * 1.0 * (L + 1) / L;
    n += segs;
  }
  EXPECT_NEAR(r.translationPercent, expected / n, 1e-9);
  EXPECT_NEAR(r.translationPercent, 1.0, 0.01);
  EXPECT_NEAR(r.rotationDegPer100m, 0.0, 1e-12);
  ASSERT_EQ(r.perLength.size(), 8u);
  // devkit: last frame is the first with dist > dist[first] + L, i.e. first + L + 1 <= 1000
  std::size_t total = 0;
  for (const auto& l : r.perLength) {
    const auto L = static_cast<std::size_t>(l.length);
    EXPECT_EQ(l.segments, (999 - L) / 10 + 1) << L;
    EXPECT_NEAR(l.translationPercent, 1.0 * (L + 1) / L, 1e-9) << L;  // segment spans L + 1 m
    total += l.segments;
  }
  EXPECT_EQ(r.segments, total);
}

TEST(KittiMetric, RotationalErrorPerHundredMetres) {
  // Ground truth straight; the estimate has the same positions but its orientation turns by
  // 0.001 rad per metre about the travel axis: the rotational error of a segment is its yaw change.
  Trajectory gt = straightLine(1001, 1.0);
  Trajectory est = gt;
  for (std::size_t i = 0; i < est.size(); ++i) est[i].T_wc.R = expSO3({0, 0, 0.001 * double(i)});
  KittiResult r = computeKittiMetric(gt, est);
  ASSERT_FALSE(r.pathTooShort);
  // each segment turns 0.001 * (L + 1) rad over L m
  double expected = 0.0;
  std::size_t n = 0;
  for (double L : {100, 200, 300, 400, 500, 600, 700, 800}) {
    const std::size_t segs = (999 - static_cast<std::size_t>(L)) / 10 + 1;
    expected += segs * 0.001 * (L + 1) / L;
    n += segs;
  }
  expected = expected / n * 180.0 / std::numbers::pi * 100.0;
  EXPECT_NEAR(r.rotationDegPer100m, expected, 1e-9);
  EXPECT_NEAR(r.rotationDegPer100m, 5.73, 0.05);  // about 0.1 rad / 100 m
}

TEST(KittiMetric, PathTooShortIsReportedNotThrown) {
  Trajectory gt = straightLine(51, 1.0);  // 50 m
  KittiResult r = computeKittiMetric(gt, gt);
  EXPECT_TRUE(r.pathTooShort);
  EXPECT_EQ(r.segments, 0u);
  EXPECT_NE(r.message.find("too short"), std::string::npos);
  EXPECT_NE(r.message.find("50.0 m"), std::string::npos);
}

TEST(KittiMetric, SizeMismatchThrowsAndMatchesAreUsed) {
  EXPECT_THROW(computeKittiMetric(straightLine(10, 1.0), straightLine(11, 1.0)), Error);
  Trajectory gt = straightLine(1001, 1.0);
  Trajectory est = straightLine(1001, 1.01);
  KittiResult viaMatches = computeKittiMetric(gt, est, associate(gt, est));
  KittiResult direct = computeKittiMetric(gt, est);
  EXPECT_EQ(viaMatches.segments, direct.segments);
  EXPECT_DOUBLE_EQ(viaMatches.translationPercent, direct.translationPercent);
}

// ---------------------------------------------------------------- report

TEST(Report, SummaryJsonHasExactlyTheEightKeys) {
  std::mt19937 rng(21);
  Trajectory gt = randomTrajectory(rng, 50);
  AteResult ate = computeAte(gt, applySimilarity(knownSim3(), gt), AlignMode::Sim3);
  auto j = nlohmann::json::parse(ateSummaryJson(ate));
  std::set<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.insert(it.key());
  EXPECT_EQ(keys, (std::set<std::string>{"rmse", "mean", "median", "std", "min", "max", "pairs", "scale"}));
  EXPECT_EQ(j["pairs"].get<int>(), 50);
  EXPECT_NEAR(j["scale"].get<double>(), 1.0 / 2.5, 1e-12);
}

TEST(Report, FullReportTableAndSvg) {
  std::mt19937 rng(22);
  Trajectory gt = randomTrajectory(rng, 60);
  EvalReport rep;
  rep.groundTruthPath = "gt.txt";
  rep.estimatePath = "est.txt";
  rep.ate = computeAte(gt, gt, AlignMode::Se3);
  rep.rpe = computeRpe(gt, gt, rep.ate.matches);
  rep.kitti = computeKittiMetric(gt, gt);
  auto j = nlohmann::json::parse(reportJson(rep));
  EXPECT_TRUE(j.contains("ate"));
  EXPECT_TRUE(j.contains("rpe"));
  EXPECT_TRUE(j["kitti"]["path_too_short"].get<bool>());
  EXPECT_EQ(j["ate"]["errors"].size(), 60u);
  std::string table = formatTable(rep);
  EXPECT_NE(table.find("ATE trans"), std::string::npos);
  EXPECT_NE(table.find("RPE rot"), std::string::npos);
  EXPECT_NE(table.find("too short"), std::string::npos);
  std::string svg = svgPlot(gt, rep.ate, "a <title> & more");
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("id=\"ground_truth\""), std::string::npos);
  EXPECT_NE(svg.find("id=\"estimate\""), std::string::npos);
  EXPECT_NE(svg.find("id=\"error\""), std::string::npos);
  EXPECT_NE(svg.find("&lt;title&gt; &amp;"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
}

// ---------------------------------------------------------------- scale drift

namespace {

// A 3D wandering curve at 30 Hz for 20 s (600 poses, t = i / 30), turning as it goes.
Trajectory wanderingCurve() {
  Trajectory traj;
  for (int i = 0; i < 600; ++i) {
    const double t = i / 30.0;
    const Eigen::Vector3d p(2.0 * std::cos(0.3 * t) + 0.5 * std::cos(0.9 * t),
                            2.0 * std::sin(0.3 * t) + 0.3 * std::sin(1.1 * t),
                            0.4 * std::sin(0.5 * t) + 0.1 * t);
    traj.push_back({t, SE3(expSO3({0.1 * t, 0.05 * t, 0.2 * std::sin(t)}), p)});
  }
  return traj;
}

// Estimate position = Ra (p_gt / scale(t)) + ta, orientation Ra R_gt: the estimate -> ground truth
// Sim3 scale at time t is scale(t).
template <class ScaleOfTime>
Trajectory scaledEstimate(const Trajectory& gt, ScaleOfTime scale) {
  const Eigen::Matrix3d Ra = expSO3({0.4, -0.2, 1.3});
  const Eigen::Vector3d ta(3.0, -1.0, 0.5);
  Trajectory est;
  for (const auto& p : gt)
    est.push_back({p.timestamp, SE3(Ra * p.T_wc.R, Ra * (p.T_wc.t / scale(p.timestamp)) + ta)});
  return est;
}

// Estimate whose steps are the ground-truth steps divided by scale(t) at the step's middle, moved
// rigidly as in scaledEstimate: how a monocular estimate drifts in scale.
template <class ScaleOfTime>
Trajectory driftingEstimate(const Trajectory& gt, ScaleOfTime scale) {
  const Eigen::Matrix3d Ra = expSO3({0.4, -0.2, 1.3});
  const Eigen::Vector3d ta(3.0, -1.0, 0.5);
  Trajectory est;
  Eigen::Vector3d p = gt.front().T_wc.t / scale(gt.front().timestamp);
  for (std::size_t i = 0; i < gt.size(); ++i) {
    if (i > 0) p += (gt[i].T_wc.t - gt[i - 1].T_wc.t) / scale(0.5 * (gt[i].timestamp + gt[i - 1].timestamp));
    est.push_back({gt[i].timestamp, SE3(Ra * gt[i].T_wc.R, Ra * p + ta)});
  }
  return est;
}

// Piecewise constant per 4-s window k: 1.2, 1.6, 2.0, 2.4, 2.8 (the ramp 1 + 0.1 t at the window centres).
double stepScale(double t) { return 1.2 + 0.4 * std::floor(t / 4.0); }

}  // namespace

TEST(ScaleDrift, PiecewiseConstantScaleIsRecoveredExactlyPerWindow) {
  Trajectory gt = wanderingCurve();
  Trajectory est = scaledEstimate(gt, stepScale);
  ScaleDriftResult r = computeScaleDrift(gt, est, associate(gt, est), 4.0);
  ASSERT_EQ(r.windows.size(), 5u);
  EXPECT_EQ(r.usableWindows, 5u);
  EXPECT_EQ(r.emptyWindows, 0u);
  for (std::size_t k = 0; k < 5; ++k) {
    const ScaleWindow& w = r.windows[k];
    EXPECT_EQ(w.index, k);
    EXPECT_TRUE(w.usable) << w.reason;
    EXPECT_EQ(w.pairs, 120u);
    EXPECT_NEAR(w.start, 4.0 * k, 1e-12);
    EXPECT_NEAR(w.end, 4.0 * (k + 1), 1e-12);
    // Within a window the estimate is exactly a similarity of the ground truth.
    EXPECT_NEAR(w.scale, 1.2 + 0.4 * k, 1e-9) << "window " << k;
    EXPECT_LT(w.rmse, 1e-9) << "window " << k;
  }
  ASSERT_TRUE(r.drift.has_value());
  EXPECT_NEAR(*r.drift, 2.8 / 1.2, 1e-9);
  EXPECT_NEAR(*r.minScale, 1.2, 1e-9);
  EXPECT_NEAR(*r.maxScale, 2.8, 1e-9);
  EXPECT_NEAR(*r.medianScale, 2.0, 1e-9);
}

TEST(ScaleDrift, LinearRampIsFollowedToSecondOrder) {
  // Monocular scale drift: each step of the estimate is the ground-truth step divided by
  // scale(t) = 1 + 0.1 t (1 -> 3 over the 20 s). In window k, centre c, scale(t) = s_c (1 + e(t)),
  // e(t) = a (t - c), a = 0.1 / s_c, so for a locally straight, even-paced path with velocity v,
  // est(t) - est(c) = (v / s_c) [(t - c) - a (t - c)^2 / 2 + O(a^2 (t - c)^3)]. The quadratic term is
  // even about c and so orthogonal to the odd displacement (t - c) over the symmetric window: it
  // does not change the least-squares scale to first order. What is left is second order in
  // a h (h = 2 s, the half window): (a h)^2 = (0.2 / s_c)^2 = 2.8% for s_c = 1.2 and 0.5% for 2.8, plus
  // the curvature and uneven pace of the curve (here at most 2.7%). Tolerance: 5% of s_c, the drift
  // within 5% of 2.8 / 1.2.
  // (Scaling positions about a fixed origin instead is first order off: the window's centroid c_gt
  // moves as c_gt e(t), comparable to the window's own motion.)
  Trajectory gt = wanderingCurve();
  Trajectory est = driftingEstimate(gt, [](double t) { return 1.0 + 0.1 * t; });
  ScaleDriftResult r = computeScaleDrift(gt, est, associate(gt, est), 4.0);
  ASSERT_EQ(r.usableWindows, 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    const double centre = 1.0 + 0.1 * (4.0 * k + 2.0);
    EXPECT_NEAR(r.windows[k].scale, centre, 0.05 * centre) << "window " << k;
    EXPECT_GT(r.windows[k].rmse, 0.0);  // no longer an exact similarity
  }
  // Scales grow window after window.
  for (std::size_t k = 1; k < 5; ++k) EXPECT_GT(r.windows[k].scale, r.windows[k - 1].scale);
  ASSERT_TRUE(r.drift.has_value());
  EXPECT_NEAR(*r.drift, *r.maxScale / *r.minScale, 1e-12);
  EXPECT_NEAR(*r.drift, 2.8 / 1.2, 0.05 * 2.8 / 1.2);
}

TEST(ScaleDrift, ConstantScaleHasNoDrift) {
  Trajectory gt = wanderingCurve();
  Trajectory est = scaledEstimate(gt, [](double) { return 1.7; });
  ScaleDriftResult r = computeScaleDrift(gt, est, associate(gt, est), 4.0);
  ASSERT_EQ(r.usableWindows, 5u);
  for (const auto& w : r.windows) EXPECT_NEAR(w.scale, 1.7, 1e-9);
  ASSERT_TRUE(r.drift.has_value());
  EXPECT_NEAR(*r.drift, 1.0, 1e-6);
  // The same with windows of 3 s: 7 windows, the last one shorter.
  ScaleDriftResult r3 = computeScaleDrift(gt, est, associate(gt, est), 3.0);
  EXPECT_EQ(r3.usableWindows, 7u);
  EXPECT_NEAR(*r3.drift, 1.0, 1e-6);
}

TEST(ScaleDrift, WindowLengthMustBePositiveAndFinite) {
  Trajectory gt = wanderingCurve();
  auto m = associate(gt, gt);
  EXPECT_THROW(computeScaleDrift(gt, gt, m, 0.0), Error);
  EXPECT_THROW(computeScaleDrift(gt, gt, m, -4.0), Error);
  EXPECT_THROW(computeScaleDrift(gt, gt, m, std::nan("")), Error);
  EXPECT_THROW(computeScaleDrift(gt, gt, m, std::numeric_limits<double>::infinity()), Error);
  EXPECT_THROW(computeScaleDrift(gt, gt, m, 1e-300), Error);        // too many windows
  EXPECT_THROW(computeScaleDrift(gt, gt, {{600, 0}}, 4.0), Error);  // index out of range
  EXPECT_NO_THROW(computeScaleDrift(gt, gt, m, 4.0));
}

TEST(ScaleDrift, SparseAndStillWindowsAreSkippedWithAReason) {
  // 0..8 s moving, 8..12 s standing still, then two poses at 13.0 and 13.1 s and, after an empty
  // window, one moving window again at 20..24 s.
  Trajectory gt;
  for (int i = 0; i < 240; ++i)
    gt.push_back({i / 30.0, SE3(Eigen::Matrix3d::Identity(), {0.1 * i / 30.0, std::sin(i / 30.0), 0})});
  const Eigen::Vector3d still = gt.back().T_wc.t;
  for (int i = 240; i < 360; ++i)
    gt.push_back({i / 30.0, SE3(Eigen::Matrix3d::Identity(), still + Eigen::Vector3d(1e-5 * (i % 2), 0, 0))});
  gt.push_back({13.0, SE3(Eigen::Matrix3d::Identity(), {1, 1, 1})});
  gt.push_back({13.1, SE3(Eigen::Matrix3d::Identity(), {2, 1, 1})});
  for (int i = 600; i < 720; ++i)
    gt.push_back({i / 30.0, SE3(Eigen::Matrix3d::Identity(), {std::cos(i / 30.0), 0.2 * i / 30.0, 0})});
  Trajectory est = scaledEstimate(gt, stepScale);
  ScaleDriftResult r = computeScaleDrift(gt, est, associate(gt, est), 4.0);
  ASSERT_EQ(r.windows.size(), 5u);  // windows 0, 1, 2, 3, 5
  EXPECT_EQ(r.emptyWindows, 1u);    // window 4
  EXPECT_TRUE(r.windows[0].usable);
  EXPECT_TRUE(r.windows[1].usable);
  EXPECT_FALSE(r.windows[2].usable);
  EXPECT_EQ(r.windows[2].pairs, 120u);
  EXPECT_NE(r.windows[2].reason.find("moves"), std::string::npos) << r.windows[2].reason;
  EXPECT_FALSE(r.windows[3].usable);
  EXPECT_EQ(r.windows[3].pairs, 2u);
  EXPECT_NE(r.windows[3].reason.find("2 pairs"), std::string::npos) << r.windows[3].reason;
  EXPECT_EQ(r.windows[4].index, 5u);
  EXPECT_TRUE(r.windows[4].usable);
  EXPECT_NEAR(r.windows[4].scale, stepScale(21.0), 1e-9);
  EXPECT_EQ(r.usableWindows, 3u);
  ASSERT_TRUE(r.drift.has_value());
  EXPECT_NEAR(*r.drift, stepScale(21.0) / stepScale(1.0), 1e-9);
  EXPECT_EQ(kScaleWindowMinPairs, 3u);

  // One usable window: no drift, not an error.
  ScaleDriftResult one = computeScaleDrift(gt, est, associate(gt, est), 100.0);
  EXPECT_EQ(one.usableWindows, 1u);
  EXPECT_FALSE(one.drift.has_value());
  ASSERT_TRUE(one.minScale.has_value());
}

TEST(Report, ScaleDriftInTableJsonAndSvg) {
  Trajectory gt = wanderingCurve();
  Trajectory est = scaledEstimate(gt, stepScale);
  EvalReport rep;
  rep.ate = computeAte(gt, est, AlignMode::Sim3);
  const std::string before = ateSummaryJson(rep.ate);
  EXPECT_EQ(ateSummaryJson(rep.ate, std::nullopt), before);  // byte-identical without the windows
  const std::string tableBefore = formatTable(rep);
  const std::string svgBefore = svgPlot(gt, rep.ate);
  EXPECT_EQ(svgBefore.find("id=\"scale\""), std::string::npos);
  EXPECT_FALSE(nlohmann::json::parse(reportJson(rep)).contains("scale_drift"));

  rep.scaleDrift = computeScaleDrift(gt, est, rep.ate.matches, 4.0);
  std::string table = formatTable(rep);
  EXPECT_EQ(table.rfind(tableBefore, 0), 0u);  // the old table, then the new section
  EXPECT_NE(table.find("Scale per 4-s window"), std::string::npos) << table;
  EXPECT_NE(table.find("scale drift (largest / smallest): 2.333333 over 5 windows"), std::string::npos)
      << table;
  EXPECT_NE(table.find("2.800000"), std::string::npos) << table;

  auto j = nlohmann::json::parse(ateSummaryJson(rep.ate, rep.scaleDrift));
  EXPECT_EQ(j.size(), 9u);
  const auto& d = j["scale_drift"];
  EXPECT_EQ(d["window_s"].get<double>(), 4.0);
  ASSERT_EQ(d["windows"].size(), 5u);
  for (const char* key : {"start", "end", "pairs", "scale", "rmse"})
    EXPECT_TRUE(d["windows"][0].contains(key)) << key;
  EXPECT_NEAR(d["windows"][4]["scale"].get<double>(), 2.8, 1e-9);
  EXPECT_NEAR(d["drift"].get<double>(), 2.8 / 1.2, 1e-9);
  EXPECT_NEAR(d["min_scale"].get<double>(), 1.2, 1e-9);
  EXPECT_NEAR(d["max_scale"].get<double>(), 2.8, 1e-9);
  EXPECT_TRUE(d["skipped"].is_array());
  EXPECT_TRUE(d["skipped"].empty());
  auto full = nlohmann::json::parse(reportJson(rep));
  EXPECT_EQ(full["scale_drift"], d);

  std::string svg = svgPlot(gt, rep.ate, "", rep.scaleDrift);
  EXPECT_NE(svg.find("id=\"scale\""), std::string::npos);
  EXPECT_NE(svg.find("id=\"scale_median\""), std::string::npos);
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);
  EXPECT_NE(svg.find(">scale</text>"), std::string::npos);
  EXPECT_NE(svg.find("id=\"error\""), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  // scales within a factor 4 (here 2.33): a linear axis; a collapsing map's spread: a log axis
  EXPECT_EQ(svg.find("id=\"scale_log_axis\""), std::string::npos);
  ScaleDriftResult wide = *rep.scaleDrift;
  wide.windows[4].scale = 60.0;
  wide.maxScale = 60.0;
  wide.drift = 50.0;
  const std::string logSvg = svgPlot(gt, rep.ate, "", wide);
  EXPECT_NE(logSvg.find("id=\"scale_log_axis\""), std::string::npos);
  EXPECT_EQ(logSvg.find("nan"), std::string::npos);

  // Fewer than two usable windows: said in the table, null in JSON.
  rep.scaleDrift = computeScaleDrift(gt, est, rep.ate.matches, 100.0);
  EXPECT_NE(formatTable(rep).find("scale drift: needs at least 2 windows with motion"), std::string::npos);
  auto j1 = nlohmann::json::parse(ateSummaryJson(rep.ate, rep.scaleDrift));
  EXPECT_TRUE(j1["scale_drift"]["drift"].is_null());
  EXPECT_EQ(svgPlot(gt, rep.ate, "", rep.scaleDrift).find("nan"), std::string::npos);
}

namespace {

// A camera on a circle of radius 2 m looking outwards, at k x 10 degrees; the words it sees are
// those of the wall it faces: 8 words of its 10-degree sector and 4 of the next one.
PlaceSample placeAt(double t, int k) {
  PlaceSample s;
  s.timestamp = t;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-k * std::numbers::pi / 18, Eigen::Vector3d::UnitY()).toRotationMatrix();
  s.T_wc = SE3(R, R.col(2) * 2.0);
  const int sector = ((k % 36) + 36) % 36;
  for (int w = 0; w < 8; ++w) s.bow[static_cast<WordId>(sector * 8 + w)] += 1.0 / 12;
  for (int w = 0; w < 4; ++w) s.bow[static_cast<WordId>(((sector + 1) % 36) * 8 + w)] += 1.0 / 12;
  return s;
}

}  // namespace

TEST(PlaceRecognition, ASecondLapFindsTheFirstLapsPlaces) {
  // two laps of 36 s at 10 degrees per second: every query of the second lap revisits, and the
  // database's best image is the same wall
  std::vector<PlaceSample> samples;
  for (int i = 0; i < 72; ++i) samples.push_back(placeAt(i, i));
  const PlaceRecognitionResult r = evaluatePlaceRecognition(samples);
  // queries from t = 4 s on (the images of the last 3 s are left out); the second lap's 36 revisit
  // (their first-lap twins are 36 s back), and so does t = 35 s (10 degrees short of the start, 0.35 m)
  ASSERT_EQ(r.queries.size(), 68u);
  EXPECT_EQ(r.revisits, 37u);
  EXPECT_EQ(r.correct, 37u);
  EXPECT_DOUBLE_EQ(r.recallAtOne, 1.0);
  EXPECT_DOUBLE_EQ(r.recallAtFullPrecision, 1.0);
  EXPECT_DOUBLE_EQ(r.precisionAtOne, 1.0);  // the first lap's other queries share no word with the database
  // t = 35 s is the lowest-scoring right place: 4 of its 12 words shared, 1 - 0.5 * 16/12
  EXPECT_NEAR(r.fullPrecisionThreshold, 1.0 / 3.0, 1e-9);
}

TEST(PlaceRecognition, AWrongPlaceThatScoresBestCapsTheRecallAtFullPrecision) {
  // a lap, then half a lap again whose images lost a word (still the best match, scoring below 1),
  // then the other half's walls seen from the circle's centre the other way round (a repeated
  // texture in another place)
  auto run = [](bool wrongScoresBest) {
    std::vector<PlaceSample> samples;
    for (int i = 0; i < 36; ++i) samples.push_back(placeAt(i, i));
    for (int i = 0; i < 18; ++i) {
      PlaceSample s = placeAt(36 + i, i);
      if (wrongScoresBest) s.bow.erase(s.bow.begin());
      samples.push_back(s);
    }
    for (int i = 18; i < 36; ++i) {
      PlaceSample s = placeAt(36 + i, i);
      s.T_wc = SE3(s.T_wc.R * Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitY()).toRotationMatrix(),
                   Eigen::Vector3d::Zero());
      if (!wrongScoresBest) s.bow.erase(s.bow.begin());
      samples.push_back(s);
    }
    return evaluatePlaceRecognition(samples);
  };
  for (bool wrongScoresBest : {true, false}) {
    SCOPED_TRACE(wrongScoresBest ? "the wrong places score best" : "the right places score best");
    const PlaceRecognitionResult r = run(wrongScoresBest);
    EXPECT_EQ(r.revisits, 19u);  // the 18 true revisits and t = 35 s
    EXPECT_EQ(r.correct, 19u);
    EXPECT_DOUBLE_EQ(r.recallAtOne, 1.0);
    EXPECT_NEAR(r.precisionAtOne, 19.0 / 37.0, 1e-12);
    if (wrongScoresBest) EXPECT_DOUBLE_EQ(r.recallAtFullPrecision, 0.0);
    // t = 35 s scores 1/3, below the wrong places' (11/12): only the exact revisits are accepted
    else EXPECT_NEAR(r.recallAtFullPrecision, 18.0 / 19.0, 1e-12);
  }
  // unsorted samples and bad options are errors
  std::vector<PlaceSample> samples{placeAt(1, 0), placeAt(0, 0)};
  EXPECT_THROW(evaluatePlaceRecognition(samples), Error);
  PlaceRecognitionOptions o;
  o.maxAngleDeg = 0;
  EXPECT_THROW(o.validate(), Error);
  o = {};
  o.excludeSeconds = -1;
  EXPECT_THROW(evaluatePlaceRecognition({}, o), Error);
}
