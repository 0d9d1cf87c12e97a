// End-to-end: the SLAM system on small sequences rendered by the tests themselves, checked against
// the exact ground truth. Margins are set to catch regressions, not to flatter.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "eval/ate.hpp"
#include "geometry/se3.hpp"
#include "slam_support.hpp"
#include "util/shipped_file.hpp"
#include "vocabulary/vocabulary.hpp"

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

// Tracks frames [from, to) of the scenario (RGB-D), each expected to track; returns whether all did.
bool trackFrames(System& system, const Scenario& sc, int from, int to) {
  const Trajectory gt = sc.groundTruth();
  bool all = true;
  for (int i = from; i < to; ++i) {
    RenderedImage img = sc.renderFrame(i);
    const bool tracked = system.track(img.colour, img.depth, gt[i].timestamp).tracked;
    EXPECT_TRUE(tracked) << "frame " << i;
    all = all && tracked;
  }
  return all;
}

std::shared_ptr<const Vocabulary> shippedVocabulary() {
  const std::string path = findShippedFile(kShippedVocabulary);
  if (path.empty()) return nullptr;
  return std::make_shared<const Vocabulary>(Vocabulary::load(path));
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

TEST(SlamE2E, RestoringASnapshotTakesOutTheKeyFramesMadeSince) {
  // a caller (the interpolating tracker) tries frames and throws the attempt away: keyframes made
  // during the attempt must not stay in the map with a pose nobody believes
  Scenario sc = slowPan(90);
  Settings s = settingsFor(sc);
  SystemOptions o;
  o.sequential = true;
  System system(s, o);
  Trajectory gt = sc.groundTruth();
  int i = 20;
  ASSERT_TRUE(trackFrames(system, sc, 0, i));
  const std::size_t keyFramesBefore = system.numKeyFrames();
  const Tracking::Snapshot snap = system.tracking().snapshot();
  // skip ahead until a frame makes a keyframe
  bool made = false;
  int j = i;
  for (; j < 90 && !made; j += 3) {
    RenderedImage img = sc.renderFrame(j);
    made = system.track(img.colour, img.depth, gt[j].timestamp).newKeyFrame;
  }
  ASSERT_TRUE(made);
  ASSERT_GT(system.numKeyFrames(), keyFramesBefore);
  system.tracking().restore(snap);
  EXPECT_EQ(system.numKeyFrames(), keyFramesBefore);
  EXPECT_GE(system.tracking().discardedKeyFrames(), 1u);
  for (const KeyFrame* kf : system.map().keyFrames()) EXPECT_FALSE(kf->bad);
  // tracking goes on from the restored state, on the frame after the snapshot
  trackFrames(system, sc, i, 40);
  system.finish();
  AteResult ate = computeAte(gt, system.trajectory(), AlignMode::Se3);
  EXPECT_EQ(ate.matches.size(), 40u);
  EXPECT_LT(ate.stats.rmse, 0.01);
}

TEST(SlamE2E, SynthesizedFramesDoNotShortenTheSecondOfTheFrameCountRules) {
  // RGB-D re-initializes after a second (fps real frames) lost; synthesized frames between the
  // lost real frames must not make that second shorter
  Scenario sc = slowPan(300);
  Settings s = settingsFor(sc);
  const int fps = static_cast<int>(std::lround(s.fps));
  ASSERT_GT(fps, 3);
  SystemOptions o;
  o.sequential = true;
  System system(s, o);
  Trajectory gt = sc.groundTruth();
  int i = 0;
  for (; i < sc.frames() && system.numKeyFrames() <= 5; ++i) {  // a young map would reset at once
    RenderedImage img = sc.renderFrame(i);
    ASSERT_TRUE(system.track(img.colour, img.depth, gt[i].timestamp).tracked) << i;
  }
  ASSERT_GT(system.numKeyFrames(), 5u);
  const cv::Mat blank(sc.camera().height, sc.camera().width, CV_8UC3, cv::Scalar(128, 128, 128));
  const cv::Mat noDepth(sc.camera().height, sc.camera().width, CV_32F, cv::Scalar(0));
  double t = gt[i - 1].timestamp;
  int realLost = 0;
  bool reset = false;
  while (!reset && realLost < 3 * fps) {
    for (int k = 0; k < 3 && !reset; ++k) {
      t += 0.25 / fps;
      reset = system.track(blank, noDepth, t, /*synthetic=*/true).reset;
      EXPECT_FALSE(reset) << "a synthesized frame advanced the clock";
    }
    t += 0.25 / fps;
    FrameResult r = system.track(blank, noDepth, t, /*synthetic=*/false);
    EXPECT_FALSE(r.tracked);
    ++realLost;
    reset = r.reset;
  }
  EXPECT_TRUE(reset);
  EXPECT_GE(realLost, fps);
}

TEST(SlamE2E, ADeferredKeyFrameIsMadeOnlyWhenCommitted) {
  // the interpolating tracker defers a real frame's keyframe until it believes the frame's pose
  Scenario sc = slowPan(90);
  Settings s = settingsFor(sc);
  SystemOptions o;
  o.sequential = true;
  System system(s, o);
  Trajectory gt = sc.groundTruth();
  int i = 10;
  ASSERT_TRUE(trackFrames(system, sc, 0, i));
  system.tracking().setDeferRealKeyFrame(true);
  bool committed = false;
  for (; i < 90 && !committed; i += 2) {
    const std::size_t before = system.numKeyFrames();
    RenderedImage img = sc.renderFrame(i);
    FrameResult r = system.track(img.colour, img.depth, gt[i].timestamp);
    ASSERT_TRUE(r.tracked) << i;
    EXPECT_FALSE(r.newKeyFrame) << i;
    EXPECT_EQ(system.numKeyFrames(), before) << i;
    committed = system.commitDeferredKeyFrame();
    if (committed) {
      EXPECT_EQ(system.numKeyFrames(), before + 1) << i;
    }
  }
  ASSERT_TRUE(committed) << "no frame asked for a keyframe";
  EXPECT_FALSE(system.commitDeferredKeyFrame()) << "a keyframe is committed once";
  system.tracking().setDeferRealKeyFrame(false);
  // the next frames track on the committed keyframe's points
  trackFrames(system, sc, i, std::min(i + 5, 90));
}

TEST(SlamE2E, ASynthesizedKeyFrameAddsNoPointsFromItsOwnDepth) {
  // an RGB-D keyframe makes map points from its own depth; a synthesized one must not (its image is
  // interpolated and its depth warped): its points come only from triangulation with real keyframes
  auto newestKeyFramePoints = [](bool synthetic, bool& synthesizedKeyFrame) {
    Scenario sc = slowPan(90);
    Settings s = settingsFor(sc);
    SystemOptions o;
    o.sequential = true;
    System system(s, o);
    Trajectory gt = sc.groundTruth();
    int i = 10;
    trackFrames(system, sc, 0, i);
    bool made = false;
    for (; i < 90 && !made; i += 3) {
      RenderedImage img = sc.renderFrame(i);
      FrameResult r = system.track(img.colour, img.depth, gt[i].timestamp + (synthetic ? 1e-3 : 0), synthetic);
      EXPECT_TRUE(r.tracked) << i;
      made = r.newKeyFrame;
    }
    EXPECT_TRUE(made) << "no frame became a keyframe";
    KeyFrame* newest = nullptr;
    for (KeyFrame* kf : system.map().keyFrames())
      if (!newest || kf->id > newest->id) newest = kf;
    synthesizedKeyFrame = newest && newest->synthetic;
    int own = 0;  // points this keyframe made alone (one observation: itself)
    for (const MapPoint* mp : system.map().mapPoints())
      if (!mp->bad && mp->reference == newest && mp->observations.size() == 1) ++own;
    return own;
  };
  bool synthesizedKf = false;
  const int realOwn = newestKeyFramePoints(false, synthesizedKf);
  EXPECT_FALSE(synthesizedKf);
  EXPECT_GT(realOwn, 20) << "a real RGB-D keyframe should unproject new points";
  const int synthOwn = newestKeyFramePoints(true, synthesizedKf);
  EXPECT_TRUE(synthesizedKf);
  EXPECT_EQ(synthOwn, 0);
}

TEST(SlamE2E, TheReferenceFallbackTracksMoreSuddenJumps) {
  // A frame that jumps away from the constant-velocity prediction (a turn that starts suddenly,
  // blurred by its own speed) fails the motion model and falls back to matching the reference
  // keyframe by descriptor. ORB-SLAM2's way (ratio 0.7, pose optimized from the last frame's) loses
  // many of them; the retry with ratio 0.8 must track more, PnP on the matches more still, and
  // every pose they give must be about as good as the ones the strict way gives. Matching through
  // the vocabulary's direct index (ORB-SLAM2's SearchByBoW, `--fallback orbslam2`) tracks fewer:
  // the blurred descriptors fall under other nodes (measured: 4 and 7 of 12 with and without the
  // sturdy options, against 9 for the whole-frame search).
  Scenario sc = slowPan(45, 640, 480);
  Settings s = settingsFor(sc);
  Trajectory gt = sc.groundTruth();
  const int base = 40;  // past the first 30 frames, where ORB-SLAM2's rules ask for 50 inliers
  struct Outcome {
    int tracked = 0, retried = 0, pnp = 0, rescued = 0;
    double worstDeg = 0.0;
  };
  auto jumps = [&](float retryRatio, bool pnp, bool atOnce, bool byWords = false) {
    SystemOptions o;
    o.sequential = true;
    o.tracking.frame.referenceRetryRatio = retryRatio;
    o.tracking.frame.referencePnP = pnp;
    o.tracking.relocalizer.relocalizeAtOnce = atOnce;
    if (byWords) {
      o.vocabulary = shippedVocabulary();
      o.tracking.frame.referenceByWords = true;
    }
    System system(s, o);
    trackFrames(system, sc, 0, base);
    system.tracking().setAllowReset(false);  // a lost jump must not reset the map
    const Tracking::Snapshot snap = system.tracking().snapshot();
    const SE3 lastCw = *system.tracking().lastPose();
    Outcome out;
    for (int k = 0; k < 12; ++k) {
      system.tracking().restore(snap);
      // jumps of 0.10 .. 0.43 rad (yaw with some roll) from the last frame's pose
      const double a = 0.10 + 0.06 * k;
      const Eigen::Vector3d axis = Eigen::Vector3d(0.0, k % 2 ? 1.0 : -1.0, k % 4 < 2 ? 0.35 : -0.35).normalized();
      const SE3 T_wc = sc.poseAt(base - 1) * SE3(expSO3(a * axis), Eigen::Vector3d::Zero());
      RenderedImage img = sc.renderPose(T_wc);
      // the blur of a fast turn (a horizontal box of 19 px) and noise
      cv::Mat blurred, noise(img.colour.size(), img.colour.type());
      cv::blur(img.colour, blurred, cv::Size(19, 1));
      cv::RNG rng(k + 1);
      rng.fill(noise, cv::RNG::NORMAL, 0, 2);
      blurred += noise;
      FrameResult r = system.track(blurred, img.depth, gt[base].timestamp);
      if (!r.tracked) continue;
      ++out.tracked;
      out.retried += r.referenceRetry;
      out.pnp += r.referencePnP;
      out.rescued += r.rescued;
      // the estimated motion from the last frame against the true one: identity when right
      const SE3 err = ((*r.T_cw) * lastCw.inverse()) * (T_wc.inverse() * sc.poseAt(base - 1)).inverse();
      out.worstDeg = std::max(out.worstDeg, rotationAngle(err.R) * 180.0 / M_PI);
    }
    std::printf("ratio retry %.1f, PnP %s, relocalization at once %s, by words %s: %d of 12 jumps tracked (%d retried, "
                "%d by PnP, %d rescued), worst rotation error %.2f deg\n",
                retryRatio, pnp ? "yes" : "no", atOnce ? "yes" : "no", byWords ? "yes" : "no", out.tracked, out.retried,
                out.pnp, out.rescued, out.worstDeg);
    return out;
  };
  const Outcome strict = jumps(0.7f, false, false), retry = jumps(0.8f, false, false), both = jumps(0.8f, true, false),
                all = jumps(0.8f, true, true);
  EXPECT_GT(retry.tracked, strict.tracked);
  EXPECT_GE(retry.retried, 1);
  EXPECT_GT(both.tracked, retry.tracked);
  EXPECT_GE(both.pnp, 1);
  // blurred frames are tracked less exactly (the strict way: up to 1.2 deg); none may be far off
  EXPECT_LT(strict.worstDeg, 3.0);
  EXPECT_LT(retry.worstDeg, 3.0);
  EXPECT_LT(both.worstDeg, 3.0);
  // relocalization at once only adds (here every keyframe sees what the reference keyframe sees)
  EXPECT_GE(all.tracked, both.tracked);
  EXPECT_LT(all.worstDeg, 3.0);
  // matching by words: fewer jumps than the whole-frame search, with or without the sturdy options
  const Outcome words = jumps(0.8f, true, true, true);
  EXPECT_LT(words.tracked, all.tracked);
  EXPECT_LT(words.worstDeg, 3.0);
}

TEST(SlamE2E, AFrameThatTurnedBackIsRelocalizedAtOnce) {
  // After a pan of about 2 rad the camera snaps back to where it looked 70 frames ago: the motion
  // model and the reference keyframe (a recent one) cannot see it, an early keyframe can. ORB-SLAM2
  // loses the frame (and relocalizes from the next one); relocalizeAtOnce tracks it.
  ScenarioOptions so;
  so.frames = 85;
  so.rate = 0.03;
  so.seed = 3;
  Scenario sc(ScenarioKind::SlowPan, so);
  Settings s = settingsFor(sc);
  Trajectory gt = sc.groundTruth();
  const int base = 80;
  const int back = 10;
  auto turnBack = [&](bool atOnce) {
    SystemOptions o;
    o.sequential = true;
    o.tracking.relocalizer.relocalizeAtOnce = atOnce;
    System system(s, o);
    trackFrames(system, sc, 0, base);
    const SE3 lastCw = *system.tracking().lastPose();
    const SE3 T_wc = sc.poseAt(back);
    RenderedImage img = sc.renderPose(T_wc);
    FrameResult r = system.track(img.colour, img.depth, gt[base].timestamp);
    if (r.tracked) {
      const SE3 err = ((*r.T_cw) * lastCw.inverse()) * (T_wc.inverse() * sc.poseAt(base - 1)).inverse();
      std::printf("relocalization at once %s: tracked, rotation error %.3f deg, %d inliers\n", atOnce ? "yes" : "no",
                  rotationAngle(err.R) * 180.0 / M_PI, r.inliers);
      EXPECT_LT(rotationAngle(err.R) * 180.0 / M_PI, 1.0);
    }
    return r;
  };
  const double turn = rotationAngle(sc.poseAt(base - 1).R.transpose() * sc.poseAt(back).R);
  EXPECT_GT(turn, 0.8) << "the turn back should be large";
  const FrameResult orb = turnBack(false), once = turnBack(true);
  EXPECT_FALSE(orb.tracked);
  EXPECT_TRUE(once.tracked);
  EXPECT_TRUE(once.rescued);
}

TEST(SlamE2E, SynthesizedKeyFramesThatAreOffPullTheMapLessAtALowWeight) {
  // Every second frame a synthesized frame is tracked whose image is the real one shifted by 4 px
  // (an interpolation error), at the time of the next real frame minus 1 ms. Its keypoints are
  // off, so as keyframes they pull the real keyframes in local bundle adjustment; at the default
  // weight of 1/4 (of a real observation's information) they pull them less than at full weight.
  auto ate = [](double weight, int& synthesizedKeyFrames) {
    ScenarioOptions so;  // spin's bursts at 0.05 rad/frame, sharp: keyframes every few frames
    so.frames = 120;
    so.width = 320;
    so.height = 240;
    so.rate = 0.05;
    so.seed = 3;
    Scenario sc(ScenarioKind::Spin, so);
    Settings s = settingsFor(sc);
    SystemOptions o;
    o.sequential = true;
    o.mapping.synthesizedObservationWeight = weight;
    System system(s, o);
    const Trajectory gt = sc.groundTruth();
    synthesizedKeyFrames = 0;
    for (int i = 0; i < sc.frames(); ++i) {
      RenderedImage img = sc.renderFrame(i);
      if (i >= 10 && i % 2 == 0) {
        RenderedImage next = sc.renderFrame(i);
        cv::Mat shifted, shiftedDepth;
        const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, 4, 0, 1, 0);
        cv::warpAffine(next.colour, shifted, M, next.colour.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
        cv::warpAffine(next.depth, shiftedDepth, M, next.depth.size(), cv::INTER_NEAREST, cv::BORDER_REPLICATE);
        FrameResult r = system.track(shifted, shiftedDepth, gt[i].timestamp - 1e-3, /*synthetic=*/true);
        synthesizedKeyFrames += r.newKeyFrame;
      }
      system.track(img.colour, img.depth, gt[i].timestamp);
    }
    system.finish();
    return computeAte(gt, system.trajectory(), AlignMode::Se3).stats.rmse;
  };
  int kfFull = 0, kfLow = 0;
  const double full = ate(1.0, kfFull);
  const double low = ate(0.25, kfLow);
  std::printf("shifted synthesized keyframes (%d / %d): ATE at full weight %.4f m, at weight 0.25 %.4f m\n", kfFull,
              kfLow, full, low);
  ASSERT_GE(kfFull, 3) << "the test needs synthesized keyframes";
  EXPECT_LT(low, 0.85 * full);  // measured 0.0087 vs 0.0127 m; equal when the weight is ignored
}

TEST(SlamE2E, AKidnappedCameraIsFoundAgainThroughThePlaceIndex) {
  // A pan of about 1.8 rad, then 10 black frames (the camera is carried off), then the camera is
  // back where it started, 80 frames earlier. Relocalization searches the whole map through the
  // place index (the shipped vocabulary): the first frame back is relocalized, against a keyframe
  // of the start, with no reset, and the poses after it agree with those of the start.
  auto vocabulary = shippedVocabulary();
  ASSERT_TRUE(vocabulary) << "models/" << kShippedVocabulary << " not found";
  ScenarioOptions so;
  so.frames = 90;
  so.rate = 0.03;
  so.seed = 3;
  so.width = 320;
  so.height = 240;
  Scenario sc(ScenarioKind::SlowPan, so);
  const Settings s = settingsFor(sc);
  const Trajectory gt = sc.groundTruth();
  const double dt = gt[1].timestamp - gt[0].timestamp;
  const int before = 80, black = 10, after = 15;
  SystemOptions o;
  o.sequential = true;
  o.vocabulary = vocabulary;
  System system(s, o);
  std::vector<SE3> startPose;  // T_cw estimated for frames 0 .. after-1
  for (int i = 0; i < before; ++i) {
    RenderedImage img = sc.renderFrame(i);
    const FrameResult r = system.track(img.colour, img.depth, gt[i].timestamp);
    ASSERT_TRUE(r.tracked) << i;
    if (i < after) startPose.push_back(*r.T_cw);
  }
  EXPECT_GT(rotationAngle(sc.poseAt(before - 1).R.transpose() * sc.poseAt(0).R), 1.5) << "the pan should be wide";
  double t = gt[before - 1].timestamp;
  RenderedImage first = sc.renderFrame(0);
  for (int k = 0; k < black; ++k) {
    const FrameResult r = system.track(cv::Mat::zeros(first.colour.size(), first.colour.type()),
                                       cv::Mat::zeros(first.depth.size(), first.depth.type()), t += dt);
    EXPECT_FALSE(r.tracked) << "black frame " << k;
    EXPECT_FALSE(r.reset) << "black frame " << k;
  }
  for (int i = 0; i < after; ++i) {
    RenderedImage img = sc.renderFrame(i);
    const FrameResult r = system.track(img.colour, img.depth, t += dt);
    ASSERT_TRUE(r.tracked) << "frame " << i << " after the blackout";
    EXPECT_FALSE(r.reset);
    if (i == 0) {
      EXPECT_TRUE(r.relocalized);
      EXPECT_TRUE(r.placeRelocalized);
      EXPECT_GE(r.placeCandidates, 1);
    }
    const SE3 err = (*r.T_cw) * startPose[i].inverse();
    EXPECT_LT(err.t.norm(), 0.02) << i;
    EXPECT_LT(rotationAngle(err.R) * 180.0 / M_PI, 0.5) << i;
  }
}

namespace {

// A monocular drive through the street scenario (620x188, noise 1), sequential, with the shipped
// vocabulary; loop closing on or off.
struct StreetRun {
  Trajectory groundTruth, estimate;
  LoopClosingStats loops;
  std::size_t tracked = 0;
  double pathMetres = 0;
};

// repeatFacades: ScenarioOptions::repeatFacades; loop: loop closing's options (enabled is set
// from loopClosing)
StreetRun driveStreets(int frames, std::uint64_t seed, bool loopClosing,
                       const std::shared_ptr<const Vocabulary>& vocabulary, double repeatFacades = 0,
                       LoopClosingOptions loop = {}) {
  ScenarioOptions so;
  so.frames = frames;
  so.repeatFacades = repeatFacades;
  so.width = 620;
  so.height = 188;
  so.noiseSigma = 1.0;
  so.seed = seed;
  Scenario sc(ScenarioKind::StreetTurns, so);
  SystemOptions o;
  o.rgbd = false;
  o.sequential = true;
  o.vocabulary = vocabulary;
  o.loop = loop;
  o.loop.enabled = loopClosing;
  System system(settingsFor(sc), o);
  StreetRun run;
  run.groundTruth = sc.groundTruth();
  for (int i = 0; i < sc.frames(); ++i) {
    RenderedImage img = sc.renderFrame(i);
    run.tracked += system.track(img.colour, cv::Mat(), run.groundTruth[i].timestamp).tracked;
  }
  system.finish();
  run.estimate = system.trajectory();
  run.loops = system.loopStats();
  run.pathMetres = pathLength(sc);
  return run;
}

}  // namespace

TEST(SlamE2E, AMonocularLapAroundTheBlockClosesItsLoopAndHalvesTheError) {
  // The street scenario's lap returns to its start after 400 frames (360 m, four fast 90-degree
  // corners). Monocular odometry drifts in position and scale over the lap; when the camera is back
  // on the first street, loop closing finds the first keyframes through the place index, and the
  // correction (Sim3, essential graph, global bundle adjustment) halves the ATE at least. Measured
  // (seed 1): 2.91 m without, 0.28 m with; see docs/measurements.md "Loop closing".
  auto vocabulary = shippedVocabulary();
  ASSERT_TRUE(vocabulary) << "models/" << kShippedVocabulary << " not found";
  const StreetRun without = driveStreets(400, 1, false, vocabulary);
  const StreetRun with = driveStreets(400, 1, true, vocabulary);
  EXPECT_TRUE(without.loops.loops.empty());
  ASSERT_FALSE(with.loops.loops.empty()) << "no loop closed";
  const LoopRecord& loop = with.loops.loops.front();
  EXPECT_GT(loop.timestamp, 35.0) << "closed before the camera came back";
  EXPECT_LT(loop.loopTimestamp, 3.0) << "closed with a keyframe that is not at the start";
  EXPECT_GE(with.loops.globalBundleAdjustments, 1u);
  EXPECT_GE(with.tracked, 390u);
  const double ateWithout = computeAte(without.groundTruth, without.estimate, AlignMode::Sim3).stats.rmse;
  const double ateWith = computeAte(with.groundTruth, with.estimate, AlignMode::Sim3).stats.rmse;
  EXPECT_LT(ateWith, 0.5 * ateWithout) << "ATE with loop closing " << ateWith << " m, without " << ateWithout << " m";
  EXPECT_LT(ateWith, 0.6) << "ATE with loop closing " << ateWith << " m (measured 0.28 m)";
}

TEST(SlamE2E, ADriveThatNeverComesBackClosesNoLoop) {
  // The first three sides of the block (280 frames): streets whose facades share one bank of 16
  // textures, no place seen twice. Every candidate the place index offers must fail the geometry.
  auto vocabulary = shippedVocabulary();
  ASSERT_TRUE(vocabulary) << "models/" << kShippedVocabulary << " not found";
  const StreetRun run = driveStreets(280, 2, true, vocabulary);
  EXPECT_GT(run.loops.keyFramesChecked, 50u);
  EXPECT_TRUE(run.loops.loops.empty()) << run.loops.loops.size() << " false loop(s), the first between keyframes at "
                                       << run.loops.loops.front().timestamp << " s and "
                                       << run.loops.loops.front().loopTimestamp << " s";
}

TEST(SlamE2E, TheSameFacadesInAnotherPlaceCloseNoFalseLoop) {
  // The buildings within 30 m of the start reappear, turned half way round, along the third street
  // (ScenarioOptions::repeatFacades): driving it, the camera sees the start's facades, in the same
  // order, 77 m away and heading the other way. Without the plausibility checks that fools every
  // appearance and geometry test (measured: two loops with corrections of 138 and 120 degrees
  // before the camera is back); with them the lap closes only its true loop, with the start.
  auto vocabulary = shippedVocabulary();
  ASSERT_TRUE(vocabulary) << "models/" << kShippedVocabulary << " not found";
  LoopClosingOptions unchecked;
  unchecked.maxCorrectionDeg = 180;
  unchecked.maxCandidateTurnDeg = 180;
  const StreetRun fooled = driveStreets(240, 2, true, vocabulary, 30.0, unchecked);
  ASSERT_FALSE(fooled.loops.loops.empty()) << "the repeated facades no longer look like the start: the test proves nothing";
  EXPECT_GT(fooled.loops.loops.front().correctionDeg, 90.0);

  const StreetRun run = driveStreets(400, 2, true, vocabulary, 30.0);
  ASSERT_FALSE(run.loops.loops.empty()) << "the true loop did not close";
  for (const LoopRecord& loop : run.loops.loops) {
    EXPECT_GT(loop.timestamp, 35.0) << "a loop closed at " << loop.timestamp << " s, before the camera came back";
    EXPECT_LT(loop.loopTimestamp, 3.0) << "a loop with a keyframe at " << loop.loopTimestamp << " s, not at the start";
    EXPECT_LT(loop.correctionDeg, 10.0);
  }
  EXPECT_GE(run.tracked, 390u);
  // measured 0.24 m (Sim3), 2.29 m with only the correction check (the true loop's candidates lost
  // to the copies' before the geometry)
  const double ate = computeAte(run.groundTruth, run.estimate, AlignMode::Sim3).stats.rmse;
  EXPECT_LT(ate, 0.6) << "ATE rmse " << ate << " m";
}

TEST(SlamE2E, ThreadedLoopClosingCorrectsAnRgbdRoomLap) {
  // The robot's lap (pioneer, 430 frames) in a room three times the default size, RGB-D, local
  // mapping and loop closing on their own threads (`make test-tsan TSAN_TESTS=...` runs it under TSan): the
  // return to the start closes a loop whose correction and global bundle adjustment reach the
  // map while tracking goes on, and tracking follows the corrected map without a loss. Frames are
  // paced by local mapping (unpaced, tracking outruns it and the keyframes of the return, hence
  // the loop, vary from run to run).
  auto vocabulary = shippedVocabulary();
  ASSERT_TRUE(vocabulary) << "models/" << kShippedVocabulary << " not found";
  ScenarioOptions so;
  so.roomScale = 3.0;
  so.noiseSigma = 2.0;
  so.seed = 2;
  Scenario sc(ScenarioKind::Pioneer, so);
  SystemOptions o;
  o.sequential = false;
  o.vocabulary = vocabulary;
  System system(settingsFor(sc), o);
  const Trajectory gt = sc.groundTruth();
  std::size_t tracked = 0;
  for (int i = 0; i < sc.frames(); ++i) {
    RenderedImage img = sc.renderFrame(i);
    tracked += system.track(img.colour, img.depth, gt[i].timestamp).tracked;
    system.waitForLocalMapping();  // paced (a live camera gives mapping its time); loop closing runs on
  }
  system.finish();
  const LoopClosingStats loops = system.loopStats();
  EXPECT_EQ(tracked, static_cast<std::size_t>(sc.frames()));
  ASSERT_FALSE(loops.loops.empty()) << "no loop closed";
  EXPECT_LT(loops.loops.front().loopTimestamp - gt.front().timestamp, 3.0) << "not a loop with the start";
  EXPECT_EQ(loops.globalBundleAdjustments + loops.globalBundleAborted, loops.loops.size());
  // Measured 0.0118 m (0.0035 m without loop closing, 0.0028 m sequential): the lap ends with a
  // turn on the spot at 0.10 rad/frame that stops at once, and the first frame at rest, tracked
  // while the global BA is still solving, lands 10 cm off (the motion model predicts the turn, 56
  // inliers pass); the 5 frames after it follow. Sequential runs apply the BA first and track it.
  const double ate = computeAte(gt, system.trajectory(), AlignMode::Se3).stats.rmse;
  EXPECT_LT(ate, 0.02) << "ATE rmse " << ate << " m";
}

TEST(SlamE2E, AnRgbdRoomLoopWithKinectLikeDepthClosesAndHalvesTheError) {
  // The handheld spin for 600 frames (320x240, sequential): the camera turns round the room almost
  // three times (1000 degrees in 20 s, the first full turn 4.5 s in), with a Kinect v1's depth errors
  // (`synth --depth-noise 0.0014 --depth-distortion 0.004`, so the map is a sensor's, not exact).
  // Without loop closing each return to a wall maps it again a little off (with exact depth too);
  // with it the first return closes a loop with the first keyframes, the global bundle adjustment
  // straightens the map, and the later turns track that map. Measured 2026-12-18 through
  // `run` at 320x240, seeds 1-4: 0.0104 / 0.0098 / 0.0068 / 0.0086 m with, 0.0247 / 0.0365 / 0.0233 /
  // 0.0420 m without (at 640x480 see docs/measurements.md "Loop closing"); this test, in memory
  // (no PNG rounding of the depth), seed 2: 0.0130 m with, 0.0532 m without.
  auto vocabulary = shippedVocabulary();
  ASSERT_TRUE(vocabulary) << "models/" << kShippedVocabulary << " not found";
  ScenarioOptions so;
  so.frames = 600;
  so.width = 320;
  so.height = 240;
  so.noiseSigma = 2.0;
  so.depthNoise = 0.0014;
  so.depthDistortion = 0.004;
  so.seed = 2;
  Scenario sc(ScenarioKind::Spin, so);
  const Trajectory gt = sc.groundTruth();
  auto runWith = [&](bool loopClosing, LoopClosingStats* stats) {
    SystemOptions o;
    o.sequential = true;
    o.vocabulary = vocabulary;
    o.loop.enabled = loopClosing;
    System system(settingsFor(sc), o);
    SCOPED_TRACE(loopClosing ? "with loop closing" : "without loop closing");
    trackFrames(system, sc, 0, sc.frames());  // every frame tracked
    system.finish();
    *stats = system.loopStats();
    return computeAte(gt, system.trajectory(), AlignMode::Se3).stats.rmse;
  };
  LoopClosingStats with, without;
  const double ateWith = runWith(true, &with), ateWithout = runWith(false, &without);
  std::printf("  ATE %.4f m with loop closing (%zu loops), %.4f m without\n", ateWith, with.loops.size(), ateWithout);
  EXPECT_TRUE(without.loops.empty());
  ASSERT_FALSE(with.loops.empty()) << "no loop closed";
  for (const LoopRecord& loop : with.loops) {
    // a whole turn (4.5 s at the least) lies between the two keyframes of a true loop
    EXPECT_GT(loop.timestamp - loop.loopTimestamp, 3.0) << "a loop between keyframes at " << loop.timestamp
                                                         << " s and " << loop.loopTimestamp << " s";
    EXPECT_LT(loop.correctionDeg, 10.0);
  }
  EXPECT_GE(with.globalBundleAdjustments, 1u);
  EXPECT_LT(ateWith, 0.5 * ateWithout) << "ATE with loop closing " << ateWith << " m, without " << ateWithout << " m";
}

TEST(SlamE2E, RevisitingARoomLapAfterLapKeepsTheMapBounded) {
  // Five laps of the robot's path (pioneer) at 320x240, RGB-D, with the shipped vocabulary: the
  // second lap closes a loop with the first, after which tracking follows the existing map and
  // keyframe culling removes what it adds, so the map stops growing (measured: 30, 43, 48, 49, 49
  // keyframes and 2487, 2968, 2937, 3007, 3007 points at the ends of laps 1-5, the same through lap
  // 8; without loop closing each lap maps the room again, 62 keyframes and 5000 points per 1000
  // frames: docs/measurements.md "Long runs"). Without keyframe culling the map keeps growing after
  // the loop, slowly (measured 2026-12-18: 30, 43, 48, 51, 52 keyframes), so the bound is tight: at
  // most 2 keyframes more than after lap 3. Sequential, so the counts are the same in every run.
  auto vocabulary = shippedVocabulary();
  ASSERT_TRUE(vocabulary) << "models/" << kShippedVocabulary << " not found";
  ScenarioOptions so;
  so.width = 320;
  so.height = 240;
  Scenario one(ScenarioKind::Pioneer, so);
  const int lap = one.frames();
  so.frames = 5 * lap;
  Scenario sc(ScenarioKind::Pioneer, so);
  SystemOptions o;
  o.sequential = true;
  o.vocabulary = vocabulary;
  System system(settingsFor(sc), o);
  std::size_t tracked = 0, keyFramesAfterThree = 0, pointsAfterThree = 0, mostKeyFrames = 0, mostPoints = 0;
  for (int i = 0; i < sc.frames(); ++i) {
    RenderedImage img = sc.renderFrame(i);
    tracked += system.track(img.colour, img.depth, sc.timeAt(i)).tracked;
    if ((i + 1) % lap == 0) std::printf("  lap %d: %zu keyframes, %zu points\n", (i + 1) / lap, system.numKeyFrames(), system.numMapPoints());
    if (i + 1 == 3 * lap) {
      keyFramesAfterThree = system.numKeyFrames();
      pointsAfterThree = system.numMapPoints();
    }
    if (i + 1 > 3 * lap) {
      mostKeyFrames = std::max(mostKeyFrames, system.numKeyFrames());
      mostPoints = std::max(mostPoints, system.numMapPoints());
    }
  }
  system.finish();
  EXPECT_EQ(tracked, static_cast<std::size_t>(sc.frames()));
  EXPECT_GE(system.loopStats().loops.size(), 1u) << "no loop closed";
  EXPECT_LE(mostKeyFrames, keyFramesAfterThree + 2) << "the map grows lap after lap";
  EXPECT_GT(system.mappingStats().keyFramesCulled, 0u) << "keyframe culling never ran";
  EXPECT_LE(mostPoints, pointsAfterThree + pointsAfterThree / 10) << "the map grows lap after lap";
}
