// The paper's contribution end to end: a sudden onset of fast yaw with motion blur, where the
// adaptive policy's retry through synthesized frames keeps tracking, and synthesized frames never
// reach the trajectory.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <thread>

#include <nlohmann/json.hpp>

#include "eval/ate.hpp"
#include "io/trajectory.hpp"
#include "synth/sequence_writer.hpp"
#include "test_support.hpp"

#include "slam/interpolating_tracker.hpp"
#include "slam_support.hpp"

using namespace interpslam;
using namespace interpslam::test;

namespace {

struct PolicyRun {
  std::size_t tracked = 0, lost = 0, resets = 0, synthesized = 0, retried = 0;
  Trajectory estimate;
};

// Makes a useless frame (flat grey): nothing in it can be tracked.
struct BrokenInterpolator : Interpolator {
  std::string name() const override { return "broken"; }
  InterpolationOutput interpolate(const InterpolationInput& in) override {
    return {cv::Mat(in.image0.size(), in.image0.type(), cv::Scalar::all(128)),
            in.depth0.empty() ? cv::Mat() : cv::Mat(in.depth0.size(), CV_32F, cv::Scalar(0))};
  }
};

// orbslam2Fallback: ORB-SLAM2's reference-keyframe fallback (run --fallback orbslam2) instead of ours
PolicyRun runPolicy(const Scenario& sc, InterpolationPolicy policy, bool broken = false, bool rgbd = true,
                    bool orbslam2Fallback = false) {
  Settings s = settingsFor(sc);
  SystemOptions so;
  so.rgbd = rgbd;
  so.sequential = true;
  if (orbslam2Fallback) useOrbSlam2Fallback(so.tracking);
  System sys(s, so);
  InterpolationConfig ic;
  ic.scheduler.policy = policy;
  ic.interpolator = "flow";
  InterpolatingTracker tracker(sys, ic, s.camera);
  if (broken) tracker.setInterpolator(std::make_unique<BrokenInterpolator>());
  Trajectory gt = sc.groundTruth();
  PolicyRun out;
  for (int i = 0; i < sc.frames(); ++i) {
    RenderedImage img = sc.renderFrame(i);
    RealFrameReport r = tracker.process(img.colour, rgbd ? img.depth : cv::Mat(), gt[i].timestamp);
    out.tracked += r.result.tracked;
    out.lost += r.result.state == TrackingState::Lost;
    out.resets += r.result.reset;
    out.synthesized += r.synthesizedTotal;
    out.retried += r.retried;
    for (const auto& f : r.syntheticResults) EXPECT_TRUE(f.synthetic);
  }
  sys.finish();
  out.estimate = sys.trajectory();
  return out;
}

// ATE (SE3, or `align`) of each estimate over the frames both tracked.
std::pair<double, double> commonAte(const Trajectory& gt, const Trajectory& a, const Trajectory& b,
                                    AlignMode align = AlignMode::Se3) {
  auto key = [](double t) { return std::llround(t * 1e6); };
  std::set<long long> inB;
  for (const auto& p : b) inB.insert(key(p.timestamp));
  Trajectory ca, cb;
  std::set<long long> both;
  for (const auto& p : a)
    if (inB.count(key(p.timestamp))) {
      ca.push_back(p);
      both.insert(key(p.timestamp));
    }
  for (const auto& p : b)
    if (both.count(key(p.timestamp))) cb.push_back(p);
  return {computeAte(gt, ca, align).stats.rmse, computeAte(gt, cb, align).stats.rmse};
}

// How much the estimated monocular scale changed between two frame ranges: (ground-truth path /
// estimated path) over frames [a1, b1) divided by the same over [a0, b0); 1 for no scale drift.
double scaleChange(const Trajectory& gt, const Trajectory& est, int a0, int b0, int a1, int b1) {
  std::map<long long, Eigen::Vector3d> pos;
  for (const auto& p : est) pos[std::llround(p.timestamp * 1e6)] = p.T_wc.t;
  auto ratio = [&](int a, int b) {
    double g = 0, e = 0;
    for (int i = a + 1; i < b; ++i) {
      auto p = pos.find(std::llround(gt[i - 1].timestamp * 1e6)), q = pos.find(std::llround(gt[i].timestamp * 1e6));
      if (p == pos.end() || q == pos.end()) continue;
      g += (gt[i].T_wc.t - gt[i - 1].T_wc.t).norm();
      e += (q->second - p->second).norm();
    }
    return e > 0 ? g / e : 0.0;
  };
  return ratio(a1, b1) / ratio(a0, b0);
}

// `frames` frames of the blurred, noisy spin script from script frame `start`, 640x480.
Scenario spinPart(double start, int frames, double rate, std::uint64_t seed) {
  ScenarioOptions o;
  o.frames = frames;
  o.start = start;
  o.rate = rate;
  o.width = 640;
  o.height = 480;
  o.noiseSigma = 2.0;
  o.blurSamples = 5;
  o.seed = seed;
  return Scenario(ScenarioKind::Spin, o);
}

// `frames` frames of the plain spin script from script frame `start`, 320x240, 0.10 rad/frame, seed 2.
Scenario smallSpin(double start, int frames) {
  ScenarioOptions o;
  o.frames = frames;
  o.start = start;
  o.width = 320;
  o.height = 240;
  o.rate = 0.10;
  o.seed = 2;
  return Scenario(ScenarioKind::Spin, o);
}

// An RGB-D system run sequentially on a scenario's settings, and the adaptive policy's tracker on
// it with the given scheduler options (their policy set to adaptive).
struct AdaptiveRig {
  AdaptiveRig(const Scenario& sc, const SchedulerOptions& scheduler)
      : settings(settingsFor(sc)), system(settings, systemOptions()), tracker(system, config(scheduler), settings.camera) {}
  static SystemOptions systemOptions() {
    SystemOptions so;
    so.rgbd = true;
    so.sequential = true;
    return so;
  }
  static InterpolationConfig config(const SchedulerOptions& scheduler) {
    InterpolationConfig ic;
    ic.scheduler = scheduler;
    ic.scheduler.policy = InterpolationPolicy::Adaptive;
    return ic;
  }
  Settings settings;
  System system;
  InterpolatingTracker tracker;
};

}  // namespace

