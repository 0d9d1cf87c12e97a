// interpslam run on small sequences written by `interpslam synth`, and its handling of bad input:
// one error line, exit code 2, no output files; and a run stopped by SIGINT / SIGTERM / SIGKILL.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <functional>
#include <chrono>
#include <csignal>
#include <thread>

#include "io/trajectory.hpp"
#include "test_support.hpp"

using namespace interpslam;
using namespace interpslam::test;
namespace fs = std::filesystem;

namespace {

int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

class RunCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("runcli");
    auto r = runCli("synth slow-pan --out '" + (dir_->path() / "seq").string() + "' --frames 40 --size 320x240 --quiet");
    ASSERT_EQ(r.exitCode, 0) << r.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path seq() { return dir_->path() / "seq"; }
  static TempDir* dir_;
};
TempDir* RunCli::dir_ = nullptr;

}  // namespace

TEST_F(RunCli, WritesTrajectoryKeyframesAndStats) {
  TempDir out;
  auto r = runCli("run --dataset '" + seq().string() + "' --settings '" + (seq() / "settings.yaml").string() +
                  "' --out '" + out.path().string() + "' --sequential --quiet");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("tracking time per frame"), std::string::npos) << r.output;
  Trajectory t = readTumTrajectory(out / "trajectory.txt");
  EXPECT_EQ(t.size(), 40u);
  EXPECT_GE(readTumTrajectory(out / "keyframes.txt").size(), 1u);
  auto j = nlohmann::json::parse(readText(out / "stats.json"));
  for (const char* k : {"frames", "tracked", "lost", "relocalized", "keyframes", "map_points", "tracking_ms",
                        "matches_per_frame", "per_frame"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["frames"], 40);
  EXPECT_EQ(j["tracked"], 40);
  EXPECT_EQ(j["mode"], "rgbd");
  EXPECT_EQ(j["interpolation"]["policy"], "adaptive");  // the default; slow-pan never needs it
  EXPECT_EQ(j["fallback"], "sturdy");                     // the default
  EXPECT_EQ(j["interpolation"]["synthesized_frames"], 0);
  EXPECT_EQ(j["interpolation"]["implausible_attempts"], 0);
  for (const char* k : {"median", "mean", "p95", "max"}) EXPECT_TRUE(j["tracking_ms"].contains(k)) << k;
  EXPECT_EQ(j["per_frame"].size(), 40u);
  for (const char* k : {"state", "matches", "inliers", "relocalized", "reference_retry", "reference_pnp", "rescued",
                        "theta", "interpolated", "synthesized"})
    EXPECT_TRUE(j["per_frame"][0].contains(k)) << k;
  // the evaluation reads what run wrote
  auto e = runCli("eval '" + (seq() / "groundtruth.txt").string() + "' '" + (out / "trajectory.txt").string() + "' --json");
  ASSERT_EQ(e.exitCode, 0) << e.output;
  EXPECT_LT(nlohmann::json::parse(e.output)["rmse"].get<double>(), 0.05);
}

TEST_F(RunCli, StatsSayWhereTheMatchesComeFrom) {
  // per frame: the local map's keyframes, its points in view, how many inliers a synthesized
  // keyframe made, and the inliers' median age; off never has synthesized keyframes
  for (const std::string policy : {"off", "always"}) {
    TempDir out;
    auto r = runCli("run --dataset '" + seq().string() + "' --settings '" + (seq() / "settings.yaml").string() +
                    "' --out '" + out.path().string() + "' --sequential --quiet --interp " + policy);
    ASSERT_EQ(r.exitCode, 0) << r.output;
    auto j = nlohmann::json::parse(readText(out / "stats.json"));
    int fromSynthesized = 0, withAge = 0;
    double oldest = 0;
    for (const auto& f : j["per_frame"]) {
      for (const char* k : {"local_keyframes", "in_view", "inliers_from_synthesized", "inlier_age_median"})
        ASSERT_TRUE(f.contains(k)) << k;
      if (!f["tracked"].get<bool>() || f["index"].get<int>() == 0) continue;  // frame 0 initializes
      EXPECT_GE(f["local_keyframes"].get<int>(), 1) << f.dump();
      EXPECT_GE(f["in_view"].get<int>(), f["inliers"].get<int>()) << f.dump();
      EXPECT_LE(f["inliers_from_synthesized"].get<int>(), f["inliers"].get<int>());
      fromSynthesized += f["inliers_from_synthesized"].get<int>();
      ASSERT_TRUE(f["inlier_age_median"].is_number()) << f.dump();
      const double age = f["inlier_age_median"].get<double>();
      EXPECT_GE(age, 0.0);
      EXPECT_LE(age, f["timestamp"].get<double>() - j["per_frame"][0]["timestamp"].get<double>() + 1e-6);
      oldest = std::max(oldest, age);
      ++withAge;
    }
    EXPECT_EQ(withAge, 39) << policy;
    EXPECT_GT(oldest, 0.1) << policy << ": the first keyframe's points are still matched a while later";
    std::printf("%s: inliers from synthesized keyframes %d\n", policy.c_str(), fromSynthesized);
    if (policy == "off") {
      EXPECT_EQ(fromSynthesized, 0);
    } else {
      EXPECT_GT(fromSynthesized, 0) << "always makes synthesized keyframes whose points get matched";
    }
  }
}

