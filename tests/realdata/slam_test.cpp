// The SLAM system on the real sequences in ../shared/data, against ORB-SLAM2's numbers measured on
// a machine like ours (../shared/data/README.md: 7scenes-a RGB-D 500/500 tracked, ATE 0.067 m;
// monocular keyframe ATE 0.035 m). The bounds are regression guards a little above those numbers;
// docs/measurements.md states the measured values side by side (RGB-D is held to ORB-SLAM2's number).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "eval/association.hpp"
#include "eval/ate.hpp"
#include "eval/scale_drift.hpp"
#include "io/dataset.hpp"
#include "io/settings.hpp"
#include "io/trajectory.hpp"
#include "run/sequence_runner.hpp"
#include "slam/system.hpp"
#include "test_support.hpp"

using namespace interpslam;
namespace fs = std::filesystem;

namespace {

struct Result {
  std::size_t frames = 0, tracked = 0;
  std::optional<std::size_t> first;
  Trajectory trajectory, keyFrames, groundTruth;
};

Result runOn(const fs::path& dir, bool rgbd, bool sequential) {
  Settings s = loadSettings(dir / "settings.yaml");
  DatasetOptions o;
  o.depthMapFactor = s.depthMapFactor;
  o.useDepth = rgbd;
  o.expectedWidth = s.camera.width;
  o.expectedHeight = s.camera.height;
  auto d = openDataset(dir, std::nullopt, o);
  SystemOptions so;
  so.rgbd = rgbd;
  so.sequential = sequential;
  System sys(s, so);
  Result r;
  for (std::size_t i = 0; i < d->size(); ++i) {
    FrameData f = d->load(i);
    FrameResult fr = sys.track(f.image, f.depth, f.timestamp);
    ++r.frames;
    if (fr.tracked) {
      ++r.tracked;
      if (!r.first) r.first = i;
    }
  }
  sys.finish();
  r.trajectory = sys.trajectory();
  r.keyFrames = sys.keyFrameTrajectory();
  r.groundTruth = readDatasetGroundTruth(*d);
  return r;
}

// `interpslam run --mode mono --interp off --sequential --quiet --depth-check` on the sequence in d
// (extra: more run options) into out; stats: its stats.json. A fatal failure when the run fails.
void runMonocularDepthChecked(const fs::path& d, const fs::path& out, const std::string& extra, nlohmann::json& stats) {
  auto r = test::runCli("run --dataset '" + d.string() + "' --settings '" + (d / "settings.yaml").string() +
                        "' --out '" + out.string() + "' --mode mono --interp off --sequential --quiet --depth-check" +
                        extra);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  stats = nlohmann::json::parse(test::readText(out / "stats.json"));
}

// `interpslam eval --align sim3 --scale-windows 4 --json` of out/trajectory.txt against d's
// groundtruth.txt: the ATE and the 4-s window scale drift.
void evaluateScaleWindows(const fs::path& d, const fs::path& out, nlohmann::json& result) {
  auto e = test::runCli("eval '" + (d / "groundtruth.txt").string() + "' '" + (out / "trajectory.txt").string() +
                        "' --align sim3 --scale-windows 4 --json");
  ASSERT_EQ(e.exitCode, 0) << e.output;
  result = nlohmann::json::parse(e.output);
}

}  // namespace

TEST(RealDataSlam, SevenScenesRgbdTracksEveryFrame) {
  fs::path d = test::sharedDataDir() / "7scenes-a";
  if (!fs::exists(d)) GTEST_SKIP() << "no " << d << " (realdata tests need ../shared/data)";
  Result r = runOn(d, /*rgbd=*/true, /*sequential=*/true);
  EXPECT_EQ(r.tracked, r.frames);
  AteResult ate = computeAte(r.groundTruth, r.trajectory, AlignMode::Se3);
  EXPECT_EQ(ate.stats.count, 500u);
  EXPECT_LT(ate.stats.rmse, 0.067) << "ATE rmse " << ate.stats.rmse << " m (ORB-SLAM2: 0.067 m)";
}