TEST(InterpolationSlam, PioneerTurnOnTheSpotAdaptiveBeatsOff) {
  // the robot drives, stops, turns 90 degrees on the spot at 0.12 rad/frame (abrupt start at frame
  // 90, motion blur and noise) and drives on: the baseline loses track at the onset and comes back
  // (a reset) in a map that is turned against the old one; adaptive tracks through the turn
  ScenarioOptions o;
  o.frames = 200;
  o.rate = 0.12;
  o.width = 640;
  o.height = 480;
  o.noiseSigma = 1.0;
  o.blurSamples = 3;
  o.seed = 1;
  Scenario sc(ScenarioKind::Pioneer, o);
  PolicyRun off = runPolicy(sc, InterpolationPolicy::Off);
  PolicyRun adaptive = runPolicy(sc, InterpolationPolicy::Adaptive);
  EXPECT_GE(adaptive.tracked, static_cast<std::size_t>(0.99 * sc.frames()))
      << "adaptive tracked " << adaptive.tracked << " of " << sc.frames();
  EXPECT_EQ(adaptive.lost, 0u);
  EXPECT_EQ(adaptive.resets, 0u);
  EXPECT_LT(off.tracked, adaptive.tracked) << "the baseline should lose track at the onset of the turn";
  const auto [ateOff, ateAdaptive] = commonAte(sc.groundTruth(), off.estimate, adaptive.estimate);
  std::printf("pioneer 200 frames, 0.12 rad/frame: off %zu tracked, %zu lost, %zu resets, ATE %.4f m; adaptive %zu tracked, ATE %.4f m "
              "(frames both tracked)\n",
              off.tracked, off.lost, off.resets, ateOff, adaptive.tracked, ateAdaptive);
  EXPECT_LE(ateAdaptive, 0.6 * ateOff) << "adaptive " << ateAdaptive << " m vs off " << ateOff << " m";
}