TEST(RunRepeatability, SequentialRunsAreBitIdenticalAcrossProcesses) {
  // `run --sequential` is repeatable bit for bit in another process: RGB-D with the adaptive policy
  // (flow interpolation, TBB inside) through a burst, and monocular; the second process runs on
  // one CPU (taskset, where there is one), so TBB and OpenCV run with another number of threads
  TempDir dir("runrepeat");
  const bool pinned = std::system("taskset -c 0 true > /dev/null 2>&1") == 0;
  if (!pinned) std::printf("  taskset not available: both processes on all CPUs\n");
  struct Case {
    std::string synth, run;
  };
  const std::vector<Case> cases = {
      {"synth spin --frames 60 --size 320x240 --rate 0.08 --blur 3 --noise 2 --quiet --out ", "--interp adaptive"},
      {"synth street-turns --frames 40 --size 620x188 --quiet --out ", "--mode mono --interp adaptive"}};
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const fs::path seq = dir / ("seq" + std::to_string(k));
    auto s = runCli(cases[k].synth + "'" + seq.string() + "'");
    ASSERT_EQ(s.exitCode, 0) << s.output;
    std::string outputs[2][2];
    for (int r = 0; r < 2; ++r) {
      const fs::path out = dir / ("out" + std::to_string(k) + "_" + std::to_string(r));
      const std::string args = "run --dataset '" + seq.string() + "' --settings '" + (seq / "settings.yaml").string() +
                               "' --out '" + out.string() + "' --sequential --quiet " + cases[k].run;
      if (r == 1 && pinned) {
        const std::string cmd = "taskset -c 0 '" + std::string(INTERPSLAM_CLI) + "' " + args + " > /dev/null 2>&1";
        ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
      } else {
        auto run = runCli(args);
        ASSERT_EQ(run.exitCode, 0) << run.output;
      }
      outputs[r][0] = readText(out / "trajectory.txt");
      outputs[r][1] = readText(out / "keyframes.txt");
    }
    EXPECT_GE(lines(outputs[0][0]), 30) << cases[k].run << ": the trajectory must not be empty";
    EXPECT_EQ(outputs[0][0], outputs[1][0]) << cases[k].run << ": trajectories differ between processes";
    EXPECT_EQ(outputs[0][1], outputs[1][1]) << cases[k].run << ": keyframes differ between processes";
  }
}

TEST(RunRepeatability, AdaptiveThatSynthesizesNothingWritesOffsTrajectory) {
  // where adaptive never fires it must give off's run exactly. It may retry any frame, so it
  // defers a real frame's keyframe until the frame's attempt is accepted; the frame's trajectory
  // entry must then refer to that keyframe, as off's does (it referred to the old reference
  // keyframe and followed its corrections: the trajectories differed from the first keyframe on)
  TempDir dir("adaptivenothing");
  struct Case {
    std::string synth, run;
  };
  const std::vector<Case> cases = {{"synth slow-pan --frames 60 --size 320x240 --quiet --out ", ""},
                                   {"synth street-turns --frames 40 --size 620x188 --quiet --out ", "--mode mono"}};
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const fs::path seq = dir / ("seq" + std::to_string(k));
    auto s = runCli(cases[k].synth + "'" + seq.string() + "'");
    ASSERT_EQ(s.exitCode, 0) << s.output;
    std::string trajectory[2];
    for (int p = 0; p < 2; ++p) {
      const std::string policy = p == 0 ? "off" : "adaptive";
      const fs::path out = dir / ("out" + std::to_string(k) + policy);
      auto run = runCli("run --dataset '" + seq.string() + "' --settings '" + (seq / "settings.yaml").string() +
                        "' --out '" + out.string() + "' --sequential --quiet --interp " + policy + " " + cases[k].run);
      ASSERT_EQ(run.exitCode, 0) << run.output;
      trajectory[p] = readText(out / "trajectory.txt");
      if (p == 1) {
        auto j = nlohmann::json::parse(readText(out / "stats.json"));
        ASSERT_EQ(j["interpolation"]["synthesized_frames"], 0) << cases[k].synth;
      }
    }
    EXPECT_GE(lines(trajectory[0]), 35) << cases[k].synth;
    EXPECT_EQ(trajectory[0], trajectory[1]) << cases[k].synth << ": adaptive synthesized nothing yet differs from off";
  }
}

TEST_F(RunCli, StatsRecordTheMedianDepthOfEveryKeyFrame) {
  // per frame: the new keyframe's median point depth when it was made (null otherwise); at the
  // end: every keyframe of the map with its median depth then. RGB-D depth is metric, so the
  // first keyframe's median is the median depth of the scene where its keypoints are.
  TempDir out;
  auto r = runCli("run --dataset '" + seq().string() + "' --settings '" + (seq() / "settings.yaml").string() +
                  "' --out '" + out.path().string() + "' --sequential --quiet --interp off");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  auto j = nlohmann::json::parse(readText(out / "stats.json"));
  int keyFrames = 0;
  std::vector<double> depths;
  for (const auto& f : j["per_frame"]) {
    ASSERT_TRUE(f.contains("keyframe_median_depth"));
    if (f["keyframe"].get<bool>()) {
      ++keyFrames;
      ASSERT_TRUE(f["keyframe_median_depth"].is_number()) << f.dump();
      depths.push_back(f["keyframe_median_depth"].get<double>());
    } else {
      EXPECT_TRUE(f["keyframe_median_depth"].is_null()) << f.dump();
    }
  }
  ASSERT_GE(keyFrames, 2);
  // the room's walls are 1-4 m from the camera (synth/scene.cpp)
  for (double d : depths) {
    EXPECT_GT(d, 0.8);
    EXPECT_LT(d, 4.0);
  }
  std::istringstream depthIndex(readText(seq() / "depth.txt"));
  std::string line, stamp, file;
  while (std::getline(depthIndex, line) && (line.empty() || line[0] == '#')) {
  }
  std::istringstream(line) >> stamp >> file;
  cv::Mat depth0 = cv::imread((seq() / file).string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(depth0.empty());
  std::vector<float> px;
  for (int y = 0; y < depth0.rows; ++y)
    for (int x = 0; x < depth0.cols; ++x)
      if (depth0.at<std::uint16_t>(y, x) > 0) px.push_back(depth0.at<std::uint16_t>(y, x) / 5000.0f);
  std::nth_element(px.begin(), px.begin() + px.size() / 2, px.end());
  EXPECT_NEAR(depths.front(), px[px.size() / 2], 0.25 * px[px.size() / 2]);
  const auto& kfd = j["keyframe_depths"];
  ASSERT_EQ(kfd.size(), j["keyframes"].get<std::size_t>());
  double last = -1;
  for (const auto& k : kfd) {
    EXPECT_GT(k["timestamp"].get<double>(), last);
    last = k["timestamp"].get<double>();
    EXPECT_FALSE(k["synthetic"].get<bool>());
    EXPECT_GT(k["median_depth"].get<double>(), 0.8);
    EXPECT_LT(k["median_depth"].get<double>(), 4.0);
  }
}

TEST(RunCliDepthCheck, MonocularScaleAgainstMeasuredDepthAgreesWithTheSim3Scale) {
  // a monocular drive rendered in the TUM layout (so it has depth): every keyframe's map units per
  // metre from the measured depth, and that scale agrees with the Sim3 alignment's (1 / scale)
  TempDir dir;
  const fs::path seq = dir.path() / "street";
  auto s = runCli("synth street-turns --layout tum --out '" + seq.string() +
                  "' --frames 60 --size 620x188 --rate 0.05 --quiet");
  ASSERT_EQ(s.exitCode, 0) << s.output;
  const fs::path out = dir.path() / "run";
  auto r = runCli("run --dataset '" + seq.string() + "' --settings '" + (seq / "settings.yaml").string() +
                  "' --out '" + out.string() + "' --mode mono --interp off --sequential --quiet --depth-check");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("depth check: "), std::string::npos) << r.output;
  auto j = nlohmann::json::parse(readText(out / "stats.json"));
  const auto& dc = j["depth_check"];
  ASSERT_TRUE(dc.is_object()) << j.dump().substr(0, 500);
  EXPECT_GE(dc["keyframes"].get<int>(), 10);
  int perFrame = 0;
  for (const auto& f : j["per_frame"])
    if (f["keyframe_depth_scale"].is_number()) {
      ++perFrame;
      EXPECT_TRUE(f["keyframe"].get<bool>());
    }
  EXPECT_EQ(perFrame, dc["keyframes"].get<int>());
  // measured: 0.052-0.059 map units per metre, largest / smallest 1.13
  EXPECT_LT(dc["drift"].get<double>(), 1.3);
  auto e = runCli("eval '" + (seq / "groundtruth.txt").string() + "' '" + (out / "trajectory.txt").string() +
                  "' --align sim3 --json");
  ASSERT_EQ(e.exitCode, 0) << e.output;
  const double sim3 = nlohmann::json::parse(e.output)["scale"].get<double>();  // measured 18.7
  EXPECT_NEAR(dc["median_scale"].get<double>() * sim3, 1.0, 0.15) << "sim3 scale " << sim3;
}

