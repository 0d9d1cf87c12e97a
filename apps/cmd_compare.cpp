// interpslam compare: every interpolation configuration on every sequence (each a child
// `interpslam run`), evaluated against the ground truth into one table (src/run/compare.hpp).
// Arguments after `--` go to every run as given (`compare ... -- --max-frames 100 --mode mono`).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "run/compare.hpp"
#include "util/atomic_file.hpp"
#include "util/interrupt.hpp"
#include "util/shipped_file.hpp"

namespace interpslam::cli {

namespace {

struct CompareArgs {
  std::vector<std::string> datasets;
  std::string configs = "off,paper,always,adaptive";
  std::string interpolator;
  int repeat = 1;
  int jobs = 1;
  bool threaded = false;
  long long seed = 0;
  std::string settings;
  std::string out;
  std::string emitJobs;
  std::string emitSlurm;
  std::string collect;
  std::string preset;
  std::string dataRoot;
  bool quiet = false;
  std::vector<std::string> runArgs;
};

// The options compare sets itself on every run.
const char* const kSetByCompare[] = {"--dataset",      "--settings",   "--out",  "--interp",
                                     "--interpolator", "--sequential", "--seed", "--quiet"};

// The pass-through arguments must be ones `run` accepts: parsed (not run) by a `run` command of
// its own, so that a typo is one error line before anything runs.
void checkRunArgs(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    const std::string name = a.substr(0, a.find('='));
    if (name == "--help" || name == "-h")
      throw Error("-- " + name + ": for run's options see `interpslam run --help`");
    for (const char* own : kSetByCompare)
      if (name == own)
        throw Error("-- " + name + ": compare sets " + name +
                    " on every run itself (use compare's own option)");
  }
  CLI::App root;
  Commands cmds;
  addRunCommand(root, cmds);
  std::vector<std::string> argv = {"interpslam", "run", "--dataset", "d", "--settings", "s", "--out", "o"};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<const char*> cargv;
  for (const auto& s : argv) cargv.push_back(s.c_str());
  try {
    root.parse(static_cast<int>(cargv.size()), cargv.data());
  } catch (const CLI::ParseError& e) {
    throw Error(std::string("arguments for run after --: ") + e.what());
  }
}

int printCollected(const ComparePlan& plan) {
  const CompareResults results = evaluatePlan(plan);
  const std::string table = writeResults(plan, results);
  std::printf("%s\nwrote %s, results.csv, table.md, report.html\n", table.c_str(),
              (plan.out / "results.json").string().c_str());
  return allRunsSucceeded(results) ? 0 : kCompareSomeRunsFailed;
}

int runCompare(const CompareArgs& a, const CLI::App& app) {
  if (!a.collect.empty()) {
    for (const char* o : {"--dataset", "--out", "--emit-jobs", "--emit-slurm", "--configs", "--repeat", "--settings",
                          "--interpolator", "--threaded", "--seed", "--jobs", "--preset", "--data-root"})
      if (app.count(o)) throw Error(std::string("--collect: takes the output folder only, not ") + o);
    if (!a.runArgs.empty()) throw Error("--collect: takes no arguments for run");
    return printCollected(readPlan(a.collect));
  }
  if (a.out.empty()) throw Error("--out: required (the output folder), unless --collect OUT");
  if (a.seed < 0) throw Error("--seed: must be non-negative, got " + std::to_string(a.seed));
  CompareOptions o;
  for (const auto& d : a.datasets) o.datasets.emplace_back(d);
  o.configs = parseConfigList(a.configs);
  std::vector<std::string> presetRunArgs;
  if (!a.preset.empty() || app.count("--data-root")) {
    if (a.preset.empty()) throw Error("--data-root: needs --preset paper-kitti|paper-tum");
    if (!a.datasets.empty()) throw Error("--preset: takes its sequences from --data-root, not --dataset");
    const PresetSelection sel = selectPreset(a.preset, a.dataRoot);
    for (const PresetSequence& s : sel.found) {
      o.datasets.push_back(s.dataset);
      o.extras.push_back({s.name, s.settings, s.groundTruth, s.published});
    }
    if (!app.count("--configs")) o.configs = sel.configs;
    o.missing = sel.missing;
    o.missingFrom = a.dataRoot;
    presetRunArgs = sel.runArgs;
    for (const auto& r : a.runArgs)
      if (r.rfind("--beta", 0) == 0) presetRunArgs.clear();  // the user's beta instead of the paper's
    if (!sel.missing.empty() && !a.quiet) {
      std::string names;
      for (const auto& m : sel.missing) names += (names.empty() ? "" : ", ") + m;
      std::fprintf(stderr, "interpslam compare: %s: %zu of its sequences found under %s; not there: %s\n",
                   a.preset.c_str(), sel.found.size(), a.dataRoot.c_str(), names.c_str());
    }
  }
  o.interpolator = a.interpolator;
  o.repeat = a.repeat;
  o.jobs = a.jobs;
  o.threaded = a.threaded;
  o.seed = static_cast<std::uint64_t>(a.seed);
  o.settings = a.settings;
  o.out = a.out;
  o.quiet = a.quiet;
  o.runArgs = presetRunArgs;
  o.runArgs.insert(o.runArgs.end(), a.runArgs.begin(), a.runArgs.end());
  checkRunArgs(o.runArgs);
  if (!a.emitJobs.empty() && !a.emitSlurm.empty())
    throw Error("--emit-slurm: writes its own jobs file (OUT/jobs.txt); not with --emit-jobs");
  for (const auto& [option, file] : {std::pair{"--emit-jobs", a.emitJobs}, std::pair{"--emit-slurm", a.emitSlurm}}) {
    if (file.empty()) continue;
    const auto folder = std::filesystem::absolute(file).parent_path();
    if (!std::filesystem::is_directory(folder))
      throw Error(std::string(option) + ": " + file + ": folder " + folder.string() + " not found");
  }
  o.executable = currentExecutable("compare");
  const ComparePlan plan = planComparison(o);  // every check; nothing written before

  writePlan(plan);
  const std::vector<const CompareRun*> pending = prepareRuns(plan);
  if (!a.emitJobs.empty()) {
    std::string lines;
    for (const CompareRun* r : pending) lines += jobLine(*r) + "\n";
    writeFileAtomic(a.emitJobs, lines);
    std::printf("wrote %zu job lines to %s (%zu of %zu runs already finished) and %s\n", pending.size(),
                a.emitJobs.c_str(), plan.runs.size() - pending.size(), plan.runs.size(),
                (plan.out / "compare.json").string().c_str());
    std::printf("run them (e.g. parallel -j 2 < %s), then: interpslam compare --collect %s\n",
                a.emitJobs.c_str(), plan.out.string().c_str());
    return 0;
  }
  if (!a.emitSlurm.empty()) {
    const std::filesystem::path jobs = plan.out / "jobs.txt", logs = plan.out / "slurm";
    std::string lines;
    for (const CompareRun* r : pending) lines += jobLine(*r) + "\n";
    writeFileAtomic(jobs, lines);
    if (pending.empty()) {
      std::printf("all %zu runs are finished: nothing to submit (interpslam compare --collect %s)\n",
                  plan.runs.size(), plan.out.string().c_str());
      return 0;
    }
    std::filesystem::create_directories(logs);  // Slurm does not make the log folder
    writeFileAtomic(a.emitSlurm, slurmArrayScript(std::filesystem::absolute(a.emitSlurm), jobs, pending.size(),
                                                  o.jobs, logs, plan.out));
    std::printf("wrote the Slurm array script %s (%zu tasks, at most %d at a time; jobs in %s, logs in %s)\n",
                a.emitSlurm.c_str(), pending.size(), o.jobs, jobs.string().c_str(), logs.string().c_str());
    std::printf("submit it: sbatch %s; when all tasks are done: interpslam compare --collect %s\n",
                a.emitSlurm.c_str(), plan.out.string().c_str());
    return 0;
  }
  if (!a.quiet)
    std::fprintf(stderr, "interpslam compare: %zu runs (%zu finished before), %d at a time\n",
                 plan.runs.size(), plan.runs.size() - pending.size(), o.jobs);
  InterruptGuard interrupt;  // SIGINT / SIGTERM: the runs stop, the results so far are written
  armInterrupts();
  const PoolResult pool = runPending(pending, o.jobs, o.quiet);
  for (const auto& f : pool.failures) std::fprintf(stderr, "interpslam compare: run failed: %s\n", f.c_str());
  std::fflush(stderr);
  const int code = printCollected(plan);
  if (pool.interruptedBy) {
    std::fflush(stdout);
    std::fprintf(
        stderr,
        "interpslam compare: interrupted by %s; wrote the results so far (the same command resumes)\n",
        interruptSignalName(pool.interruptedBy));
    return 128 + pool.interruptedBy;
  }
  return code;
}

}  // namespace