TEST(InterpolationSlam, AdaptiveRetryCarriesTrackingThroughASuddenOnset) {
  ScenarioOptions o;
  o.frames = 70;  // slow start, sudden onset of 0.12 rad/frame at frame 40
  o.width = 640;
  o.height = 480;
  o.rate = 0.12;
  o.noiseSigma = 2.0;
  o.blurSamples = 5;
  o.seed = 1;
  Scenario sc(ScenarioKind::Spin, o);
  PolicyRun off = runPolicy(sc, InterpolationPolicy::Off);
  PolicyRun adaptive = runPolicy(sc, InterpolationPolicy::Adaptive);
  std::printf("sudden onset 0.12 rad/frame: off %zu tracked, %zu lost, %zu resets; adaptive %zu tracked, %zu retried, "
              "%zu synthesized\n",
              off.tracked, off.lost, off.resets, adaptive.tracked, adaptive.retried, adaptive.synthesized);
  EXPECT_EQ(off.synthesized, 0u);
  EXPECT_GT(adaptive.synthesized, 0u);
  EXPECT_GT(adaptive.retried, 0u) << "the onset frame fails its planned attempt and is retried";
  // with ORB-SLAM2's fallback (our sturdier one rescues the onset frame for off too) the baseline
  // loses the onset and the retry is what saves it
  PolicyRun offOrb = runPolicy(sc, InterpolationPolicy::Off, false, true, /*orbslam2Fallback=*/true);
  PolicyRun adaptiveOrb = runPolicy(sc, InterpolationPolicy::Adaptive, false, true, /*orbslam2Fallback=*/true);
  std::printf("with ORB-SLAM2's fallback: off %zu tracked, %zu lost, %zu resets; adaptive %zu tracked, %zu retried\n",
              offOrb.tracked, offOrb.lost, offOrb.resets, adaptiveOrb.tracked, adaptiveOrb.retried);
  EXPECT_LT(offOrb.tracked, adaptiveOrb.tracked);
  EXPECT_EQ(adaptiveOrb.lost, 0u);
  EXPECT_GT(adaptiveOrb.retried, 0u);
  EXPECT_GE(adaptive.tracked, static_cast<std::size_t>(0.99 * sc.frames()))
      << "adaptive tracked " << adaptive.tracked << " of " << sc.frames() << " (off: " << off.tracked << ")";
  EXPECT_EQ(adaptive.lost, 0u);
  EXPECT_GE(adaptive.tracked, off.tracked);
  // only real frames, in time order, in the trajectory
  EXPECT_EQ(adaptive.estimate.size(), adaptive.tracked);
  Trajectory gt = sc.groundTruth();
  for (const auto& p : adaptive.estimate) {
    bool real = false;
    for (const auto& g : gt) real |= std::abs(g.timestamp - p.timestamp) < 1e-9;
    EXPECT_TRUE(real) << p.timestamp;
  }
}

TEST(InterpolationSlam, SpinBurstsAdaptiveBeatsOff) {
  // the handheld bursts of spin (150 frames: slow, a sudden onset of 0.10 rad/frame at frame 40, a
  // ramped stop, slow, the ramped onset at 111), motion blur and noise, two scenes: adaptive tracks
  // every frame and its ATE is at most 0.6 of the baseline's, summed over the scenes
  double sumOff = 0, sumAdaptive = 0;
  for (std::uint64_t seed : {1, 2}) {
    ScenarioOptions o;
    o.frames = 150;
    o.width = 640;
    o.height = 480;
    o.rate = 0.10;
    o.noiseSigma = 2.0;
    o.blurSamples = 5;
    o.seed = seed;
    Scenario sc(ScenarioKind::Spin, o);
    PolicyRun off = runPolicy(sc, InterpolationPolicy::Off);
    PolicyRun adaptive = runPolicy(sc, InterpolationPolicy::Adaptive);
    EXPECT_GE(adaptive.tracked, static_cast<std::size_t>(0.99 * sc.frames())) << "seed " << seed;
    EXPECT_EQ(adaptive.resets, 0u) << "seed " << seed;
    const auto [ateOff, ateAdaptive] = commonAte(sc.groundTruth(), off.estimate, adaptive.estimate);
    std::printf("spin 150 frames, 0.10 rad/frame, seed %llu: off %zu tracked, ATE %.4f m; adaptive %zu tracked, ATE %.4f m\n",
                static_cast<unsigned long long>(seed), off.tracked, ateOff, adaptive.tracked, ateAdaptive);
    sumOff += ateOff;
    sumAdaptive += ateAdaptive;
  }
  EXPECT_LE(sumAdaptive, 0.6 * sumOff) << "adaptive " << sumAdaptive << " m vs off " << sumOff << " m (sums)";
}