TEST_F(RunCli, MonoGuardsNoIsRecorded) {
  TempDir out;
  auto ok = runCli("run --dataset '" + seq().string() + "' --settings '" + (seq() / "settings.yaml").string() +
                   "' --out '" + out.path().string() + "' --sequential --quiet --max-frames 5 --mono-guards no");
  ASSERT_EQ(ok.exitCode, 0) << ok.output;
  EXPECT_FALSE(nlohmann::json::parse(readText(out / "stats.json"))["mono_guards"].get<bool>());
}

TEST_F(RunCli, FarPointsNoIsRecorded) {
  TempDir out;
  auto ok = runCli("run --dataset '" + seq().string() + "' --settings '" + (seq() / "settings.yaml").string() +
                   "' --out '" + out.path().string() + "' --sequential --quiet --max-frames 5 --far-points no");
  ASSERT_EQ(ok.exitCode, 0) << ok.output;
  const auto stats = nlohmann::json::parse(readText(out / "stats.json"));
  EXPECT_FALSE(stats["far_points"].get<bool>());
  EXPECT_TRUE(stats["mono_guards"].get<bool>());
}

TEST_F(RunCli, TheShippedVocabularyIsUsedUnlessAnotherOrNoneIsGiven) {
  TempDir out;
  auto vocabularyOf = [&](const std::string& extra) {
    auto r = runCli("run --dataset '" + seq().string() + "' --settings '" + (seq() / "settings.yaml").string() +
                    "' --out '" + out.path().string() + "' --sequential --quiet --max-frames 3" + extra);
    EXPECT_EQ(r.exitCode, 0) << r.output;
    return nlohmann::json::parse(readText(out / "stats.json"))["vocabulary"];
  };
  const auto shipped = vocabularyOf("");
  ASSERT_TRUE(shipped.is_string());
  EXPECT_EQ(fs::path(shipped.get<std::string>()).filename(), "orb-vocabulary-k10l5.isvoc");
  EXPECT_TRUE(vocabularyOf(" --vocab none").is_null());
  // a DBoW2 text vocabulary (ORBvoc.txt's layout), trained here on the sequence's own images
  TempDir v;
  auto r = runCli("vocab train --images '" + seq().string() + "' --k 4 --levels 2 --features 200 --quiet --out '" +
                  (v / "voc.txt").string() + "'");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_EQ(vocabularyOf(" --vocab '" + (v / "voc.txt").string() + "'").get<std::string>(), (v / "voc.txt").string());
  // the settings' Vocabulary.file (relative to the settings file), which --vocab overrides; and
  // loop closing off by --no-loop or the settings' loopClosing: 0
  writeText(v / "settings.yaml", readText(seq() / "settings.yaml") + "\nVocabulary.file: \"voc.txt\"\nloopClosing: 0\n");
  auto statsWith = [&](const std::string& settings, const std::string& extra) {
    auto rr = runCli("run --dataset '" + seq().string() + "' --settings '" + settings + "' --out '" +
                     out.path().string() + "' --sequential --quiet --max-frames 3" + extra);
    EXPECT_EQ(rr.exitCode, 0) << rr.output;
    return nlohmann::json::parse(readText(out / "stats.json"));
  };
  const auto fromSettings = statsWith((v / "settings.yaml").string(), "");
  EXPECT_EQ(fromSettings["vocabulary"].get<std::string>(), (v / "voc.txt").string());
  EXPECT_FALSE(fromSettings["loop_closing"]["enabled"].get<bool>());
  EXPECT_TRUE(statsWith((v / "settings.yaml").string(), " --vocab none")["vocabulary"].is_null());
  EXPECT_TRUE(statsWith((seq() / "settings.yaml").string(), "")["loop_closing"]["enabled"].get<bool>());
  EXPECT_FALSE(statsWith((seq() / "settings.yaml").string(), " --no-loop")["loop_closing"]["enabled"].get<bool>());
}

