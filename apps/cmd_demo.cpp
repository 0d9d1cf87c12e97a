// interpslam demo: renders the embedded synthetic rotating sequence (by default `pioneer`: an RGB-D
// robot camera in a textured room that turns on the spot at 0.10 rad/frame with abrupt starts and
// stops, with motion blur and noise; `--scenario spin` for the handheld bursts), runs SLAM on it
// without and with interpolation and prints the evaluation against the exact ground truth.
// Everything it needs is generated here: no download, no dataset.
#include <cstdio>

#include "commands.hpp"
#include "eval/ate.hpp"
#include "eval/report.hpp"
#include "io/trajectory.hpp"
#include "slam/sequence_runner.hpp"
#include "synth/sequence_writer.hpp"
#include "util/progress.hpp"

namespace interpslam::cli {

namespace {

struct DemoOptions {
  std::filesystem::path out = "build/demo";
  std::string scenario = "pioneer";
  int frames = 0;  // 0: the scenario's default
  std::uint64_t seed = 1;
  double rate = 0.0;  // 0: the scenario's default
  bool quiet = false;
};

int runDemo(const DemoOptions& o) {
  namespace fs = std::filesystem;
  if (o.frames != 0 && o.frames < 30) throw Error("--frames: the demo needs at least 30 frames");
  const ScenarioKind kind = parseScenarioKind(o.scenario);
  if (kind != ScenarioKind::Pioneer && kind != ScenarioKind::Spin)
    throw Error("--scenario: the demo runs pioneer or spin (RGB-D rotating sequences)");
  fs::path seq = o.out / o.scenario;
  ScenarioOptions so;
  so.frames = o.frames;
  so.seed = o.seed;
  so.rate = o.rate;
  so.noiseSigma = kind == ScenarioKind::Pioneer ? 1.0 : 2.0;
  so.blurSamples = kind == ScenarioKind::Pioneer ? 3 : 5;
  Scenario scenario(kind, so);
  std::printf("interpslam demo: rendering the synthetic rotating sequence '%s' (%d frames, 640x480, "
              "turns at %.2f rad/frame, motion blur, noise) into %s\n",
              o.scenario.c_str(), scenario.frames(), scenario.rate(), seq.string().c_str());
  std::fflush(stdout);
  SequenceSummary sum;
  {
    Progress progress("render", static_cast<std::size_t>(scenario.frames()), o.quiet);
    sum = writeSequence(scenario, seq, SequenceLayout::Tum, [&](int done, int) { progress.update(done); });
  }
  std::printf("  rendered at %.1f frames/s; path %.2f m, max rotation %.3f rad/frame\n\n", sum.renderFps,
              sum.pathLength, sum.maxRotationPerFrame);

  Trajectory gt = readTumTrajectory(seq / "groundtruth.txt");
  struct Row {
    std::string name;
    RunSummary run;
    AteResult ate;
  };
  std::vector<Row> rows;
  // the ORB-SLAM2-style baseline, then the paper's method with our adaptive scheduling
  const std::vector<std::string> policies = {"off", "adaptive"};
  for (const std::string& policy : policies) {
    RunOptions ro;
    ro.dataset = seq;
    ro.settings = seq / "settings.yaml";
    ro.out = o.out / ("run-" + policy);
    ro.sequential = true;
    ro.seed = o.seed;
    ro.quiet = o.quiet;
    ro.policy = policy;
    std::printf("running SLAM (RGB-D, interpolation %s) ...\n", policy.c_str());
    std::fflush(stdout);
    RunSummary rs = runSequence(ro);
    Trajectory est = readTumTrajectory(rs.trajectoryFile);
    AteResult ate = computeAte(gt, est, AlignMode::Se3);
    writeSvgPlot(ro.out / "trajectory.svg", gt, ate, o.scenario + ", interpolation " + policy);
    rows.push_back({policy, rs, ate});
  }
  std::printf("\n%-14s %10s %6s %7s %12s %12s %12s %14s\n", "interpolation", "tracked", "lost", "resets", "ATE rmse",
              "ATE max", "synthesized", "track ms (med)");
  for (const auto& r : rows)
    std::printf("%-14s %6zu/%-3zu %6zu %7zu %10.4f m %10.4f m %12zu %14.1f\n", r.name.c_str(), r.run.tracked,
                r.run.frames, r.run.lost, r.run.resets, r.ate.stats.rmse, r.ate.stats.max, r.run.synthesizedFrames,
                r.run.trackingMs.median);
  std::printf("(off: the ORB-SLAM2 baseline; adaptive: frames synthesized by optical flow when the predicted\n"
              " rotation exceeds beta = 0.03 rad/frame, and a failed frame retried through 1, 2, 4 of them)\n");
  std::printf("\noutputs: %s/run-*/ (trajectory.txt, stats.json, trajectory.svg); evaluate any run with\n"
              "  interpslam eval %s %s/run-off/trajectory.txt\n",
              o.out.string().c_str(), (seq / "groundtruth.txt").string().c_str(), o.out.string().c_str());
  return 0;
}

}  // namespace

void addDemoCommand(CLI::App& root, Commands& cmds) {
  auto* app = root.add_subcommand("demo", "Render the embedded synthetic rotating sequence, run SLAM on it, evaluate");
  auto o = std::make_shared<DemoOptions>();
  app->add_option("--out", o->out, "Output folder (default build/demo)");
  app->add_option("--scenario", o->scenario, "pioneer (default) or spin");
  app->add_option("--frames", o->frames, "Frames to render (default: the scenario's)");
  app->add_option("--seed", o->seed, "Scene and noise seed (default 1)");
  app->add_option("--rate", o->rate, "Peak yaw rate of the turns, rad/frame (default: the scenario's, 0.10)");
  app->add_flag("--quiet", o->quiet, "No progress lines");
  cmds.push_back({app, [o] { return runDemo(*o); }});
}

}  // namespace interpslam::cli