TEST(InterpolationSlam, SustainedBurstAdaptiveTracksThroughAndBeatsOff) {
  // spin --burst-frames 40 --rate 0.15 --texture plain: a painted room, 40 slow frames, then 40
  // frames at 0.15 rad/frame from a sudden onset (344 degrees: the camera turns into parts of the
  // room it has never seen), then 40 at 0.045; a 3-sample exposure blur over a third of the frame
  // interval and noise of 2 grey levels. Adaptive tracks every frame with no reset, and either the
  // baseline loses 5% of the frames (through the PNG files it loses 21 in the burst) or adaptive's
  // ATE is at most 0.7 x the baseline's (in memory: 120/120 tracked, 0.0325 vs 0.0098 m)
  ScenarioOptions o;
  o.burstFrames = 40;
  o.rate = 0.15;
  o.texture = TextureStyle::Plain;
  o.frames = 120;
  o.blurSamples = 3;
  o.exposure = 1.0 / 3.0;
  o.noiseSigma = 2.0;
  o.seed = 1;
  Scenario sc(ScenarioKind::Spin, o);
  PolicyRun off = runPolicy(sc, InterpolationPolicy::Off);
  PolicyRun adaptive = runPolicy(sc, InterpolationPolicy::Adaptive);
  const auto [ateOff, ateAdaptive] = commonAte(sc.groundTruth(), off.estimate, adaptive.estimate);
  std::printf("sustained burst 0.15 rad/frame, plain room: off %zu tracked, %zu lost, %zu resets, ATE %.4f m; "
              "adaptive %zu tracked, %zu lost, %zu resets, %zu synthesized, ATE %.4f m (frames both tracked)\n",
              off.tracked, off.lost, off.resets, ateOff, adaptive.tracked, adaptive.lost, adaptive.resets,
              adaptive.synthesized, ateAdaptive);
  EXPECT_GE(adaptive.tracked, static_cast<std::size_t>(0.99 * sc.frames()));
  EXPECT_EQ(adaptive.lost, 0u);
  EXPECT_EQ(adaptive.resets, 0u);
  EXPECT_GT(adaptive.synthesized, 40u) << "the burst is carried by synthesized frames";
  EXPECT_TRUE(off.tracked <= static_cast<std::size_t>(0.95 * sc.frames()) || ateAdaptive <= 0.7 * ateOff)
      << "off " << off.tracked << " tracked, ATE " << ateOff << " m; adaptive ATE " << ateAdaptive << " m";
}

TEST(InterpolationSlam, SustainedBurstInAWideRoomKeepsTheMapGrowing) {
  // The same kind of burst (40 frames at 0.10 rad/frame, 230 degrees, plain textures, blur, noise)
  // in a room twice as wide (--room-scale 2: most walls beyond ThDepth, 3.1 m), through the PNG
  // files and `run --sequential`. With ORB-SLAM2's RGB-D keyframe rules (--far-points no) a keyframe
  // adds about 100 points there and keyframes stop while the reference keyframe's points are young,
  // so the map falls behind the turn and every policy is lost 15-30 frames into the burst (measured:
  // off lost from frame 69, adaptive from 53, 79/110 each, a reset). With the far points both track
  // every frame and adaptive's ATE is below off's (measured 0.0166 vs 0.0213 m).
  ScenarioOptions o;
  o.burstFrames = 40;
  o.rate = 0.10;
  o.texture = TextureStyle::Plain;
  o.roomScale = 2.0;
  o.frames = 110;
  o.blurSamples = 3;
  o.exposure = 1.0 / 3.0;
  o.noiseSigma = 2.0;
  o.seed = 1;
  Scenario sc(ScenarioKind::Spin, o);
  TempDir dir("wide-room");
  writeSequence(sc, dir / "seq", SequenceLayout::Tum);
  struct Run {
    int tracked = 0, resets = 0;
    double ate = 0;
  };
  auto run = [&](const std::string& policy, const std::string& farPoints) {
    const std::filesystem::path out = dir / (policy + "-" + farPoints);
    auto r = runCli("run --dataset '" + (dir / "seq").string() + "' --settings '" + (dir / "seq" / "settings.yaml").string() +
                    "' --out '" + out.string() + "' --sequential --quiet --interp " + policy + " --far-points " + farPoints);
    EXPECT_EQ(r.exitCode, 0) << r.output;
    const auto stats = nlohmann::json::parse(readText(out / "stats.json"));
    Run x;
    x.tracked = stats["tracked"].get<int>();
    x.resets = stats["resets"].get<int>();
    x.ate = computeAte(readTrajectory(dir / "seq" / "groundtruth.txt"), readTrajectory(out / "trajectory.txt"),
                       AlignMode::Se3)
                .stats.rmse;
    std::printf("wide room, burst 0.10 rad/frame, %s, far points %s: %d/%d tracked, %d resets, ATE %.4f m\n",
                policy.c_str(), farPoints.c_str(), x.tracked, sc.frames(), x.resets, x.ate);
    return x;
  };
  const Run off = run("off", "yes"), adaptive = run("adaptive", "yes"), orbslam2Rules = run("adaptive", "no");
  for (const Run& r : {off, adaptive}) {
    EXPECT_GE(r.tracked, static_cast<int>(0.99 * sc.frames()));
    EXPECT_EQ(r.resets, 0);
  }
  EXPECT_LE(adaptive.ate, off.ate);
  EXPECT_LE(orbslam2Rules.tracked, static_cast<int>(0.9 * sc.frames()))
      << "with ORB-SLAM2's rules the map falls behind the turn (the case the far points fix)";
}