TEST_F(RunCli, SynthesizedWeightComesFromTheOptionTheSettingsOrTheDefault) {
  TempDir out;
  auto weightOf = [&](const std::string& extra, const fs::path& settings) {
    auto r = runCli("run --dataset '" + seq().string() + "' --settings '" + settings.string() + "' --out '" +
                    out.path().string() + "' --sequential --quiet --max-frames 5" + extra);
    EXPECT_EQ(r.exitCode, 0) << r.output;
    return nlohmann::json::parse(readText(out / "stats.json"))["interpolation"]["synthesized_weight"].get<double>();
  };
  EXPECT_DOUBLE_EQ(weightOf("", seq() / "settings.yaml"), 1.0);
  EXPECT_DOUBLE_EQ(weightOf(" --synthesized-weight 0.25", seq() / "settings.yaml"), 0.25);
  TempDir t;
  writeText(t / "s.yaml", readText(seq() / "settings.yaml") + "\nInterpolation.synthesizedWeight: 0.5\n");
  EXPECT_DOUBLE_EQ(weightOf("", t / "s.yaml"), 0.5);
  EXPECT_DOUBLE_EQ(weightOf(" --synthesized-weight 0.125", t / "s.yaml"), 0.125);
}

TEST_F(RunCli, FallbackOrbSlam2IsRecorded) {
  TempDir out;
  auto r = runCli("run --dataset '" + seq().string() + "' --settings '" + (seq() / "settings.yaml").string() +
                  "' --out '" + out.path().string() + "' --sequential --quiet --interp off --fallback orbslam2 --max-frames 10");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  auto j = nlohmann::json::parse(readText(out / "stats.json"));
  EXPECT_EQ(j["fallback"], "orbslam2");
  EXPECT_EQ(j["tracked"], 10);
  int fellBack = 0;
  for (const auto& f : j["per_frame"]) {
    EXPECT_FALSE(f["reference_retry"].get<bool>());
    EXPECT_FALSE(f["rescued"].get<bool>());
    // ORB-SLAM2's reference fallback matches through the (shipped) vocabulary's direct index
    if (f["reference_fallback"].get<bool>()) {
      ++fellBack;
      EXPECT_TRUE(f["reference_by_words"].get<bool>()) << f.dump();
    }
  }
  EXPECT_GE(fellBack, 1) << "the frame after initialization has no velocity: the reference fallback tracks it";
  // the sturdy fallback (the default) searches the whole frame
  TempDir sturdy;
  auto d = runCli("run --dataset '" + seq().string() + "' --settings '" + (seq() / "settings.yaml").string() +
                  "' --out '" + sturdy.path().string() + "' --sequential --quiet --interp off --max-frames 10");
  ASSERT_EQ(d.exitCode, 0) << d.output;
  fellBack = 0;
  const auto js = nlohmann::json::parse(readText(sturdy / "stats.json"));
  for (const auto& f : js["per_frame"])
    if (f["reference_fallback"].get<bool>()) {
      ++fellBack;
      EXPECT_FALSE(f["reference_by_words"].get<bool>()) << f.dump();
    }
  EXPECT_GE(fellBack, 1);
}

TEST_F(RunCli, RealtimeFeedsFramesAtTheirTimestamps) {
  // a threaded run with --realtime takes at least as long as the sequence lasts (not a speed
  // check: the lower bound is what pacing guarantees) and tracks it
  TempDir out;
  auto r = runCli("run --dataset '" + seq().string() + "' --settings '" + (seq() / "settings.yaml").string() +
                  "' --out '" + out.path().string() + "' --realtime --quiet");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  auto j = nlohmann::json::parse(readText(out / "stats.json"));
  EXPECT_EQ(j["realtime"], true);
  EXPECT_EQ(j["interpolation"]["fit_interval"], false);  // opt-in
  EXPECT_EQ(j["interpolation"]["plans_cut"], 0);
  EXPECT_EQ(j["tracked"], 40);
  Trajectory gt = readTumTrajectory(seq() / "groundtruth.txt");
  const double span = gt.back().timestamp - gt.front().timestamp;
  EXPECT_GE(j["wall_seconds"].get<double>(), 0.95 * span) << "span " << span << " s";
}

TEST_F(RunCli, InterpScaleTwoSynthesizesAtHalfSize) {
  // --interp-scale 2: the flow interpolator works at half size (stats.json and the summary say so),
  // the run tracks as at full size, and its synthesized frames (so its poses) are not full size's
  std::string trajectories[2];
  for (int scale : {1, 2}) {
    TempDir out;
    auto r = runCli("run --dataset '" + seq().string() + "' --out '" + out.path().string() +
                    "' --sequential --quiet --interp always --max-frames 15 --interp-scale " + std::to_string(scale));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_EQ(r.output.find("(flow at half size,") != std::string::npos, scale == 2) << r.output;
    auto j = nlohmann::json::parse(readText(out / "stats.json"));
    EXPECT_EQ(j["interpolation"]["work_scale"], scale);
    EXPECT_GE(j["interpolation"]["synthesized_frames"].get<int>(), 10);
    EXPECT_EQ(j["tracked"], 15);
    trajectories[scale - 1] = readText(out / "trajectory.txt");
  }
  EXPECT_NE(trajectories[0], trajectories[1]);
}

TEST_F(RunCli, FitIntervalIsRecordedAndSummarized) {
  // --realtime --fit-interval yes: stats.json says so, with the plans it cut per frame and in all;
  // the summary names it (what it cuts: InterpolationSlam.FittingTheFrameIntervalCutsThePlanOfASlowInterpolator)
  TempDir out;
  auto r = runCli("run --dataset '" + seq().string() + "' --out '" + out.path().string() +
                  "' --realtime --fit-interval yes --quiet");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("fitted to the frame interval (--fit-interval):"), std::string::npos) << r.output;
  auto j = nlohmann::json::parse(readText(out / "stats.json"));
  EXPECT_EQ(j["interpolation"]["fit_interval"], true);
  int cut = 0;
  for (const auto& f : j["per_frame"]) cut += f["plan_cut"].get<bool>();
  EXPECT_EQ(j["interpolation"]["plans_cut"], cut);
  EXPECT_EQ(j["tracked"], 40);
}