void addCompareCommand(CLI::App& root, Commands& cmds) {
  auto a = std::make_shared<CompareArgs>();
  auto* app = root.add_subcommand(
      "compare",
      "Run every interpolation configuration on every sequence and compare them (ATE, tracked %, resets, "
      "synthesized frames, timing).\nArguments after -- go to every run, e.g. `-- --max-frames 200 --mode "
      "mono`. "
      "Exit code 3: some run failed or is not done (its cell says so)");
  app->add_option("--dataset", a->datasets, "Dataset folder (repeat for more sequences)")->take_all();
  app->add_option("--configs", a->configs, "Interpolation policies, comma separated")->capture_default_str();
  app->add_option("--interpolator", a->interpolator, "blend|flow|sepconv for every run (default: run's)");
  app->add_option("--repeat", a->repeat, "Runs per cell: the table gives the median and the spread (min-max)")
      ->capture_default_str();
  app->add_option("-j,--jobs", a->jobs, "Runs at a time (child processes)")->capture_default_str();
  app->add_flag("--threaded", a->threaded,
                "Runs with local mapping on its own thread (default: --sequential)");
  app->add_option("--seed", a->seed, "RANSAC seed of the first repeat; repeat k uses SEED + k - 1")
      ->capture_default_str();
  app->add_option("--settings", a->settings,
                  "Settings YAML for the sequences without a settings.yaml of their own");
  app->add_option("--out", a->out, "Output folder: runs/, compare.json, results.json, results.csv, table.md, report.html");
  app->add_option(
      "--emit-jobs", a->emitJobs,
      "Write the unfinished runs as shell command lines to FILE (and OUT/compare.json) instead of running");
  app->add_option("--emit-slurm", a->emitSlurm,
                  "Write a Slurm job-array script to FILE (one task a run, -j of them at a time, logs in OUT/slurm/; "
                  "the runs in OUT/jobs.txt) instead of running; submit it with sbatch, then --collect OUT");
  app->add_option("--collect", a->collect,
                  "Build the results of the finished runs in OUT (after --emit-jobs)")
      ->type_name("OUT");
  app->add_option("--preset", a->preset,
                  "The paper's experiments: paper-kitti (KITTI odometry 00-10, monocular, config/KITTI*.yaml) or "
                  "paper-tum (the eight TUM RGB-D sequences of its Table II, config/TUM1-3.yaml), with off, paper "
                  "and adaptive at beta 0.03 and the paper's published ATE beside ours; the sequences come from "
                  "--data-root");
  app->add_option("--data-root", a->dataRoot,
                  "With --preset: the folder holding the sequences in their published layouts (KITTI: "
                  "sequences/NN and poses/NN.txt; TUM: rgbd_dataset_freiburg1_360 ...); missing ones are listed");
  app->add_flag("--quiet", a->quiet, "No progress line");
  app->add_option("run-args", a->runArgs, "After --: arguments for every `interpslam run`");
  cmds.push_back({app, [a, app] { return runCompare(*a, *app); }});
}

}  // namespace interpslam::cli