TEST(InterpolationSlam, PaperBeatsOffOnARampedOnset) {
  // spin's second burst (script frames 95-155 at 0.15 rad/frame, blur, noise): slow, then the yaw
  // rate ramps up over 9 frames (frames 16-25 here), holds, and stops suddenly at frame 47. The
  // paper's trigger fires during the ramp, so its steps stay narrow where the baseline's widen:
  // frame-to-frame rotation error inside the burst, over three scenes, pooled
  const int first = 16, last = 46;
  double sumOff = 0, sumPaper = 0;
  int pairs = 0;
  for (std::uint64_t seed : {1, 2, 3}) {
    Scenario sc = spinPart(95, 60, 0.15, seed);
    PolicyRun off = runPolicy(sc, InterpolationPolicy::Off);
    PolicyRun paper = runPolicy(sc, InterpolationPolicy::Paper);
    EXPECT_GE(paper.tracked, off.tracked) << "seed " << seed;
    EXPECT_GT(paper.synthesized, 20u) << "seed " << seed;
    const Trajectory gt = sc.groundTruth();
    auto byIndex = [&](const Trajectory& est) {
      std::map<int, Eigen::Matrix3d> m;
      for (const auto& p : est) m[static_cast<int>(std::lround((p.timestamp - gt[0].timestamp) * sc.fps()))] = p.T_wc.R;
      return m;
    };
    auto eo = byIndex(off.estimate), ep = byIndex(paper.estimate);
    double so = 0, sp = 0;
    int n = 0;
    for (int i = first; i < last; ++i) {
      if (!eo.count(i) || !eo.count(i + 1) || !ep.count(i) || !ep.count(i + 1)) continue;
      const Eigen::Matrix3d rel = gt[i].T_wc.R.transpose() * gt[i + 1].T_wc.R;
      const double degOff = rotationAngle(rel.transpose() * eo[i].transpose() * eo[i + 1]) * 180 / M_PI;
      const double degPaper = rotationAngle(rel.transpose() * ep[i].transpose() * ep[i + 1]) * 180 / M_PI;
      so += degOff * degOff;
      sp += degPaper * degPaper;
      ++n;
    }
    std::printf("ramped onset, seed %llu: off %zu tracked, RPE rot %.3f deg; paper %zu tracked, %.3f deg (%d pairs)\n",
                static_cast<unsigned long long>(seed), off.tracked, std::sqrt(so / std::max(n, 1)), paper.tracked,
                std::sqrt(sp / std::max(n, 1)), n);
    sumOff += so;
    sumPaper += sp;
    pairs += n;
  }
  ASSERT_GE(pairs, 80) << "the burst should be tracked by both";
  const double rmsOff = std::sqrt(sumOff / pairs), rmsPaper = std::sqrt(sumPaper / pairs);
  std::printf("ramped onset, 3 seeds: RPE rot off %.3f deg, paper %.3f deg\n", rmsOff, rmsPaper);
  EXPECT_LE(rmsPaper, 0.95 * rmsOff) << "paper " << rmsPaper << " deg vs off " << rmsOff << " deg";
}