TEST_F(RunCli, StrideUsesEveryNthFrame) {
  TempDir out;
  // (no --settings: the dataset folder's settings.yaml)
  auto r = runCli("run --dataset '" + seq().string() + "' --out '" + out.path().string() +
                  "' --sequential --quiet --stride 3");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  Trajectory t = readTumTrajectory(out / "trajectory.txt");
  Trajectory gt = readTumTrajectory(seq() / "groundtruth.txt");
  ASSERT_EQ(t.size(), 14u);  // frames 0, 3, ..., 39
  for (std::size_t k = 0; k < t.size(); ++k) EXPECT_NEAR(t[k].timestamp, gt[3 * k].timestamp, 1e-6);
  auto j = nlohmann::json::parse(readText(out / "stats.json"));
  EXPECT_EQ(j["stride"], 3);
  EXPECT_EQ(j["frames"], 14);
  EXPECT_EQ(j["per_frame"][1]["index"], 3);
}

TEST_F(RunCli, BadInputIsOneLineExitTwoAndWritesNothing) {
  const std::string settings = (seq() / "settings.yaml").string();
  TempDir t;
  writeText(t / "bad.yaml", "%YAML:1.0\nCamera.fx: 262.5\nCamera.fy: 262.5\nCamera.cx: 159.5\nCamera.cy: 119.5\n"
                            "Camera.bf: 20.0\nORBextractor.nLevels: many\n");
  writeText(t / "wrongsize.yaml", "%YAML:1.0\nCamera.fx: 525.0\nCamera.fy: 525.0\nCamera.cx: 319.5\nCamera.cy: 239.5\n"
                                  "Camera.width: 640\nCamera.height: 480\nCamera.bf: 40.0\n");
  writeText(t / "nobf.yaml", "%YAML:1.0\nCamera.fx: 262.5\nCamera.fy: 262.5\nCamera.cx: 159.5\nCamera.cy: 119.5\n");
  fs::path out = t / "out";
  const std::string o = " --out '" + out.string() + "' --quiet";
  struct Case {
    std::string args, expect;
  };
  std::vector<Case> cases = {
      {"run --dataset /nonexistent --settings '" + settings + "'" + o, "not found"},
      {"run --dataset '" + seq().string() + "' --settings '" + (t / "none.yaml").string() + "'" + o, "not found"},
      {"run --dataset '" + seq().string() + "' --settings '" + (t / "bad.yaml").string() + "'" + o,
       "ORBextractor.nLevels"},
      {"run --dataset '" + seq().string() + "' --settings '" + (t / "wrongsize.yaml").string() + "'" + o,
       "but"},
      {"run --dataset '" + seq().string() + "' --settings '" + (t / "nobf.yaml").string() + "' --mode rgbd" + o,
       "Camera.bf"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --mode stereo" + o, "--mode"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --format zip" + o, "zip"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --bogus" + o, "bogus"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "'", "--out"},
      {"run --settings '" + settings + "'" + o, "--dataset"},
      {"run --dataset '" + t.path().string() + "'" + o, "has no settings.yaml"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --stride 0" + o, "--stride"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --stride 40" + o, "--stride"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --stride x" + o, "--stride"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --fallback bogus" + o, "--fallback"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "'" + o + " --fallback", "--fallback"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --sequential --realtime" + o, "--realtime"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --fit-interval yes" + o, "--fit-interval"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --realtime --fit-interval maybe" + o,
       "--fit-interval"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --sequential --depth-check" + o,
       "--depth-check"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --sequential --mono-guards maybe" + o,
       "--mono-guards"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --sequential --far-points maybe" + o,
       "--far-points"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --synthesized-weight 0" + o,
       "--synthesized-weight"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --synthesized-weight 1.5" + o,
       "--synthesized-weight"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --synthesized-weight x" + o,
       "--synthesized-weight"},
      // every interpolation option, and the values the parser once took for "not given" (-1)
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --synthesized-weight -1" + o,
       "--synthesized-weight"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --interp bogus" + o, "--interp"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --interpolator bogus" + o,
       "--interpolator"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --beta -1" + o, "--beta"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --beta 0" + o, "--beta"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --beta-per-second -1" + o,
       "--beta-per-second"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --max-interp -1" + o, "--max-interp"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --max-interp 99" + o, "--max-interp"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --interp-scale 3" + o, "--interp-scale"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --retrack-onset maybe" + o,
       "--retrack-onset"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --interp-scale 2 --interpolator blend" + o,
       "--interp-scale"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --allow-keyframes maybe" + o,
       "--allow-keyframes"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --vocab /nonexistent.isvoc" + o,
       "/nonexistent.isvoc"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --vocab '" + settings + "'" + o,
       "not a vocabulary"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings +
           "' --interpolator sepconv --model /nonexistent.onnx" + o,
       "/nonexistent.onnx"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --max-frames -1" + o, "--max-frames"},
      {"run --dataset '" + seq().string() + "' --settings '" + settings + "' --max-frames 0" + o, "--max-frames"},
  };
  for (const auto& c : cases) {
    expectOneLineError(runCli(c.args), c.expect, c.args);
    EXPECT_FALSE(fs::exists(out / "trajectory.txt")) << c.args;
    EXPECT_FALSE(fs::exists(out / "stats.json")) << c.args;
  }
}

namespace {

// The path (relative to the sequence) of the n-th (1-based) file listed in a TUM index file.
std::string listedFile(const fs::path& index, int n) {
  std::istringstream is(readText(index));
  std::string line;
  int k = 0;
  while (std::getline(is, line))
    if (!line.empty() && line[0] != '#' && ++k == n) return line.substr(line.find(' ') + 1);
  return {};
}

}  // namespace

TEST_F(RunCli, CorruptImageMidwayFailsCleanly) {
  TempDir t;
  fs::copy(seq(), t / "seq", fs::copy_options::recursive);
  // corrupt the 20th image listed in rgb.txt
  const std::string victim = listedFile(t / "seq" / "rgb.txt", 20);
  ASSERT_FALSE(victim.empty());
  writeText(t / "seq" / victim, "garbage");
  auto r = runCli("run --dataset '" + (t / "seq").string() + "' --settings '" + (t / "seq" / "settings.yaml").string() +
                  "' --out '" + (t / "out").string() + "' --quiet --sequential");
  expectOneLineError(r, "cannot read image");
  EXPECT_FALSE(fs::exists(t / "out" / "trajectory.txt"));
  EXPECT_FALSE(fs::exists(t / "out" / "stats.json"));
}

TEST_F(RunCli, UnusableImagesMidwayAreOneLineErrors) {
  // the 20th frame's colour or depth image made unusable: one line naming the file, exit 2, no
  // output files (a truncated PNG, depth of the wrong type, depth of the wrong size)
  struct Case {
    const char* what;
    std::function<void(const fs::path& seq)> spoil;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"truncated colour PNG",
       [](const fs::path& d) {
         const fs::path f = d / listedFile(d / "rgb.txt", 20);
         const std::string bytes = readText(f);
         writeText(f, bytes.substr(0, bytes.size() / 2));
       },
       "cannot read image"},
      {"8-bit depth",
       [](const fs::path& d) {
         cv::imwrite((d / listedFile(d / "depth.txt", 20)).string(), cv::Mat(240, 320, CV_8UC1, cv::Scalar(20)));
       },
       "16-bit single channel"},
      {"depth of another size",
       [](const fs::path& d) {
         cv::imwrite((d / listedFile(d / "depth.txt", 20)).string(), cv::Mat(120, 160, CV_16UC1, cv::Scalar(5000)));
       },
       "depth is 160x120 but the image is 320x240"},
  };
  for (const Case& c : cases) {
    TempDir t;
    fs::copy(seq(), t / "seq", fs::copy_options::recursive);
    fs::remove(t / "seq" / "associations.txt");  // pair by rgb.txt / depth.txt
    c.spoil(t / "seq");
    auto r = runCli("run --dataset '" + (t / "seq").string() + "' --settings '" + (t / "seq" / "settings.yaml").string() +
                    "' --out '" + (t / "out").string() + "' --quiet --sequential --vocab none");
    expectOneLineError(r, c.expect, c.what);
    EXPECT_FALSE(fs::exists(t / "out" / "trajectory.txt")) << c.what;
    EXPECT_FALSE(fs::exists(t / "out" / "stats.json")) << c.what;
  }
}