TEST(RealDataSlam, SevenScenesMonocularInitializesAndTracks) {
  // sequential: a threaded monocular run depends on timing and could flake under ctest -j2
  fs::path d = test::sharedDataDir() / "7scenes-a";
  if (!fs::exists(d)) GTEST_SKIP() << "no " << d << " (realdata tests need ../shared/data)";
  Result r = runOn(d, /*rgbd=*/false, /*sequential=*/true);
  ASSERT_TRUE(r.first.has_value());
  EXPECT_LE(*r.first, 60u);
  EXPECT_GE(r.tracked, 0.85 * r.frames);
  AteResult ate = computeAte(r.groundTruth, r.keyFrames, AlignMode::Sim3);
  EXPECT_LT(ate.stats.rmse, 0.040) << "keyframe ATE rmse " << ate.stats.rmse << " m (ORB-SLAM2: 0.035 m)";
  std::printf("7scenes-a mono: initialized at frame %zu, %zu/%zu tracked, keyframe ATE %.4f m (%zu keyframes)\n",
              *r.first, r.tracked, r.frames, ate.stats.rmse, r.keyFrames.size());
}

TEST(RealDataSlam, KittiSnippetMonocularKeepsScaleConsistent) {
  fs::path d = test::sharedDataDir() / "kitti-snippet-straight";
  if (!fs::exists(d)) GTEST_SKIP() << "no " << d << " (realdata tests need ../shared/data)";
  Result r = runOn(d, /*rgbd=*/false, /*sequential=*/true);
  ASSERT_TRUE(r.first.has_value());
  EXPECT_LE(*r.first, 10u);
  EXPECT_GE(r.tracked, r.frames - *r.first - 1);
  AteResult ate = computeAte(r.groundTruth, r.trajectory, AlignMode::Sim3);
  // measured 0.025-0.029 m (seeds 0-2; docs/measurements.md); the scale of each 1-s window (10 frames) against the
  // ground truth's must not wander either
  const ScaleDriftResult drift =
      computeScaleDrift(r.groundTruth, r.trajectory, associate(r.groundTruth, r.trajectory, 0.02), 1.0);
  std::printf("kitti-snippet-straight mono: %zu tracked, ATE %.4f m (Sim3), 1-s window scale drift %.3f over %zu windows\n",
              r.tracked, ate.stats.rmse, drift.drift.value_or(-1), drift.usableWindows);
  EXPECT_LT(ate.stats.rmse, 0.06) << "ATE rmse " << ate.stats.rmse << " m over a ~50 m drive";
  ASSERT_TRUE(drift.drift.has_value());
  EXPECT_GE(drift.usableWindows, 4u);
  EXPECT_LT(*drift.drift, 1.1);  // measured 1.008
}

TEST(RealDataSlam, SevenScenesAtAFifteenthOfTheFrameRateAdaptiveTracksEveryFrame) {
  // every 15th frame (2 Hz): the real handheld camera turns up to ~0.3 rad between frames. Measured:
  // off 33/34 tracked and one reset, ATE 0.119 m; adaptive 34/34, 0.058 m.
  fs::path d = test::sharedDataDir() / "7scenes-a";
  if (!fs::exists(d)) GTEST_SKIP() << "no " << d << " (realdata tests need ../shared/data)";
  test::TempDir out;
  auto run = [&](const std::string& policy) {
    RunOptions o;
    o.dataset = d;
    o.settings = d / "settings.yaml";
    o.out = out / policy;
    o.sequential = true;
    o.quiet = true;
    o.stride = 15;
    o.policy = policy;
    return runSequence(o);
  };
  RunSummary off = run("off"), adaptive = run("adaptive");
  Trajectory gt = readTumTrajectory(d / "groundtruth.txt");
  const double ateOff = computeAte(gt, readTumTrajectory(off.trajectoryFile), AlignMode::Se3).stats.rmse;
  const double ateAdaptive = computeAte(gt, readTumTrajectory(adaptive.trajectoryFile), AlignMode::Se3).stats.rmse;
  std::printf("7scenes-a every 15th frame: off %zu/%zu tracked, %zu resets, ATE %.4f m; adaptive %zu/%zu, %zu "
              "synthesized, ATE %.4f m\n",
              off.tracked, off.frames, off.resets, ateOff, adaptive.tracked, adaptive.frames,
              adaptive.synthesizedFrames, ateAdaptive);
  EXPECT_EQ(adaptive.frames, 34u);
  EXPECT_EQ(adaptive.tracked, adaptive.frames);
  EXPECT_EQ(adaptive.resets, 0u);
  EXPECT_GE(adaptive.tracked, off.tracked);
  EXPECT_GT(adaptive.synthesizedFrames, 0u);
  EXPECT_LT(ateAdaptive, 0.08) << "adaptive ATE " << ateAdaptive << " m (off: " << ateOff << " m)";
}

