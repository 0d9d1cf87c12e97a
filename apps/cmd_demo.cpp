// interpslam demo: renders the embedded synthetic rotating sequence (by default `pioneer`: an RGB-D
// robot camera in a textured room that turns on the spot at 0.10 rad/frame with abrupt starts and
// stops, with motion blur and noise; `--scenario spin` for the handheld bursts, `street-turns` for a
// monocular car camera in a street with fast 90-degree turns), runs SLAM on it
// with each interpolation policy (default: off, the ORB-SLAM2 baseline, and adaptive) and prints
// the evaluation against the exact ground truth, for one seed or several (`--seeds 1,2,3`: each
// seed is another room texture and noise; the table then ends with the mean over the seeds).
// Besides the ATE over every frame a policy tracked, it gives the ATE over the frames that every
// policy tracked (a policy that loses the hard frames is not rewarded for it).
// Everything it needs is generated here: no download, no dataset.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "commands.hpp"
#include "eval/ate.hpp"
#include "eval/report.hpp"
#include "eval/rpe.hpp"
#include "interpolation/interpolator.hpp"
#include "interpolation/scheduler.hpp"
#include "io/trajectory.hpp"
#include "run/compare.hpp"
#include "run/sequence_runner.hpp"
#include "synth/sequence_writer.hpp"
#include "util/progress.hpp"
#include "util/shipped_file.hpp"