TEST(RunFeatureless, FeaturelessFramesAreLostThenFoundAgain) {
  // The robot's path, 170 frames at 320x240; frames 140-144 (driving on after its first turn)
  // all white, then all black (no features at all): tracked as lost, not an error, and once the
  // images come back the camera is relocalized in the map it had (more than 5 keyframes by then,
  // so no reset); with the sturdy fallback and with ORB-SLAM2's (which matches through the vocabulary)
  TempDir base;
  auto s = runCli("synth pioneer --out '" + (base / "seq").string() + "' --frames 170 --size 320x240 --quiet");
  ASSERT_EQ(s.exitCode, 0) << s.output;
  for (const std::string fallback : {"sturdy", "orbslam2"}) {
    for (const int value : {255, 0}) {
      TempDir t;
      fs::copy(base / "seq", t / "seq", fs::copy_options::recursive);
      for (int n = 141; n <= 145; ++n)
        cv::imwrite((t / "seq" / listedFile(t / "seq" / "rgb.txt", n)).string(),
                    cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(value)));
      auto r = runCli("run --dataset '" + (t / "seq").string() + "' --settings '" + (t / "seq" / "settings.yaml").string() +
                      "' --out '" + (t / "out").string() + "' --quiet --sequential --fallback " + fallback);
      ASSERT_EQ(r.exitCode, 0) << r.output;
      auto j = nlohmann::json::parse(readText(t / "out" / "stats.json"));
      const auto& pf = j["per_frame"];
      ASSERT_EQ(pf.size(), 170u);
      EXPECT_EQ(j["fallback"], fallback);
      for (int i = 140; i < 145; ++i) {
        EXPECT_FALSE(pf[i]["tracked"].get<bool>()) << "frame " << i << " value " << value;
        EXPECT_EQ(pf[i]["keypoints"], 0) << "frame " << i;
      }
      for (int i = 146; i < 170; ++i) EXPECT_TRUE(pf[i]["tracked"].get<bool>()) << "frame " << i << " value " << value;
      EXPECT_EQ(j["resets"], 0) << value;
      EXPECT_GE(j["relocalized"].get<int>(), 1) << value;
      std::printf("  %s, value %d: %d of 170 tracked, %d relocalized\n", fallback.c_str(), value,
                  j["tracked"].get<int>(), j["relocalized"].get<int>());
    }
  }
}

TEST(RunBlackout, AMapGivenUpAfterASecondLostIsMergedBackWhenTheCameraSeesItAgain) {
  // The robot's lap (430 frames at 320x240) with frames 140-184 black: 1.5 s without an image, so
  // RGB-D tracking gives up after a second and starts a new map where the images come back (at
  // the last pose it knew, 45 frames of driving behind). The old map is archived, not dropped; when
  // the lap returns to the start, loop closing recognizes it and merges it back, and the whole
  // trajectory is in one frame again. With --no-loop the two maps stay apart: the same alignment
  // leaves the first 140 frames 0.3 m off.
  TempDir t;
  auto s = runCli("synth pioneer --out '" + (t / "seq").string() + "' --size 320x240 --quiet");
  ASSERT_EQ(s.exitCode, 0) << s.output;
  for (int n = 141; n <= 185; ++n)
    cv::imwrite((t / "seq" / listedFile(t / "seq" / "rgb.txt", n)).string(), cv::Mat(240, 320, CV_8UC3, cv::Scalar::all(0)));
  double ate[2] = {0, 0};
  for (const bool loop : {true, false}) {
    const fs::path out = t / (loop ? "merged" : "apart");
    auto r = runCli("run --dataset '" + (t / "seq").string() + "' --settings '" + (t / "seq" / "settings.yaml").string() +
                    "' --out '" + out.string() + "' --quiet --sequential --interp off" + (loop ? "" : " --no-loop"));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    auto j = nlohmann::json::parse(readText(out / "stats.json"));
    EXPECT_EQ(j["resets"], 1) << loop;
    EXPECT_EQ(j["maps_archived"], 1) << loop;
    EXPECT_EQ(j["loop_closing"]["maps_merged"], loop ? 1 : 0);
    EXPECT_GE(j["tracked"].get<int>(), 380) << loop;  // all but the black frames (and a few after)
    auto e = runCli("eval '" + (t / "seq" / "groundtruth.txt").string() + "' '" + (out / "trajectory.txt").string() +
                    "' --json");
    ASSERT_EQ(e.exitCode, 0) << e.output;
    ate[loop ? 0 : 1] = nlohmann::json::parse(e.output)["rmse"].get<double>();
    if (loop) {
      const auto& merge = j["loop_closing"]["loops"][0];
      EXPECT_TRUE(merge["merge"].get<bool>());
      EXPECT_GE(merge["merged_keyframes"].get<int>(), 5);
    }
  }
  std::printf("  ATE merged %.4f m, maps apart %.4f m\n", ate[0], ate[1]);
  EXPECT_LT(ate[0], 0.02);
  EXPECT_GT(ate[1], 0.1);
}

