#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "interpolation/rotation_detector.hpp"
#include "interpolation/scheduler.hpp"
#include "util/error.hpp"

using namespace interpslam;

TEST(RotationDetector, ThetaIsThePapersAngleOfTheRelativeRotation) {
  SE3 a(expSO3({0.1, 0.2, -0.3}), {1, 2, 3});
  SE3 step(expSO3(Eigen::Vector3d(0.3, -1, 0.2).normalized() * 0.07), {0.05, 0, 0});
  SE3 b = step * a;  // T_cw(t) = T_rel * T_cw(t-1)
  EXPECT_NEAR(relativeRotation(a, b), 0.07, 1e-9);
  EXPECT_NEAR(relativeRotation(a, a), 0.0, 1e-7);
}

TEST(RotationDetector, ThresholdPerFrameOrPerSecond) {
  RotationThreshold th;
  EXPECT_DOUBLE_EQ(th.perFrame(0.1), 0.03);
  EXPECT_TRUE(th.exceeded(0.031, 0.1));
  EXPECT_FALSE(th.exceeded(0.03, 0.1));
  th.betaPerSecond = 0.9;  // rad/s: 0.03 per frame at 30 Hz, 0.09 at 10 Hz
  EXPECT_NEAR(th.perFrame(1.0 / 30), 0.03, 1e-12);
  EXPECT_FALSE(th.exceeded(0.05, 0.1));
  EXPECT_TRUE(th.exceeded(0.05, 1.0 / 30));
}

TEST(Scheduler, PoliciesPlanAsDocumented) {
  SchedulerOptions o;
  o.policy = InterpolationPolicy::Off;
  EXPECT_EQ(InterpolationScheduler(o).planned(0.2, 0.2, 0.1), 0);
  o.policy = InterpolationPolicy::Always;
  EXPECT_EQ(InterpolationScheduler(o).planned(0.0, 0.0, 0.1), 1);
  o.policy = InterpolationPolicy::Paper;
  InterpolationScheduler paper(o);
  EXPECT_EQ(paper.planned(0.05, -1, 0.1), 1);   // last real frame rotated fast
  EXPECT_EQ(paper.planned(0.02, 0.2, 0.1), 0);  // the paper looks back, not ahead
  EXPECT_EQ(paper.planned(-1, 0.2, 0.1), 0);
  EXPECT_TRUE(paper.retries(0).empty());
  o.policy = InterpolationPolicy::Adaptive;
  o.maxFrames = 4;
  InterpolationScheduler ad(o);
  EXPECT_EQ(ad.planned(-1, 0.02, 0.1), 0);
  EXPECT_EQ(ad.planned(-1, 0.031, 0.1), 1);  // just above beta: one midpoint
  EXPECT_EQ(ad.planned(-1, 0.06, 0.1), 1);   // two steps of 0.03
  EXPECT_EQ(ad.planned(-1, 0.10, 0.1), 3);   // four steps of 0.025
  EXPECT_EQ(ad.planned(-1, 0.50, 0.1), 4);   // capped
  EXPECT_EQ(ad.retries(0), (std::vector<int>{1, 2, 4}));
  EXPECT_EQ(ad.retries(1), (std::vector<int>{2, 4}));
  EXPECT_EQ(ad.retries(3), (std::vector<int>{4}));
  EXPECT_TRUE(ad.collapsed(20, 300));
  EXPECT_TRUE(ad.collapsed(60, 300));
  EXPECT_FALSE(ad.collapsed(120, 300));
}

TEST(Scheduler, ParseNames) {
  for (const char* n : {"off", "paper", "always", "adaptive"}) EXPECT_EQ(toString(parseInterpolationPolicy(n)), n);
  EXPECT_THROW(parseInterpolationPolicy("sometimes"), Error);
}

TEST(Scheduler, ImplausibleRotationAgainstThePrediction) {
  InterpolationScheduler s(SchedulerOptions{});  // implausibleRotation 0.5 rad, every policy
  const SE3 predicted{Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix(), Eigen::Vector3d(0.1, 0, 0)};
  auto turned = [&](double a) {
    return SE3{Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix() * predicted.R, predicted.t};
  };
  EXPECT_FALSE(s.implausible(predicted, predicted));
  EXPECT_FALSE(s.implausible(predicted, turned(0.45)));  // a sudden turn of 0.45 rad/frame is still believed
  EXPECT_TRUE(s.implausible(predicted, turned(0.55)));
  EXPECT_TRUE(s.implausible(predicted, turned(-0.9)));  // the wrong pose measured on sharp spin (frame 178)
  SchedulerOptions o;
  o.policy = InterpolationPolicy::Always;
  o.implausibleRotation = 1.0;
  EXPECT_FALSE(InterpolationScheduler(o).implausible(predicted, turned(0.9)));
}

TEST(Scheduler, FitFrameIntervalCutsThePlanToTheMeasuredCost) {
  SchedulerOptions o;
  InterpolationScheduler off(o);
  EXPECT_EQ(off.fitted(3, 33.3, 10, 30), 3);  // not asked for: the plan stands
  o.fitFrameInterval = true;
  InterpolationScheduler fit(o);
  EXPECT_EQ(fit.fitted(3, 33.3, 10, 30), 1);   // none fits beside the real frame: one is kept
  EXPECT_EQ(fit.fitted(3, 100.0, 10, 30), 3);  // 10 Hz: three fit exactly
  EXPECT_EQ(fit.fitted(4, 100.0, 10, 40), 2);
  EXPECT_EQ(fit.fitted(2, 100.0, 10, 20), 2);  // more would fit: never raised
  EXPECT_EQ(fit.fitted(0, 33.3, 10, 30), 0);   // nothing planned stays nothing
  EXPECT_EQ(fit.fitted(3, 100.0, 0, 30), 3);   // real frame's cost not measured yet: 0
  EXPECT_EQ(fit.fitted(3, 100.0, 10, 0), 1);   // a synthesized frame's not yet: one, to measure it
  EXPECT_EQ(fit.fitted(3, 0.0, 10, 30), 1);    // no interval (first frame pair): one
}
