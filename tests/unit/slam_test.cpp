// The slam layer without images: the option tree and its validation, and Tracking's
// snapshot/restore on keyframes built by hand.
#include <gtest/gtest.h>

#include "map_support.hpp"
#include "slam/local_mapping.hpp"
#include "slam/system.hpp"
#include "slam/tracking.hpp"
#include "slam/tracking/local_map_tracker.hpp"
#include "test_support.hpp"

using namespace interpslam;
using test::errorOf;
using test::HandBuiltMap;

namespace {

Settings handSettings() {
  Settings s;
  s.bf = 40.0;
  s.fps = 30.0;
  return s;
}

}  // namespace

TEST(SlamOptions, DefaultsAreValid) {
  EXPECT_NO_THROW(SystemOptions{}.validate());
  EXPECT_NO_THROW(TrackingOptions{}.validate());
  EXPECT_NO_THROW(LocalMappingOptions{}.validate());
  EXPECT_NO_THROW(LoopClosingOptions{}.validate());
}

TEST(SlamOptions, ValidateNamesTheFieldOutOfRange) {
  {
    SystemOptions o;
    o.loop.bowRatio = 1.5f;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("LoopClosingOptions::bowRatio"), std::string::npos);
  }
  {
    SystemOptions o;
    o.loop.globalBundleMaxChi2 = 0;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("LoopClosingOptions::globalBundleMaxChi2"), std::string::npos);
  }
  {
    SystemOptions o;
    o.loop.maxCorrectionDeg = 0;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("LoopClosingOptions::maxCorrectionDeg"), std::string::npos);
    o.loop.maxCorrectionDeg = 30;
    o.loop.maxCandidateTurnDeg = 181;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("LoopClosingOptions::maxCandidateTurnDeg"), std::string::npos);
  }
  {
    SystemOptions o;
    o.mapping.synthesizedObservationWeight = 0;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("LocalMappingOptions::synthesizedObservationWeight"),
              std::string::npos);
  }
  {
    SystemOptions o;
    o.mapping.synthesizedObservationWeight = 1.5;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("(0, 1]"), std::string::npos);
  }
  {
    SystemOptions o;
    o.mapping.recentPointMinFoundRatio = -0.1f;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("LocalMappingOptions::recentPointMinFoundRatio"),
              std::string::npos);
  }
  {
    SystemOptions o;
    o.mapping.mono.pairDepthConsistency = 0.5;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("LocalMappingOptions::mono.pairDepthConsistency"),
              std::string::npos);
  }
  {
    SystemOptions o;
    o.mapping.mono.pointDepthConsistency = 0.5;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("LocalMappingOptions::mono.pointDepthConsistency"),
              std::string::npos);
  }
  {
    SystemOptions o;
    o.tracking.frame.referenceRetryRatio = 1.5f;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("FrameTrackerOptions::referenceRetryRatio"),
              std::string::npos);
  }
  {
    SystemOptions o;
    o.tracking.relocalizer.relocalizationKeyFrames = 0;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("RelocalizerOptions::relocalizationKeyFrames"),
              std::string::npos);
  }
  {
    SystemOptions o;
    o.tracking.youngMapKeyFrames = -1;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("TrackingOptions::youngMapKeyFrames"), std::string::npos);
  }
  {
    SystemOptions o;
    o.tracking.minEstimatedReadout = -0.001;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("TrackingOptions::minEstimatedReadout"), std::string::npos);
  }
  {
    SystemOptions o;
    o.tracking.localMap.nnRatio = 0;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("LocalMapTrackerOptions::nnRatio"), std::string::npos);
  }
  {
    SystemOptions o;
    o.tracking.initializer.searchRatio = 2;
    EXPECT_NE(errorOf([&] { o.validate(); }).find("InitializerOptions::searchRatio"), std::string::npos);
  }
}

TEST(SlamOptions, TheStagesRefuseBadOptionsWhenMade) {
  Settings s = handSettings();
  SystemOptions o;
  o.tracking.keyFrames.monoRotationKeyFrameGap = -1;
  EXPECT_NE(errorOf([&] { System sys(s, o); }).find("KeyFramePolicyOptions::monoRotationKeyFrameGap"),
            std::string::npos);
  Map map;
  LocalMappingOptions lm;
  lm.fuseRadius = 0;
  EXPECT_NE(errorOf([&] { LocalMapping m(map, true, false, lm); }).find("LocalMappingOptions::fuseRadius"),
            std::string::npos);
  LocalMapping mapper(map, true, false);
  TrackingOptions to;
  to.frame.referenceRatio = 0;
  EXPECT_NE(
      errorOf([&] { Tracking t(s, true, to, map, mapper); }).find("FrameTrackerOptions::referenceRatio"),
      std::string::npos);
}

TEST(SlamOptions, OrbSlam2PresetsSetTheirFields) {
  SystemOptions o;
  useOrbSlam2Fallback(o.tracking);
  EXPECT_EQ(o.tracking.frame.referenceRetryRatio, o.tracking.frame.referenceRatio);
  EXPECT_FALSE(o.tracking.frame.referencePnP);
  EXPECT_FALSE(o.tracking.relocalizer.relocalizeAtOnce);
  useOrbSlam2MonocularRules(o);
  EXPECT_FALSE(o.mapping.mono.enabled);
  EXPECT_EQ(o.tracking.keyFrames.monoRotationKeyFrameGap, 0);
  useOrbSlam2RgbdKeyFrameRules(o);
  EXPECT_EQ(o.tracking.keyFrames.rgbdKeyFrameMinPoints, 0);
  EXPECT_EQ(o.tracking.keyFrames.rgbdMinTrackedWithDepth, 0);
  EXPECT_NO_THROW(o.validate());
}

