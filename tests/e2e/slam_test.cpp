// End-to-end: the SLAM system on small sequences rendered by the tests themselves, checked against
// the exact ground truth. Margins are set to catch regressions, not to flatter.
#include <gtest/gtest.h>

#include "eval/ate.hpp"
#include "slam_support.hpp"

using namespace interpslam;
using namespace interpslam::test;

namespace {

Scenario slowPan(int frames, int w = 320, int h = 240) {
  ScenarioOptions o;
  o.frames = frames;
  o.width = w;
  o.height = h;
  o.seed = 3;
  return Scenario(ScenarioKind::SlowPan, o);
}

}  // namespace

TEST(SlamE2E, SlowPanRgbdIsAccurateAndNeverLost) {
  Scenario sc = slowPan(150, 640, 480);
  SlamRun run = runSlam(sc, /*rgbd=*/true);
  EXPECT_EQ(run.tracked, 150u);
  EXPECT_EQ(run.lost, 0u);
  EXPECT_EQ(run.resets, 0u);
  ASSERT_EQ(run.estimate.size(), 150u);
  AteResult ate = computeAte(run.groundTruth, run.estimate, AlignMode::Se3);
  EXPECT_LT(ate.stats.rmse, 0.01) << "ATE rmse " << ate.stats.rmse << " m";
}

TEST(SlamE2E, SequentialRunsAreBitForBitRepeatable) {
  Scenario sc = slowPan(60);
  SlamRun a = runSlam(sc, true), b = runSlam(sc, true);
  ASSERT_EQ(a.estimate.size(), b.estimate.size());
  for (std::size_t i = 0; i < a.estimate.size(); ++i) {
    EXPECT_EQ(a.estimate[i].T_wc.t, b.estimate[i].T_wc.t) << i;
    EXPECT_EQ(a.estimate[i].T_wc.R, b.estimate[i].T_wc.R) << i;
  }
}

TEST(SlamE2E, ThreadedLocalMappingTracksToo) {
  Scenario sc = slowPan(120);
  SlamRun run = runSlam(sc, true, /*threaded=*/true);
  EXPECT_EQ(run.tracked, 120u);
  AteResult ate = computeAte(run.groundTruth, run.estimate, AlignMode::Se3);
  EXPECT_LT(ate.stats.rmse, 0.02) << "ATE rmse " << ate.stats.rmse << " m";
}

TEST(SlamE2E, MonocularStreetWithGentleTurnsInitializesAndTracks) {
  ScenarioOptions o;
  o.frames = 150;
  o.width = 620;
  o.height = 188;
  o.rate = 0.05;  // 90-degree turns over ~32 frames: no very fast turn
  o.seed = 2;
  Scenario sc(ScenarioKind::StreetTurns, o);
  SlamRun run = runSlam(sc, /*rgbd=*/false);
  ASSERT_TRUE(run.firstTracked.has_value());
  EXPECT_LE(*run.firstTracked, 30u);
  EXPECT_GE(run.tracked, static_cast<std::size_t>(0.95 * 150));
  AteResult ate = computeAte(run.groundTruth, run.estimate, AlignMode::Sim3);
  double path = pathLength(sc);
  EXPECT_LT(ate.stats.rmse, 0.01 * path) << "ATE rmse " << ate.stats.rmse << " m over a " << path << " m path";
}

TEST(SlamE2E, MonocularRoomInitializesFromTwoViewsAndKeepsTracking) {
  Scenario sc = slowPan(100, 640, 480);  // slow sideways motion: parallax builds up over ~1 s
  SlamRun run = runSlam(sc, /*rgbd=*/false);
  ASSERT_TRUE(run.firstTracked.has_value()) << "never initialized";
  EXPECT_LE(*run.firstTracked, 45u);
  EXPECT_EQ(run.lost, 0u);
  EXPECT_EQ(run.tracked, 100u - *run.firstTracked);
  AteResult ate = computeAte(run.groundTruth, run.estimate, AlignMode::Sim3);
  EXPECT_LT(ate.stats.rmse, 0.015) << "ATE rmse " << ate.stats.rmse << " m";
}