TEST(InterpolationSlam, EveryPolicyTracksTheSuddenTurnBack) {
  // spin script frames 140-199 at 0.10 rad/frame: a burst, then (frame 38 here) a sudden turn back
  // towards what the camera saw before it. The motion model fails there for every policy; with
  // ORB-SLAM2's fallback (the reference keyframe only, ratio 0.7, pose from the last frame's)
  // paper lost that frame on every seed and off reset on one. The sturdier fallback (ratio retry,
  // PnP, relocalization candidates at once) must track every frame, so paper >= off holds there.
  for (std::uint64_t seed : {1, 2, 3}) {
    Scenario sc = spinPart(140, 60, 0.10, seed);
    PolicyRun off = runPolicy(sc, InterpolationPolicy::Off);
    PolicyRun paper = runPolicy(sc, InterpolationPolicy::Paper);
    std::printf("sudden turn back, seed %llu: off %zu tracked, %zu resets; paper %zu tracked, %zu resets\n",
                static_cast<unsigned long long>(seed), off.tracked, off.resets, paper.tracked, paper.resets);
    EXPECT_EQ(off.tracked, 60u) << "seed " << seed;
    EXPECT_EQ(paper.tracked, 60u) << "seed " << seed;
    EXPECT_EQ(off.resets + paper.resets, 0u) << "seed " << seed;
    EXPECT_GT(paper.synthesized, 10u) << "seed " << seed;
  }
}

TEST(InterpolationSlam, SlowMotionSeldomInterpolates) {
  ScenarioOptions o;
  o.frames = 60;
  o.width = 320;
  o.height = 240;
  o.seed = 3;
  Scenario sc(ScenarioKind::SlowPan, o);
  PolicyRun off = runPolicy(sc, InterpolationPolicy::Off);
  PolicyRun adaptive = runPolicy(sc, InterpolationPolicy::Adaptive);
  EXPECT_EQ(adaptive.tracked, 60u);
  EXPECT_LE(adaptive.synthesized, 3u);
  // and the accuracy stays the baseline's (target: within 5 %)
  const auto [ateOff, ateAdaptive] = commonAte(sc.groundTruth(), off.estimate, adaptive.estimate);
  EXPECT_LE(ateAdaptive, 1.05 * ateOff) << "adaptive " << ateAdaptive << " m vs off " << ateOff << " m";
}

TEST(InterpolationSlam, AFailedSynthesizedFrameFallsBackToTheRealFrame) {
  // every synthesized frame fails to track (flat grey): each policy must still track the real
  // frames as off does. spin's first 60 frames at 0.05 rad/frame from frame 40, so that adaptive
  // (which never fires on slow motion) synthesizes and retries too
  ScenarioOptions o;
  o.frames = 60;
  o.width = 320;
  o.height = 240;
  o.rate = 0.05;
  o.seed = 2;
  Scenario sc(ScenarioKind::Spin, o);
  PolicyRun off = runPolicy(sc, InterpolationPolicy::Off);
  EXPECT_EQ(off.tracked, 60u);
  for (InterpolationPolicy p : {InterpolationPolicy::Paper, InterpolationPolicy::Always, InterpolationPolicy::Adaptive}) {
    PolicyRun r = runPolicy(sc, p, /*broken=*/true);
    std::printf("%s with a broken interpolator: %zu tracked, %zu synthesized, %zu retried\n", toString(p).c_str(), r.tracked,
                r.synthesized, r.retried);
    EXPECT_EQ(r.tracked, off.tracked) << toString(p);
    EXPECT_EQ(r.lost, 0u) << toString(p);
    EXPECT_EQ(r.resets, 0u) << toString(p);
    EXPECT_GT(r.synthesized, 10u) << toString(p) << ": the policy must have tried the interpolator";
    EXPECT_EQ(r.estimate.size(), off.estimate.size()) << toString(p);
  }
}