// A frame whose matches are half wrong: the pose optimization keeps the right half and marks the
// rest outliers. With researchInlierRatio above that half, the outliers are dropped and the local
// map searched again around the pose: the keypoints the wrong matches held find their own points.
TEST(LocalMapTracker, FewInliersSearchTheLocalMapAgainAroundTheOptimizedPose) {
  auto inliersWith = [](float ratio, bool& researched) {
    HandBuiltMap h(/*rgbd=*/true);
    KeyFrame* kf = h.keyFrame(100);
    std::vector<MapPoint*> points;
    for (int i = 0; i < 100; ++i) points.push_back(h.point({{kf, i}}));
    kf->updateConnections();
    Frame current = h.frame(100);  // the keyframe's keypoints and descriptors, at its pose
    // keypoints 0-49 hold their own points; 50-99 the points of keypoints 30-45 px away
    for (int i = 0; i < 100; ++i) current.points[i] = points[i < 50 ? i : 50 + (i - 50 + 20) % 50];
    LocalMapTrackerOptions o;
    o.researchInlierRatio = ratio;
    LocalMapTracker tracker(o, h.rig, h.scale);
    KeyFrame* reference = nullptr;
    FrameResult r;
    MapReadLock lock(h.map.mutex());
    EXPECT_TRUE(tracker.track(current, reference, false, false, r, lock));
    EXPECT_EQ(reference, kf);
    researched = r.researched;
    int own = 0;
    for (int i = 0; i < 100; ++i) own += current.points[i] == points[i] && !current.outlier[i];
    EXPECT_EQ(own, r.inliers);  // every inlier is a right match
    return r.inliers;
  };
  bool researched = true;
  EXPECT_EQ(inliersWith(0.0f, researched), 50);  // ORB-SLAM2's one search
  EXPECT_FALSE(researched);
  EXPECT_EQ(inliersWith(0.4f, researched), 50);  // half are inliers: not below 0.4
  EXPECT_FALSE(researched);
  EXPECT_EQ(inliersWith(0.6f, researched), 100);
  EXPECT_TRUE(researched);
}

TEST(TrackingSnapshot, RestoreTakesOutTheKeyFramesAndPointsOfTheAttempt) {
  HandBuiltMap h(/*rgbd=*/true);
  LocalMapping mapper(h.map, /*rgbd=*/true, /*threaded=*/false);
  Tracking tracking(handSettings(), /*rgbd=*/true, TrackingOptions{}, h.map, mapper);

  // the map before the attempt: two keyframes sharing 40 points
  KeyFrame* a = h.keyFrame();
  KeyFrame* b = h.keyFrame(100, SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.1, 0, 0)));
  const std::vector<MapPoint*> old = h.shared(a, 0, b, 0, 40);
  a->updateConnections();
  b->updateConnections();
  const Tracking::Snapshot snap = tracking.snapshot();

  // the attempt: a new keyframe that sees 20 of the old points and makes 10 of its own, and a
  // changed motion model
  KeyFrame* c = h.keyFrame(100, SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.2, 0, 0)));
  for (int k = 0; k < 20; ++k) {
    old[k]->addObservation(c, k);
    c->addPoint(old[k], k);
  }
  std::vector<MapPoint*> made;
  for (int k = 0; k < 10; ++k) made.push_back(h.point({{c, 50 + k}}));
  c->updateConnections();
  ASSERT_GT(b->weight(c), 0);
  tracking.setVelocity(SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.01, 0, 0)));
  ASSERT_EQ(h.map.numKeyFrames(), 3u);

  tracking.restore(snap);
  EXPECT_TRUE(c->bad);
  EXPECT_EQ(h.map.numKeyFrames(), 2u);
  EXPECT_EQ(tracking.discardedKeyFrames(), 1u);
  for (MapPoint* mp : made) EXPECT_TRUE(mp->bad);
  for (MapPoint* mp : old) {
    EXPECT_FALSE(mp->bad) << mp->id;  // older points only lose the observation
    EXPECT_FALSE(mp->isObservedBy(c));
    EXPECT_EQ(mp->numObservations, 4);
  }
  EXPECT_EQ(b->weight(c), 0);
  EXPECT_FALSE(a->bad);
  EXPECT_FALSE(b->bad);
  // the between-frame state is the snapshot's again
  EXPECT_FALSE(tracking.velocity().has_value());
  EXPECT_EQ(tracking.state(), TrackingState::NotInitialized);
  EXPECT_TRUE(tracking.relativePoses().empty());

  // restoring with nothing made since takes nothing out
  tracking.restore(snap);
  EXPECT_EQ(tracking.discardedKeyFrames(), 1u);
  EXPECT_EQ(h.map.numKeyFrames(), 2u);
}

#include <atomic>
#include <chrono>
#include <thread>

#include "slam/frame_gate.hpp"

TEST(FrameGate, ClosingWaitsForTheFrameInsideAndKeepsTheNextOneOut) {
  FrameGate gate;
  gate.enter();
  gate.enter();  // nested (the interpolation layer's real frame, then System::track)
  std::atomic<bool> closed{false};
  std::thread closer([&] {
    gate.close();
    closed = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(closed) << "closed while a frame was inside";
  EXPECT_FALSE(gate.leave());  // the inner scope
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_FALSE(closed);
  EXPECT_TRUE(gate.leave());  // the outermost
  closer.join();
  EXPECT_TRUE(closed);
  std::atomic<bool> entered{false};
  std::thread frame([&] {
    gate.enter();
    entered = true;
    gate.leave();
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(entered) << "a frame entered a closed gate";
  gate.open();
  frame.join();
  EXPECT_TRUE(entered);
}