TEST(RealDataSlam, SevenScenesMonocularAtStrideTwoKeepsItsScale) {
  // ordinary handheld motion made twice as fast: the monocular map keeps its scale, measured two
  // ways (docs/measurements.md, monocular scale): the Sim3 scale of 4-s windows (measured
  // drift 1.13) and every keyframe's map units per metre against the measured depth (1.11)
  fs::path d = test::sharedDataDir() / "7scenes-a";
  if (!fs::exists(d)) GTEST_SKIP() << "no " << d << " (realdata tests need ../shared/data)";
  test::TempDir out;
  nlohmann::json stats, j;
  ASSERT_NO_FATAL_FAILURE(runMonocularDepthChecked(d, out.path(), " --stride 2", stats));
  ASSERT_NO_FATAL_FAILURE(evaluateScaleWindows(d, out.path(), j));
  ASSERT_TRUE(j["scale_drift"]["drift"].is_number()) << j.dump();
  const double windows = j["scale_drift"]["drift"].get<double>();
  const double depth = stats["depth_check"]["drift"].get<double>();
  std::printf("7scenes-a mono stride 2: window drift %.3f, keyframe depth drift %.3f, tracked %d\n", windows, depth,
              stats["tracked"].get<int>());
  EXPECT_LT(windows, 1.3);
  EXPECT_LT(depth, 1.3);
  EXPECT_GE(stats["tracked"].get<int>(), 225);  // measured 236/250
}

TEST(RealDataSlam, TumRpyMonocularScaleGuardsStopTheCollapse) {
  // real handheld roll/pitch/yaw with little translation (docs/measurements.md "Monocular scale"): with
  // ORB-SLAM2's keyframe and triangulation rules the map collapses to a hundredth of its scale
  // within seconds (measured: keyframe depth scale down to 0.004 map units per metre, 310/357
  // tracked, ATE 0.044 m, 4-s window drift 3.4); with the guards it stays within a few times
  // (measured min 0.16, 310/357 tracked, ATE 0.031 m, window drift 1.53)
  fs::path d = test::sharedDataDir() / "tum-fr1-rpy-a";
  if (!fs::exists(d)) GTEST_SKIP() << "no " << d << " (realdata tests need ../shared/data)";
  test::TempDir dir;
  nlohmann::json with, without, j;
  ASSERT_NO_FATAL_FAILURE(runMonocularDepthChecked(d, dir.path() / "yes", " --mono-guards yes", with));
  ASSERT_NO_FATAL_FAILURE(runMonocularDepthChecked(d, dir.path() / "no", " --mono-guards no", without));
  const double minWith = with["depth_check"]["min_scale"].get<double>();
  const double minWithout = without["depth_check"]["min_scale"].get<double>();
  ASSERT_NO_FATAL_FAILURE(evaluateScaleWindows(d, dir.path() / "yes", j));
  const double windows = j["scale_drift"]["drift"].get<double>();
  std::printf("tum-fr1-rpy-a mono: guards %d tracked, depth scale min %.3f, window drift %.2f, ATE %.4f; "
              "without %d tracked, depth scale min %.4f\n",
              with["tracked"].get<int>(), minWith, windows, j["rmse"].get<double>(), without["tracked"].get<int>(),
              minWithout);
  EXPECT_TRUE(with["mono_guards"].get<bool>());
  EXPECT_FALSE(without["mono_guards"].get<bool>());
  EXPECT_GE(with["tracked"].get<int>(), 300);
  EXPECT_GT(minWith, 0.08);
  EXPECT_GT(minWith, 10 * minWithout);
  EXPECT_LT(windows, 2.5);
  EXPECT_LT(j["rmse"].get<double>(), 0.042);  // without: 0.044 m
}