// A live camera (run --realtime): with SchedulerOptions::fitFrameInterval the plan is cut to the
// synthesized frames that fit in a frame interval at their measured cost. Here each costs more than
// the 30 Hz interval (the flow interpolator slowed by 40 ms), so where a burst plans 3 (0.10
// rad/frame, beta 0.03) only 1 is made; without it the plan stands.
TEST(InterpolationSlam, FittingTheFrameIntervalCutsThePlanOfASlowInterpolator) {
  struct SlowInterpolator : Interpolator {
    std::unique_ptr<Interpolator> inner = makeInterpolator("flow");
    std::string name() const override { return "slow flow"; }
    InterpolationOutput interpolate(const InterpolationInput& in) override {
      std::this_thread::sleep_for(std::chrono::milliseconds(40));
      return inner->interpolate(in);
    }
  };
  const Scenario sc = smallSpin(40, 40);
  Trajectory gt = sc.groundTruth();
  ASSERT_NEAR(gt[1].timestamp - gt[0].timestamp, 1.0 / 30, 1e-6);
  for (bool fit : {false, true}) {
    SchedulerOptions scheduler;
    scheduler.maxFrames = 4;
    scheduler.fitFrameInterval = fit;
    AdaptiveRig rig(sc, scheduler);
    InterpolatingTracker& tracker = rig.tracker;
    tracker.setInterpolator(std::make_unique<SlowInterpolator>());
    int cut = 0, planned3 = 0, tracked = 0, fastPlanned = 0;
    for (int i = 0; i < sc.frames(); ++i) {
      RenderedImage img = sc.renderFrame(i);
      RealFrameReport r = tracker.process(img.colour, img.depth, gt[i].timestamp);
      tracked += r.result.tracked;
      cut += r.planCut;
      if (r.thetaPredicted > 0.09) ++fastPlanned;
      if (r.attempts == 1 && r.synthesized == 3) ++planned3;
      if (fit && r.attempts == 1) {
        EXPECT_LE(r.synthesized, 1) << "frame " << i;
      }
    }
    rig.system.finish();
    std::printf("fit %d: %d tracked, %d frames predicted fast, %d plans cut, %d planned attempts of 3\n", fit, tracked,
                fastPlanned, cut, planned3);
    ASSERT_GE(fastPlanned, 10) << "the burst must be predicted fast";
    EXPECT_EQ(tracked, sc.frames());
    if (fit) {
      EXPECT_GE(cut, fastPlanned - 2);
      EXPECT_EQ(planned3, 0);
    } else {
      EXPECT_EQ(cut, 0);
      EXPECT_GE(planned3, fastPlanned / 2);
    }
  }
}

// SchedulerOptions::retrackOnset: where a turn begins within a frame interval the motion model
// predicts too little rotation to plan a synthesized frame; the real frame, tracked directly,
// turned by more than beta, and is tracked again through the frames adaptive plans for that
// rotation (their hint the rotation just tracked). Off by default.
TEST(InterpolationSlam, RetrackingAnOnsetTracksItAgainThroughSynthesizedFrames) {
  const Scenario sc = smallSpin(100, 50);  // spin's ramped onset
  Trajectory gt = sc.groundTruth();
  for (bool retrack : {false, true}) {
    SchedulerOptions scheduler;
    scheduler.retrackOnset = retrack;
    AdaptiveRig rig(sc, scheduler);
    InterpolatingTracker& tracker = rig.tracker;
    const double beta = tracker.scheduler().options().threshold.perFrame(1.0 / 30);
    int tracked = 0, onsets = 0;
    for (int i = 0; i < sc.frames(); ++i) {
      RenderedImage img = sc.renderFrame(i);
      RealFrameReport r = tracker.process(img.colour, img.depth, gt[i].timestamp);
      tracked += r.result.tracked;
      if (!r.onsetRetracked) continue;
      ++onsets;
      EXPECT_LE(r.thetaPredicted, beta) << "frame " << i << ": an onset is where nothing was planned";
      EXPECT_GE(r.synthesized, 1) << "frame " << i;
      EXPECT_EQ(r.syntheticResults.size(), static_cast<std::size_t>(r.synthesized));
      EXPECT_GE(r.attempts, 2) << "frame " << i << ": tracked directly first";
    }
    rig.system.finish();
    std::printf("retrack onset %d: %d tracked, %d onsets tracked again\n", retrack, tracked, onsets);
    EXPECT_EQ(tracked, sc.frames());
    if (retrack) {
      EXPECT_GE(onsets, 1) << "the ramp's first fast frames are onsets";
    } else {
      EXPECT_EQ(onsets, 0);
    }
  }
}