namespace {

// Starts `interpslam run ARGS` with its output into log; returns the child's pid.
pid_t spawnRun(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> argv = {INTERPSLAM_CLI, "run"};
  argv.insert(argv.end(), args.begin(), args.end());
  const pid_t pid = ::fork();
  if (pid == 0) {
    FILE* f = std::freopen(log.c_str(), "w", stdout);
    if (!f || ::dup2(::fileno(stdout), 2) < 0) ::_exit(127);
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    ::execv(cargv[0], cargv.data());
    ::_exit(127);
  }
  return pid;
}

int waitStatus(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return status;
}

// Renders a 5-s sequence into t/seq, starts `run --realtime` on it (output into t/out, its log
// into t/log.txt), sends sig 2 s later and returns the wait status.
int runAndSignalAfterTwoSeconds(const TempDir& t, int sig) {
  auto r = runCli("synth slow-pan --out '" + (t / "seq").string() + "' --frames 150 --size 320x240 --quiet");
  EXPECT_EQ(r.exitCode, 0) << r.output;
  const pid_t pid = spawnRun({"--dataset", (t / "seq").string(), "--settings", (t / "seq" / "settings.yaml").string(),
                              "--out", (t / "out").string(), "--realtime", "--vocab", "none", "--quiet"},
                             t / "log.txt");
  EXPECT_GT(pid, 0);
  if (pid <= 0) return -1;
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ::kill(pid, sig);
  return waitStatus(pid);
}

}  // namespace

class RunInterrupt : public ::testing::TestWithParam<int> {};

TEST_P(RunInterrupt, WritesTheFramesSoFarAndSaysSo) {
  // a 5-s sequence fed at its own pace, stopped after 2 s: the outputs hold the frames done, the
  // run says it was interrupted (stats.json, one stderr line) and exits 128 + the signal
  const int sig = GetParam();
  TempDir t;
  const int status = runAndSignalAfterTwoSeconds(t, sig);
  const std::string log = readText(t / "log.txt");
  ASSERT_TRUE(WIFEXITED(status)) << "killed by the signal instead of stopping: " << log;
  EXPECT_EQ(WEXITSTATUS(status), 128 + sig) << log;
  const std::string name = sig == SIGINT ? "SIGINT" : "SIGTERM";
  EXPECT_NE(log.find("interpslam: run interrupted by " + name + " after "), std::string::npos) << log;
  auto j = nlohmann::json::parse(readText(t / "out" / "stats.json"));
  EXPECT_EQ(j["interrupted"], name);
  EXPECT_EQ(j["frames_planned"], 150);
  const std::size_t frames = j["frames"].get<std::size_t>();
  EXPECT_LT(frames, 150u);
  EXPECT_EQ(j["per_frame"].size(), frames);
  Trajectory traj = readTumTrajectory(t / "out" / "trajectory.txt");
  EXPECT_EQ(traj.size(), j["tracked"].get<std::size_t>());
  EXPECT_TRUE(fs::exists(t / "out" / "keyframes.txt"));
  for (const auto& e : fs::directory_iterator(t / "out"))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  std::printf("  %s after %zu of 150 frames, %zu poses written\n", name.c_str(), frames, traj.size());
}

INSTANTIATE_TEST_SUITE_P(Signals, RunInterrupt, ::testing::Values(SIGINT, SIGTERM),
                         [](const auto& info) { return info.param == SIGINT ? "Sigint" : "Sigterm"; });

TEST(RunKilled, SigkillLeavesNoHalfWrittenFile) {
  // outputs are written atomically at the end: a run killed midway leaves none of them
  TempDir t;
  const int status = runAndSignalAfterTwoSeconds(t, SIGKILL);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  for (const char* f : {"trajectory.txt", "keyframes.txt", "stats.json"}) EXPECT_FALSE(fs::exists(t / "out" / f)) << f;
}

TEST(RunInterruptDuringSetup, SigtermEndsARunThatHasNotReachedItsFirstFrame) {
  // setup (settings, dataset, vocabulary, model) polls no flag: a signal there must end the
  // process at once, not be caught and wait for a frame loop that may never begin. The settings
  // file is a FIFO nobody writes, so the run blocks opening it.
  TempDir t;
  auto r = runCli("synth slow-pan --out '" + (t / "seq").string() + "' --frames 10 --size 320x240 --quiet");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const fs::path fifo = t / "settings.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const pid_t pid = spawnRun({"--dataset", (t / "seq").string(), "--settings", fifo.string(), "--out",
                              (t / "out").string(), "--vocab", "none", "--quiet"},
                             t / "log.txt");
  ASSERT_GT(pid, 0);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  ::kill(pid, SIGTERM);
  const int status = waitStatus(pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "exited instead of ending by the signal: " << readText(t / "log.txt");
  EXPECT_EQ(WTERMSIG(status), SIGTERM);
  for (const char* f : {"trajectory.txt", "keyframes.txt", "stats.json"}) EXPECT_FALSE(fs::exists(t / "out" / f)) << f;
}