namespace interpslam::cli {

namespace {

struct DemoOptions {
  std::filesystem::path out = "build/demo";
  std::string scenario = "pioneer";
  int frames = 0;  // 0: the scenario's default
  double start = 0.0;  // script position of frame 0
  std::vector<std::uint64_t> seeds = {1};
  std::vector<std::string> policies = {"off", "adaptive"};
  std::string interpolator = "flow";
  double rate = 0.0;    // 0: the scenario's default
  int blur = -1;        // -1: the scenario's demo default
  double noise = -1.0;  // -1: the scenario's demo default
  double exposure = 0.5;
  int burstFrames = 0, burstOnset = 40, burstRamp = 0;  // spin's sustained bursts
  std::string texture = "colourful";
  double roomScale = 1.0;
  bool threaded = false;
  std::string allowKeyframes;  // yes|no; empty: the settings' default
  std::string fallback = "sturdy";
  bool realtime = false;
  std::string windows;         // "111-141,233-268": frame ranges for a windowed RPE rot
  bool quiet = false;
};

struct Row {
  std::string policy;
  std::uint64_t seed = 0;
  RunSummary run;
  AteResult ate;
  double commonRmse = 0;
  std::size_t commonFrames = 0;
  double commonRpeRotDeg = 0;  // RPE rotation (rmse, deg) between consecutive common frames
  double commonAteRotDeg = 0;  // ATE rotation (rmse, deg) over the common frames
  double windowRpeRotDeg = 0;  // RPE rotation (rmse, deg) over consecutive common frames inside --windows
  std::size_t windowPairs = 0;
};

// "A-B,C-D": frame ranges [A, B] (the pairs A->A+1 .. B-1->B). Throws Error naming --windows.
std::vector<std::pair<int, int>> parseWindows(const std::string& text) {
  std::vector<std::pair<int, int>> out;
  if (text.empty()) return out;
  const std::string usage = "--windows: expected frame ranges FIRST-LAST separated by commas (e.g. 111-141,233-268), got '" + text + "'";
  std::size_t p = 0;
  while (p <= text.size()) {
    std::size_t q = text.find(',', p);
    if (q == std::string::npos) q = text.size();
    const std::string part = text.substr(p, q - p);
    const std::size_t dash = part.find('-');
    if (dash == std::string::npos || dash == 0 || dash + 1 >= part.size()) throw Error(usage);
    int a = 0, b = 0;
    try {
      std::size_t na = 0, nb = 0;
      a = std::stoi(part.substr(0, dash), &na);
      b = std::stoi(part.substr(dash + 1), &nb);
      if (na != dash || nb != part.size() - dash - 1) throw Error(usage);
    } catch (const std::logic_error&) {
      throw Error(usage);
    }
    if (a < 0 || b <= a) throw Error(usage + ": each range needs 0 <= FIRST < LAST");
    out.emplace_back(a, b);
    p = q + 1;
  }
  return out;
}

long long stampKey(double t) { return std::llround(t * 1e6); }

int runDemo(const DemoOptions& o) {
  namespace fs = std::filesystem;
  if (o.frames != 0 && o.frames < 30) throw Error("--frames: the demo needs at least 30 frames");
  if (!(o.start >= 0 && o.start <= 1e6)) throw Error("--start: expected 0 or more frames into the script");
  if (!o.allowKeyframes.empty() && o.allowKeyframes != "yes" && o.allowKeyframes != "no")
    throw Error("--allow-keyframes: expected yes or no, got '" + o.allowKeyframes + "'");
  if (o.fallback != "sturdy" && o.fallback != "orbslam2")
    throw Error("--fallback: expected sturdy or orbslam2, got '" + o.fallback + "'");
  if (o.realtime && !o.threaded) throw Error("--realtime: needs --threaded (local mapping on its own thread)");
  const ScenarioKind kind = parseScenarioKind(o.scenario);
  if (kind == ScenarioKind::SlowPan)
    throw Error("--scenario: the demo runs pioneer, spin, rpy (RGB-D) or street-turns (monocular)");
  const bool street = kind == ScenarioKind::StreetTurns;
  if (o.seeds.empty()) throw Error("--seeds: give at least one seed");
  if (std::set<std::uint64_t>(o.seeds.begin(), o.seeds.end()).size() != o.seeds.size())
    throw Error("--seeds: a seed is given twice");
  if (o.policies.empty()) throw Error("--policies: give at least one policy");
  for (const auto& p : o.policies) {
    try {
      parseInterpolationPolicy(p);
    } catch (const Error&) {
      throw Error("--policies: '" + p + "' is not one of off, paper, always, adaptive");
    }
  }
  {
    const auto& names = interpolatorNames();
    if (std::find(names.begin(), names.end(), o.interpolator) == names.end())
      throw Error("--interpolator: '" + o.interpolator + "' is not one of blend, flow, sepconv");
  }
  if (std::set<std::string>(o.policies.begin(), o.policies.end()).size() != o.policies.size())
    throw Error("--policies: a policy is given twice");
  if (o.blur != -1 && (o.blur < 1 || o.blur > 64)) throw Error("--blur: samples must be in 1..64 (1: no blur)");
  if (o.noise != -1.0 && !(o.noise >= 0 && o.noise <= 100)) throw Error("--noise: sigma must be in 0..100");
  const std::vector<std::pair<int, int>> windows = parseWindows(o.windows);

  std::vector<Row> rows;
  // the runs as a comparison (compare's tables and report.html in OUT): one sequence a seed
  ComparePlan plan;
  plan.out = fs::absolute(o.out);
  plan.configs = o.policies;
  const fs::path self = currentExecutable("demo");
  for (std::uint64_t seed : o.seeds) {
    const fs::path base = o.seeds.size() == 1 ? o.out : o.out / ("seed" + std::to_string(seed));
    const fs::path seq = base / o.scenario;
    ScenarioOptions so;
    so.frames = o.frames;
    so.start = o.start;
    so.seed = seed;
    so.rate = o.rate;
    so.noiseSigma = o.noise >= 0 ? o.noise : kind == ScenarioKind::Spin ? 2.0 : 1.0;
    so.blurSamples = o.blur >= 1 ? o.blur : kind == ScenarioKind::Spin ? 5 : street ? 1 : 3;
    so.exposure = o.exposure;
    so.burstFrames = o.burstFrames;
    so.burstOnset = o.burstOnset;
    so.burstRamp = o.burstRamp;
    so.texture = parseRoomTexture(o.texture);
    so.roomScale = o.roomScale;
    Scenario scenario(kind, so);
    if (scenario.frames() < 30)
      throw Error("--start: leaves " + std::to_string(scenario.frames()) + " frames, the demo needs at least 30");
    for (const auto& [a, b] : windows)
      if (b >= scenario.frames())
        throw Error("--windows: frame " + std::to_string(b) + " is past the last frame (" +
                    std::to_string(scenario.frames() - 1) + ")");
    std::printf("interpslam demo: rendering the synthetic rotating sequence '%s' (seed %llu, %d frames, %dx%d, "
                "turns at %.2f rad/frame, blur %d, noise %.1f) into %s\n",
                o.scenario.c_str(), static_cast<unsigned long long>(seed), scenario.frames(), scenario.camera().width,
                scenario.camera().height, scenario.rate(), so.blurSamples, so.noiseSigma, seq.string().c_str());
    std::fflush(stdout);
    SequenceSummary sum;
    {
      Progress progress("render", static_cast<std::size_t>(scenario.frames()), o.quiet);
      sum = writeSequence(scenario, seq, street ? SequenceLayout::Kitti : SequenceLayout::Tum,
                          [&](int done, int) { progress.update(done); });
    }
    std::printf("  rendered at %.1f frames/s; path %.2f m, max rotation %.3f rad/frame\n", sum.renderFps,
                sum.pathLength, sum.maxRotationPerFrame);

    const fs::path gtFile = street ? seq / "poses.txt" : seq / "groundtruth.txt";
    CompareSequence cs;
    cs.name = o.seeds.size() == 1 ? o.scenario : o.scenario + "-seed" + std::to_string(seed);
    cs.dataset = fs::absolute(seq);
    cs.settings = cs.dataset / "settings.yaml";
    cs.groundTruth = fs::absolute(gtFile);
    cs.groundTruthFormat = street ? "kitti" : "tum";
    if (street) cs.groundTruthTimes = cs.dataset / "times.txt";
    plan.sequences.push_back(cs);
    Trajectory gt = street ? readKittiTrajectory(gtFile, seq / "times.txt") : readTumTrajectory(gtFile);
    // monocular runs have no scale: aligned with a similarity
    const AlignMode align = street ? AlignMode::Sim3 : AlignMode::Se3;
    std::vector<Row> seedRows;
    std::map<std::string, Trajectory> estimates;
    for (const std::string& policy : o.policies) {
      RunOptions ro;
      ro.dataset = seq;
      ro.settings = seq / "settings.yaml";
      ro.out = base / ("run-" + policy);
      ro.sequential = !o.threaded;
      ro.mode = street ? "mono" : "rgbd";
      ro.seed = seed;
      ro.quiet = o.quiet;
      ro.policy = policy;
      ro.interpolator = o.interpolator;
      if (!o.allowKeyframes.empty()) ro.allowKeyframes = o.allowKeyframes == "yes";
      ro.fallback = o.fallback;
      ro.realtime = o.realtime;
      std::printf("running SLAM (%s, interpolation %s) ...\n", street ? "monocular" : "RGB-D", policy.c_str());
      std::fflush(stdout);
      Row r;
      r.policy = policy;
      r.seed = seed;
      r.run = runSequence(ro);
      {
        // the equivalent `interpslam run` command, recorded as compare would
        CompareRun cr;
        cr.sequence = plan.sequences.size() - 1;
        cr.config = policy;
        cr.dir = fs::absolute(ro.out);
        cr.argv = {self.string(), "run", "--dataset", cs.dataset.string(), "--settings", cs.settings.string(),
                   "--out", cr.dir.string(), "--interp", policy, "--mode", ro.mode, "--seed", std::to_string(seed),
                   "--interpolator", o.interpolator, "--quiet"};
        if (ro.sequential) cr.argv.push_back("--sequential");
        if (ro.realtime) cr.argv.push_back("--realtime");
        if (!o.allowKeyframes.empty()) cr.argv.insert(cr.argv.end(), {"--allow-keyframes", o.allowKeyframes});
        cr.argv.insert(cr.argv.end(), {"--fallback", o.fallback});
        recordRunCommand(cr);
        plan.runs.push_back(cr);
      }
      estimates[policy] = readTumTrajectory(r.run.trajectoryFile);
      r.ate = computeAte(gt, estimates[policy], align);
      writeSvgPlot(ro.out / "trajectory.svg", gt, r.ate, o.scenario + ", interpolation " + policy);
      seedRows.push_back(std::move(r));
    }
    // the frames every policy tracked
    std::set<long long> common;
    for (const auto& p : estimates.begin()->second) common.insert(stampKey(p.timestamp));
    for (const auto& [policy, est] : estimates) {
      std::set<long long> mine;
      for (const auto& p : est) mine.insert(stampKey(p.timestamp));
      for (auto it = common.begin(); it != common.end();) it = mine.count(*it) ? std::next(it) : common.erase(it);
    }
    for (Row& r : seedRows) {
      Trajectory e;
      for (const auto& p : estimates[r.policy])
        if (common.count(stampKey(p.timestamp))) e.push_back(p);
      r.commonFrames = e.size();
      if (e.size() >= 3) {
        const AteResult a = computeAte(gt, e, align);
        r.commonRmse = a.stats.rmse;
        r.commonAteRotDeg = a.rotationDeg.rmse;
        r.commonRpeRotDeg = computeRpe(gt, e, a.matches).rotationDeg.rmse;
      }
      if (!windows.empty()) {
        std::map<long long, SE3> byStamp;
        for (const auto& p : e) byStamp[stampKey(p.timestamp)] = p.T_wc;
        double sum = 0;
        for (const auto& [wa, wb] : windows)
          for (int i = wa; i < wb && i + 1 < static_cast<int>(gt.size()); ++i) {
            auto e0 = byStamp.find(stampKey(gt[i].timestamp)), e1 = byStamp.find(stampKey(gt[i + 1].timestamp));
            if (e0 == byStamp.end() || e1 == byStamp.end()) continue;
            const Eigen::Matrix3d relGt = gt[i].T_wc.R.transpose() * gt[i + 1].T_wc.R;
            const Eigen::Matrix3d relEst = e0->second.R.transpose() * e1->second.R;
            const double ang = rotationAngle(relGt.transpose() * relEst) * 180.0 / 3.14159265358979323846;
            sum += ang * ang;
            ++r.windowPairs;
          }
        r.windowRpeRotDeg = r.windowPairs ? std::sqrt(sum / r.windowPairs) : 0.0;
      }
      rows.push_back(std::move(r));
    }
    std::printf("\n");
  }

  std::printf("%-10s %5s %10s %5s %7s %11s %10s %16s %12s %12s %9s\n", "policy", "seed", "tracked", "lost", "resets",
              "synthesized", "ATE rmse", "ATE common (n)", "ATE rot", "RPE rot", "track ms");
  for (const auto& r : rows)
    std::printf("%-10s %5llu %6zu/%-3zu %5zu %7zu %11zu %8.4f m %8.4f m (%3zu) %8.3f deg %8.3f deg %9.1f\n",
                r.policy.c_str(), static_cast<unsigned long long>(r.seed), r.run.tracked, r.run.frames, r.run.lost,
                r.run.resets, r.run.synthesizedFrames, r.ate.stats.rmse, r.commonRmse, r.commonFrames,
                r.commonAteRotDeg, r.commonRpeRotDeg, r.run.trackingMs.median);
  if (o.seeds.size() > 1) {
    std::printf("mean over %zu seeds:\n", o.seeds.size());
    for (const auto& policy : o.policies) {
      double tracked = 0, frames = 0, lost = 0, resets = 0, synth = 0, ate = 0, common = 0, rot = 0, rpe = 0, n = 0;
      for (const auto& r : rows)
        if (r.policy == policy) {
          tracked += r.run.tracked;
          frames += r.run.frames;
          lost += r.run.lost;
          resets += r.run.resets;
          synth += r.run.synthesizedFrames;
          ate += r.ate.stats.rmse;
          common += r.commonRmse;
          rot += r.commonAteRotDeg;
          rpe += r.commonRpeRotDeg;
          ++n;
        }
      std::printf("%-10s %5s %6.1f/%-3.0f %5.1f %7.1f %11.1f %8.4f m %8.4f m       %8.3f deg %8.3f deg\n",
                  policy.c_str(), "mean", tracked / n, frames / n, lost / n, resets / n, synth / n, ate / n, common / n,
                  rot / n, rpe / n);
    }
  }
  if (!windows.empty()) {
    std::printf("RPE rot over consecutive common frames inside --windows %s:\n", o.windows.c_str());
    for (const auto& r : rows)
      std::printf("%-10s %5llu %8.3f deg (%zu pairs)\n", r.policy.c_str(), static_cast<unsigned long long>(r.seed),
                  r.windowRpeRotDeg, r.windowPairs);
    if (o.seeds.size() > 1)
      for (const auto& policy : o.policies) {
        double sum = 0;
        std::size_t n = 0;
        for (const auto& r : rows)
          if (r.policy == policy) {
            sum += r.windowRpeRotDeg * r.windowRpeRotDeg * r.windowPairs;
            n += r.windowPairs;
          }
        std::printf("%-10s %5s %8.3f deg (%zu pairs, rms over all seeds)\n", policy.c_str(), "all",
                    n ? std::sqrt(sum / n) : 0.0, n);
      }
  }
  std::printf("(off: no interpolation, the ORB-SLAM2 baseline; paper: one synthesized frame after a frame\n"
              " that rotated more than beta = 0.03 rad/frame; always: one between every pair; adaptive: enough\n"
              " synthesized frames for steps of at most beta from the predicted rotation, and a failed frame\n"
              " retried through 1, 2, 4 of them. ATE common: over the frames every policy tracked; ATE rot:\n"
              " orientation error over them after the same alignment; RPE rot: rotation error between\n"
              " consecutive ones. Interpolator: %s; synthesized keyframes: %s; reference-keyframe\n"
              " fallback of every policy, off included: %s)\n",
              o.interpolator.c_str(), o.allowKeyframes.empty() ? "yes (the default)" : o.allowKeyframes.c_str(),
              o.fallback == "sturdy" ? "sturdy (the default; --fallback orbslam2: ORB-SLAM2's)" : "ORB-SLAM2's");
  // compare's results of the same runs: tables and the HTML report (`compare --collect OUT` rebuilds them)
  writePlan(plan);
  collectComparison(plan);
  const fs::path first = o.seeds.size() == 1 ? o.out : o.out / ("seed" + std::to_string(o.seeds.front()));
  std::printf("\nreport: %s (trajectories, error over time, theta and inliers per frame; tables in table.md)\n",
              (plan.out / "report.html").string().c_str());
  std::printf("\noutputs: %s/run-*/ (trajectory.txt, stats.json, trajectory.svg); evaluate any run with\n"
              "  interpslam eval %s %s/run-%s/trajectory.txt%s\n",
              (o.seeds.size() == 1 ? o.out : o.out / "seed*").string().c_str(),
              (first / o.scenario / (street ? "poses.txt" : "groundtruth.txt")).string().c_str(),
              first.string().c_str(), o.policies.front().c_str(),
              street ? (" --gt-times " + (first / o.scenario / "times.txt").string() + " --align sim3").c_str() : "");
  return 0;
}

}  // namespace

void addDemoCommand(CLI::App& root, Commands& cmds) {
  auto* app = root.add_subcommand("demo", "Render the embedded synthetic rotating sequence, run SLAM on it, evaluate");
  auto o = std::make_shared<DemoOptions>();
  app->add_option("--out", o->out, "Output folder (default build/demo)");
  app->add_option("--scenario", o->scenario, "pioneer (default), spin, rpy (RGB-D) or street-turns (monocular)");
  app->add_option("--frames", o->frames, "Frames to render (default: the scenario's)");
  app->add_option("--seeds,--seed", o->seeds, "Scene and noise seeds, comma separated (default 1)")->delimiter(',');
  app->add_option("--policies", o->policies, "Interpolation policies to compare (default off,adaptive)")
      ->delimiter(',');
  app->add_option("--interpolator", o->interpolator, "blend|flow|sepconv (default flow)");
  app->add_option("--rate", o->rate, "Peak yaw rate of the turns, rad/frame (default: the scenario's, 0.10)");
  app->add_option("--start", o->start, "Begin this many frames into the scenario's script (default 0)");
  app->add_option("--blur", o->blur, "Motion blur samples (default 3 for pioneer and rpy, 5 for spin; 1: sharp)");
  app->add_option("--noise", o->noise, "Image noise sigma, grey levels (default 1 for pioneer and rpy, 2 for spin)");
  app->add_option("--exposure", o->exposure, "Exposure for --blur, in frame intervals, 0..1 (default 0.5)");
  app->add_option("--burst-frames", o->burstFrames,
                  "spin: sustained bursts of this many frames at --rate instead of the scripted ones (0: scripted)");
  app->add_option("--burst-onset", o->burstOnset, "spin with --burst-frames: slow frames before each burst (default 40)");
  app->add_option("--texture", o->texture,
                  "room scenarios: colourful (dense saturated shapes, the default) or plain (painted walls, faint "
                  "shading, sparse shapes)");
  app->add_option("--room-scale", o->roomScale,
                  "room scenarios: the room's width and length times this, 0.5..4 (default 1: 6 x 5 m)");
  app->add_option("--burst-ramp", o->burstRamp,
                  "spin with --burst-frames: frames over which each burst's rate ramps up (default 0: sudden)");
  app->add_flag("--threaded", o->threaded,
                "Local mapping in its own thread (real-time behaviour; runs then vary) instead of inline");
  app->add_option("--allow-keyframes", o->allowKeyframes,
                  "yes|no: may synthesized frames become keyframes (default: the settings')");
  app->add_flag("--realtime", o->realtime,
                "With --threaded: feed frames at the sequence's own rate, as a live camera would");
  app->add_option("--fallback", o->fallback,
                  "sturdy|orbslam2: the reference-keyframe fallback when the motion model fails (default sturdy)");
  app->add_option("--windows", o->windows,
                  "Frame ranges FIRST-LAST, comma separated (e.g. 111-141,233-268): also report the RPE rot inside them");
  app->add_flag("--quiet", o->quiet, "No progress lines");
  cmds.push_back({app, [o, app] {
                    // the defaults are sentinels (-1, 0): a given value is checked as given
                    if (app->count("--blur") && !(o->blur >= 1 && o->blur <= 64))
                      throw Error("--blur: samples must be in 1..64 (1: no blur)");
                    if (app->count("--noise") && !(o->noise >= 0 && o->noise <= 100))
                      throw Error("--noise: sigma must be in 0..100");
                    if (app->count("--rate") && !(o->rate > 0))
                      throw Error("--rate: must be positive (rad/frame)");
                    if (app->count("--frames") && o->frames < 30)
                      throw Error("--frames: the demo needs at least 30 (got " + std::to_string(o->frames) + ")");
                    return runDemo(*o);
                  }});
}

}  // namespace interpslam::cli