TEST(InterpolationSlam, MonocularStreetTurnAdaptiveTracksThrough) {
  // a car camera at 10 Hz: 40 m straight, then a 90-degree corner with the yaw rate ramping to
  // 0.15 rad/frame (frames 50-77), then straight on; monocular, local mapping inline
  ScenarioOptions o;
  o.frames = 90;
  o.width = 620;
  o.height = 188;
  o.seed = 1;
  Scenario sc(ScenarioKind::StreetTurns, o);
  PolicyRun adaptive = runPolicy(sc, InterpolationPolicy::Adaptive, false, /*rgbd=*/false);
  EXPECT_GE(adaptive.tracked, 88u) << "adaptive tracked " << adaptive.tracked << " of 90";
  EXPECT_EQ(adaptive.lost, 0u);
  EXPECT_EQ(adaptive.resets, 0u);
  EXPECT_GT(adaptive.synthesized, 10u) << "the corner should fire the interpolation";
  AteResult ate = computeAte(sc.groundTruth(), adaptive.estimate, AlignMode::Sim3);
  const double path = pathLength(sc);
  std::printf("street-turns corner, monocular: %zu/90 tracked, %zu synthesized, ATE %.3f m over %.1f m\n",
              adaptive.tracked, adaptive.synthesized, ate.stats.rmse, path);
  EXPECT_LT(ate.stats.rmse, 0.003 * path);  // measured 0.116 m over 79.1 m (0.15 %)
}

TEST(InterpolationSlam, MonocularBlurredCornerKeepsItsScale) {
  // the first corner of street-turns (0.15 rad/frame, frames 50-65) with a 50 ms exposure (nine
  // blur samples): 4 synthesized frames per real frame carry tracking through it, but a real frame
  // matched through the synthesized frame's points loses translation there and the monocular scale
  // collapses (measured: x5 with those points and the real frame's, x100 with the synthesized
  // frame's alone); matched against the last real frame's points it keeps it (x1.8)
  ScenarioOptions o;
  o.frames = 76;
  o.noiseSigma = 1.0;
  o.blurSamples = 9;
  o.seed = 1;
  Scenario sc(ScenarioKind::StreetTurns, o);
  PolicyRun adaptive = runPolicy(sc, InterpolationPolicy::Adaptive, false, /*rgbd=*/false);
  EXPECT_GE(adaptive.tracked, 75u) << "adaptive tracked " << adaptive.tracked << " of 76";
  EXPECT_EQ(adaptive.lost, 0u);
  EXPECT_GT(adaptive.synthesized, 30u) << "the corner should fire the interpolation";
  const double change = scaleChange(sc.groundTruth(), adaptive.estimate, 30, 50, 66, 76);
  std::printf("blurred street corner, monocular adaptive: %zu/76 tracked, %zu synthesized, scale x%.2f after the corner\n",
              adaptive.tracked, adaptive.synthesized, change);
  EXPECT_LT(change, 3.0) << "the monocular scale collapsed through the corner";
  EXPECT_GT(change, 1.0 / 3.0);
}

TEST(InterpolationSlam, MonocularStreetTurnsAdaptiveBeatsOff) {
  // the whole lap (400 frames, four 90-degree corners at 0.15 rad/frame, 1241x376, monocular, Sim3):
  // adaptive tracks every corner and its ATE beats off's. Over twelve seeds rendered this way
  // adaptive was better on ten (docs/measurements.md); seed 3 measured 0.140 vs 0.371 m
  ScenarioOptions o;
  o.frames = 400;
  o.noiseSigma = 1.0;
  o.seed = 3;
  Scenario sc(ScenarioKind::StreetTurns, o);
  PolicyRun off = runPolicy(sc, InterpolationPolicy::Off, false, /*rgbd=*/false);
  PolicyRun adaptive = runPolicy(sc, InterpolationPolicy::Adaptive, false, /*rgbd=*/false);
  EXPECT_GE(adaptive.tracked, 396u) << "adaptive tracked " << adaptive.tracked << " of 400";
  EXPECT_EQ(adaptive.lost, 0u);
  const auto [ateOff, ateAdaptive] = commonAte(sc.groundTruth(), off.estimate, adaptive.estimate, AlignMode::Sim3);
  std::printf("street-turns lap, monocular: off %zu tracked, ATE %.3f m; adaptive %zu tracked, %zu synthesized, ATE %.3f m "
              "(frames both tracked, Sim3)\n",
              off.tracked, ateOff, adaptive.tracked, adaptive.synthesized, ateAdaptive);
  EXPECT_LE(ateAdaptive, 0.8 * ateOff) << "adaptive " << ateAdaptive << " m vs off " << ateOff << " m";
}