TEST(RunCliRollingShutter, AGlobalShutterRgbdRunEstimatesNoReadoutAndTracksAsUncorrected) {
  // RGB-D settings that do not name the shutter: the readout is estimated while tracking. On a
  // global-shutter render the estimate stays below the 3 ms under which nothing is corrected
  // (measured: at most 1.5 ms on the renders of docs/measurements.md), so the run is the one told
  // --readout-time 0, bit for bit
  TempDir dir;
  const fs::path seq = dir.path() / "gs";
  auto s = runCli("synth rpy --out '" + seq.string() + "' --frames 90 --size 320x240 --quiet");
  ASSERT_EQ(s.exitCode, 0) << s.output;
  ASSERT_EQ(readText(seq / "settings.yaml").find("Camera.readoutTime"), std::string::npos);
  std::string trajectory[2];
  for (int told : {0, 1}) {
    const fs::path out = dir.path() / ("run" + std::to_string(told));
    auto r = runCli("run --dataset '" + seq.string() + "' --out '" + out.string() + "' --interp off --sequential --quiet" +
                    (told ? " --readout-time 0" : ""));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    auto j = nlohmann::json::parse(readText(out / "stats.json"));
    EXPECT_EQ(j["readout_estimated"].get<bool>(), told == 0);
    EXPECT_EQ(j["readout_time"].get<double>(), 0.0);
    if (!told) {
      EXPECT_NE(r.output.find("rolling shutter estimated: none"), std::string::npos) << r.output;
      ASSERT_GE(j["readout_trace"].size(), 1u);
      for (const auto& step : j["readout_trace"]) EXPECT_LT(step[1].get<double>(), 0.003);
    }
    trajectory[told] = readText(out / "trajectory.txt");
  }
  EXPECT_EQ(trajectory[0], trajectory[1]);
}

TEST(RunCliRollingShutter, CorrectingTheReadoutTracksARollingShutterRenderBetter) {
  // A handheld roll / pitch / yaw render (about 1 rad/s) with a 25 ms rolling-shutter readout: its
  // settings name the readout, the run corrects for it (the summary and stats.json say so) and
  // tracks closer to the truth than the same run told the shutter is global (--readout-time 0).
  // Measured at seeds 1 / 2: 0.024 / 0.029 m against 0.033 / 0.040 m (a global-shutter render of the
  // same path: 0.009 m); from two intervals of rate the correction holds at this readout, from one
  // it fed back into the poses and lost the map (docs/how-it-works.md "Rolling shutter").
  TempDir dir;
  const fs::path seq = dir.path() / "rs";
  auto s = runCli("synth rpy --out '" + seq.string() + "' --frames 90 --size 320x240 --readout-time 0.025 --quiet");
  ASSERT_EQ(s.exitCode, 0) << s.output;
  double ate[2] = {0, 0};
  for (int corrected : {1, 0}) {
    const fs::path out = dir.path() / ("run" + std::to_string(corrected));
    auto r = runCli("run --dataset '" + seq.string() + "' --out '" + out.string() +
                    "' --interp off --sequential --quiet" + (corrected ? "" : " --readout-time 0"));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_EQ(r.output.find("rolling shutter corrected (readout 25 ms)") != std::string::npos, corrected == 1)
        << r.output;
    auto j = nlohmann::json::parse(readText(out / "stats.json"));
    EXPECT_DOUBLE_EQ(j["readout_time"].get<double>(), corrected ? 0.025 : 0.0);
    EXPECT_EQ(j["tracked"], 90);
    ate[corrected] = evalAteRmse(seq / "groundtruth.txt", out / "trajectory.txt");
  }
  EXPECT_LT(ate[1], 0.85 * ate[0]) << "corrected " << ate[1] << " m, uncorrected " << ate[0] << " m";
  // settings that say nothing of the shutter
  std::string yaml = readText(seq / "settings.yaml"), plain;
  std::istringstream lines(yaml);
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("Camera.readoutTime", 0) != 0) plain += line + "\n";
  const std::string unnamed = (dir.path() / "global.yaml").string();
  writeText(unnamed, plain);
  for (const std::string& flag : {std::string(""), std::string(" --readout-time auto")}) {
    // an RGB-D run estimates the readout while tracking (by default, or told auto): measured 23.6
    // ms of the true 25, and the run tracks better than uncorrected (measured 0.023 m)
    const fs::path out = dir.path() / ("auto" + std::to_string(flag.size()));
    auto r = runCli("run --dataset '" + seq.string() + "' --settings '" + unnamed + "' --out '" + out.string() +
                    "' --interp off --sequential --quiet" + flag);
    ASSERT_EQ(r.exitCode, 0) << r.output;
    EXPECT_NE(r.output.find(" ms, estimated)"), std::string::npos) << r.output;
    auto j = nlohmann::json::parse(readText(out / "stats.json"));
    EXPECT_TRUE(j["readout_estimated"].get<bool>());
    EXPECT_GT(j["readout_time"].get<double>(), 0.015) << flag;
    EXPECT_LT(j["readout_time"].get<double>(), 0.035) << flag;
    ASSERT_GE(j["readout_trace"].size(), 3u);  // a step every 10 frames that turn fast enough
    EXPECT_DOUBLE_EQ(j["readout_trace"].back()[1].get<double>(), j["readout_time"].get<double>());
    EXPECT_LT(evalAteRmse(seq / "groundtruth.txt", out / "trajectory.txt"), 0.9 * ate[0]) << flag;
  }
  {
    // a monocular run of the same settings takes a global shutter unless told auto
    const fs::path out = dir.path() / "mono";
    auto r = runCli("run --dataset '" + seq.string() + "' --settings '" + unnamed + "' --out '" + out.string() +
                    "' --mode mono --interp off --sequential --quiet --max-frames 20");
    ASSERT_EQ(r.exitCode, 0) << r.output;
    auto j = nlohmann::json::parse(readText(out / "stats.json"));
    EXPECT_FALSE(j["readout_estimated"].get<bool>());
    EXPECT_EQ(j["readout_time"].get<double>(), 0.0);
  }
  // a readout longer than a frame interval, or not a number: one error line, exit 2
  for (const std::string& bad : {std::string("0.05"), std::string("fast")}) {
    TempDir t;
    auto r = runCli("run --dataset '" + seq.string() + "' --out '" + (t / "out").string() +
                    "' --quiet --readout-time " + bad);
    expectOneLineError(r, "--readout-time", bad);
    EXPECT_FALSE(fs::exists(t / "out"));
  }
  TempDir t;
  expectOneLineError(runCli("synth rpy --out '" + (t / "x").string() + "' --frames 3 --readout-time 0.2 --quiet"),
                     "--readout-time");
}