TEST(RealDataSlam, TumRpyMonocularRotationPairMismatchesDoNotCollapseTheMap) {
  // a rotation-dominant keyframe pair's matches that pass the 3-degree parallax test are mostly
  // mismatches along the epipolar line (against the depth images they sat 7-250 times too near);
  // kept, they collapsed the map on RANSAC seed 3 (measured: keyframe depth scale 0.89 -> 0.006,
  // ratio 155, 318/357 tracked, 4-s window drift 35); dropped (mono.pointDepthConsistency): ratio
  // 5.0, 334 tracked, window drift 1.47, ATE 0.030 m
  fs::path d = test::sharedDataDir() / "tum-fr1-rpy-a";
  if (!fs::exists(d)) GTEST_SKIP() << "no " << d << " (realdata tests need ../shared/data)";
  test::TempDir dir;
  nlohmann::json stats, j;
  ASSERT_NO_FATAL_FAILURE(runMonocularDepthChecked(d, dir.path(), " --seed 3", stats));
  ASSERT_NO_FATAL_FAILURE(evaluateScaleWindows(d, dir.path(), j));
  const double ratio = stats["depth_check"]["drift"].get<double>();
  const double windows = j["scale_drift"]["drift"].get<double>();
  std::printf("tum-fr1-rpy-a mono seed 3: %d tracked, %d points rejected, keyframe scale ratio %.2f, window drift %.2f, "
              "ATE %.4f\n",
              stats["tracked"].get<int>(), stats["local_mapping"]["points_rejected"].get<int>(), ratio, windows,
              j["rmse"].get<double>());
  EXPECT_GT(stats["local_mapping"]["points_rejected"].get<int>(), 100);  // measured 1239
  EXPECT_LT(ratio, 10.0);
  EXPECT_GT(stats["depth_check"]["min_scale"].get<double>(), 0.1);  // measured 0.26 (0.006 when kept)
  EXPECT_LT(windows, 2.5);
  EXPECT_GE(stats["tracked"].get<int>(), 325);
  EXPECT_LT(j["rmse"].get<double>(), 0.038);  // kept: 0.044 m
}

TEST(RealDataSlam, TumRpyRgbdRollingShutterCorrectionHalvesTheError) {
  // tum-fr1-rpy-a turns at about 1 rad/s (median); its Kinect v1 colour camera has a rolling
  // shutter. Corrected for a 20 ms readout (--readout-time 0.02), RGB-D off tracks at 0.011 m
  // against 0.026 m uncorrected (ORB-SLAM2: 0.027 m); adaptive 0.012 against 0.023 m.
  fs::path d = test::sharedDataDir() / "tum-fr1-rpy-a";
  if (!fs::exists(d)) GTEST_SKIP() << "no " << d << " (realdata tests need ../shared/data)";
  test::TempDir dir;
  double ate[2] = {0, 0};
  for (int corrected : {0, 1}) {
    const fs::path out = dir.path() / std::to_string(corrected);
    auto r = test::runCli("run --dataset '" + d.string() + "' --settings '" + (d / "settings.yaml").string() +
                          "' --out '" + out.string() + "' --interp off --sequential --quiet --readout-time " +
                          (corrected ? "0.02" : "0"));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    ate[corrected] = test::evalAteRmse(d / "groundtruth.txt", out / "trajectory.txt");
  }
  std::printf("tum-fr1-rpy-a RGB-D off: ATE %.4f m corrected for a 20 ms readout, %.4f m uncorrected\n", ate[1], ate[0]);
  EXPECT_LT(ate[1], 0.6 * ate[0]);
  EXPECT_LT(ate[1], 0.8 * 0.027);  // ORB-SLAM2's 0.027 m (../shared/data/README.md)
  // by default (the settings do not name the shutter) an RGB-D run estimates the readout while
  // tracking: measured 22.6 ms at the end, ATE 0.0218 m (the first 4 s are tracked uncorrected)
  const fs::path out = dir.path() / "default";
  auto r = test::runCli("run --dataset '" + d.string() + "' --settings '" + (d / "settings.yaml").string() +
                        "' --out '" + out.string() + "' --interp off --sequential --quiet");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  auto stats = nlohmann::json::parse(test::readText(out / "stats.json"));
  EXPECT_TRUE(stats["readout_estimated"].get<bool>());
  EXPECT_GT(stats["readout_time"].get<double>(), 0.015);
  EXPECT_LT(stats["readout_time"].get<double>(), 0.035);
  const double estimated = test::evalAteRmse(d / "groundtruth.txt", out / "trajectory.txt");
  std::printf("tum-fr1-rpy-a RGB-D off, readout estimated: %.1f ms, ATE %.4f m\n",
              1000 * stats["readout_time"].get<double>(), estimated);
  EXPECT_LT(estimated, 0.9 * ate[0]);
}
