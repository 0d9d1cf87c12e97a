#include "run/compare.hpp"

#include "run/compare_report.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "eval/ate.hpp"
#include "eval/scale_drift.hpp"
#include "interpolation/interpolator.hpp"
#include "interpolation/scheduler.hpp"
#include "io/dataset.hpp"
#include "io/trajectory.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"
#include "util/interrupt.hpp"
#include "util/progress.hpp"

extern char** environ;

namespace interpslam {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

fs::path absolutePath(const fs::path& p) {
  fs::path a = fs::absolute(p).lexically_normal();
  if (a.filename().empty() && a.has_parent_path() && a != a.root_path()) a = a.parent_path();
  return a;
}

std::string readWhole(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The command compare stores in command.txt: the arguments after the executable, one a line (a
// moved or rebuilt executable does not make finished runs stale).
std::string commandText(const CompareRun& run) {
  std::string s;
  for (std::size_t i = 1; i < run.argv.size(); ++i) s += run.argv[i] + "\n";
  return s;
}

Trajectory readGroundTruth(const CompareSequence& s) {
  if (s.groundTruthFormat == "kitti") return readKittiTrajectory(*s.groundTruth, s.groundTruthTimes);
  if (s.groundTruthFormat == "euroc") return readEurocGroundTruth(*s.groundTruth);
  return readTumTrajectory(*s.groundTruth);
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

bool finishedRun(const RunOutcome& r) {
  return r.status == RunStatus::Ok || r.status == RunStatus::Lost || r.status == RunStatus::NoGroundTruth;
}

std::string failureText(const RunOutcome& r) {
  if (!r.exitCode) return "failed (no result)";
  // 128 + N: stopped by signal N (by the shell's convention, as `run` exits after SIGINT / SIGTERM)
  if (*r.exitCode == 128 + SIGINT) return "interrupted (SIGINT)";
  if (*r.exitCode == 128 + SIGTERM) return "interrupted (SIGTERM)";
  if (*r.exitCode >= 128) return "failed (signal " + std::to_string(*r.exitCode - 128) + ")";
  return "failed (exit " + std::to_string(*r.exitCode) + ")";
}

// The cell's status in words (results.csv, results.json): ok, lost, no_ground_truth, failed, not_run.
std::string cellStatus(const CompareCell& c, bool hasGroundTruth) {
  bool anyOk = false, anyFailed = false, anyMissing = false, anyFinished = false;
  for (const auto& r : c.runs) {
    anyOk |= r.status == RunStatus::Ok;
    anyFailed |= r.status == RunStatus::Failed;
    anyMissing |= r.status == RunStatus::Missing;
    anyFinished |= finishedRun(r);
  }
  if (anyOk) return "ok";
  if (anyFailed) return "failed";
  if (anyMissing && !anyFinished) return "not_run";
  if (!hasGroundTruth) return "no_ground_truth";
  return anyMissing ? "not_run" : "lost";
}

// A count: "3", or the median of repeats "2.5"
std::string countText(double v) {
  return v == std::floor(v) ? std::to_string(static_cast<long long>(v)) : fixed(v, 1);
}

std::string markdownEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|' || c == '*' || c == '_' || c == '`') out += '\\';
    out += c;
  }
  return out;
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string csvNumber(const std::optional<double>& v, int digits) { return v ? fixed(*v, digits) : ""; }

json spreadJson(const Spread& s) {
  return {{"median", s.median}, {"min", s.min}, {"max", s.max}, {"count", s.count}};
}

}  // namespace

// ---------------------------------------------------------------------------------------- plan

std::vector<std::string> parseConfigList(const std::string& text) {
  std::vector<std::string> out;
  std::size_t p = 0;
  while (p <= text.size()) {
    std::size_t q = text.find(',', p);
    if (q == std::string::npos) q = text.size();
    const std::string name = text.substr(p, q - p);
    if (name.empty()) throw Error("--configs: an empty name in '" + text + "' (expected e.g. off,adaptive)");
    try {
      parseInterpolationPolicy(name);
    } catch (const Error&) {
      throw Error("--configs: unknown configuration '" + name +
                  "' (expected off, paper, always or adaptive)");
    }
    if (std::find(out.begin(), out.end(), name) != out.end())
      throw Error("--configs: '" + name + "' is given twice");
    out.push_back(name);
    p = q + 1;
  }
  return out;
}

std::vector<std::string> sequenceNames(const std::vector<fs::path>& datasets) {
  std::vector<std::string> names;
  std::set<std::string> taken;
  for (const auto& d : datasets) {
    std::string base = absolutePath(d).filename().string();
    if (base.empty() || base == "." || base == "..") base = "sequence";
    std::string name = base;
    for (int k = 2; taken.count(name); ++k) name = base + "-" + std::to_string(k);
    taken.insert(name);
    names.push_back(name);
  }
  return names;
}

ComparePlan planComparison(const CompareOptions& o) {
  if (o.out.empty()) throw Error("--out: give the output folder");
  if (fs::exists(o.out) && !fs::is_directory(o.out))
    throw Error("--out: " + o.out.string() + " is not a folder");
  if (o.datasets.empty()) throw Error("--dataset: give at least one dataset folder");
  if (o.configs.empty()) throw Error("--configs: give at least one configuration");
  for (const auto& c : o.configs) parseConfigList(c);  // each a known name
  if (std::set<std::string>(o.configs.begin(), o.configs.end()).size() != o.configs.size())
    throw Error("--configs: a configuration is given twice");
  if (!o.interpolator.empty()) {
    const auto& names = interpolatorNames();
    if (std::find(names.begin(), names.end(), o.interpolator) == names.end())
      throw Error("--interpolator: '" + o.interpolator + "' is not one of blend, flow, sepconv");
  }
  if (o.repeat < 1) throw Error("--repeat: must be at least 1, got " + std::to_string(o.repeat));
  if (o.jobs < 1) throw Error("-j: must be at least 1 run at a time, got " + std::to_string(o.jobs));
  if (o.executable.empty()) throw Error("compare: the interpslam executable is not known");
  if (!o.settings.empty() && !fs::is_regular_file(o.settings))
    throw Error("--settings: " + o.settings.string() + ": file not found");

  if (!o.extras.empty() && o.extras.size() != o.datasets.size())
    throw Error("compare: the datasets' extras do not match the datasets");
  ComparePlan plan;
  plan.out = absolutePath(o.out);
  plan.configs = o.configs;
  plan.repeat = o.repeat;
  plan.missing = o.missing;
  plan.missingFrom = o.missingFrom.empty() ? fs::path() : absolutePath(o.missingFrom);
  std::vector<std::string> names = sequenceNames(o.datasets);
  for (std::size_t i = 0; i < o.extras.size(); ++i)
    if (!o.extras[i].name.empty()) names[i] = o.extras[i].name;
  for (std::size_t i = 0; i < o.datasets.size(); ++i) {
    const DatasetExtras extras = o.extras.empty() ? DatasetExtras{} : o.extras[i];
    CompareSequence s;
    s.name = names[i];
    s.published = extras.published;
    s.dataset = absolutePath(o.datasets[i]);
    std::unique_ptr<DatasetReader> reader;
    try {
      reader = openDataset(s.dataset);
    } catch (const Error& e) {
      throw Error(std::string("--dataset: ") + e.what());
    }
    if (!extras.settings.empty())
      s.settings = absolutePath(extras.settings);
    else if (fs::is_regular_file(s.dataset / "settings.yaml"))
      s.settings = s.dataset / "settings.yaml";
    else if (!o.settings.empty())
      s.settings = absolutePath(o.settings);
    else
      throw Error("sequence '" + s.name + "' (" + s.dataset.string() +
                  "): no settings.yaml in the dataset folder and no --settings FILE");
    const std::optional<fs::path> gtPath = extras.groundTruth ? extras.groundTruth : reader->groundTruthPath();
    if (gtPath) {
      s.groundTruth = absolutePath(*gtPath);
      s.groundTruthFormat = reader->format() == DatasetFormat::Kitti   ? "kitti"
                            : reader->format() == DatasetFormat::Euroc ? "euroc"
                                                                       : "tum";
      if (s.groundTruthFormat == "kitti") s.groundTruthTimes = s.dataset / "times.txt";
      readGroundTruth(s);  // a malformed ground truth is an error now, not after the runs
    }
    plan.sequences.push_back(std::move(s));
  }
  for (std::size_t si = 0; si < plan.sequences.size(); ++si) {
    const CompareSequence& s = plan.sequences[si];
    for (const auto& config : plan.configs)
      for (int k = 1; k <= plan.repeat; ++k) {
        CompareRun r;
        r.sequence = si;
        r.config = config;
        r.repeat = k;
        r.dir = plan.out / "runs" / s.name / (plan.repeat > 1 ? config + "-r" + std::to_string(k) : config);
        r.argv = {absolutePath(o.executable).string(),
                  "run",
                  "--dataset",
                  s.dataset.string(),
                  "--settings",
                  s.settings.string(),
                  "--out",
                  r.dir.string(),
                  "--interp",
                  config};
        if (!o.interpolator.empty()) r.argv.insert(r.argv.end(), {"--interpolator", o.interpolator});
        if (!o.threaded) r.argv.push_back("--sequential");
        r.argv.insert(r.argv.end(),
                      {"--seed", std::to_string(o.seed + static_cast<std::uint64_t>(k - 1)), "--quiet"});
        r.argv.insert(r.argv.end(), o.runArgs.begin(), o.runArgs.end());
        plan.runs.push_back(std::move(r));
      }
  }
  return plan;
}

namespace {

json publishedJson(const std::vector<PublishedResult>& published) {
  json a = json::array();
  for (const auto& p : published)
    a.push_back({{"label", p.label}, {"ate_rmse", p.ateRmse ? json(*p.ateRmse) : json(nullptr)}, {"in_table", p.inTable}});
  return a;
}

std::vector<PublishedResult> publishedFromJson(const json& a) {
  std::vector<PublishedResult> out;
  for (const auto& p : a) {
    PublishedResult r;
    r.label = p.at("label").get<std::string>();
    if (!p.at("ate_rmse").is_null()) r.ateRmse = p.at("ate_rmse").get<double>();
    r.inTable = p.at("in_table").get<bool>();
    out.push_back(std::move(r));
  }
  return out;
}

// The text of a published cell: "0.3077", "-" (lost track), "" (not in the table).
std::string publishedText(const PublishedResult& p) {
  if (!p.inTable) return "";
  if (!p.ateRmse) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", *p.ateRmse);
  return buf;
}

// Whether some run has a scale drift (monocular): the tracking table and the CSV get its column.
bool anyScaleDrift(const CompareResults& res) {
  for (const auto& row : res.rows)
    for (const auto& cell : row.cells)
      for (const auto& r : cell.runs)
        if (r.scaleDrift) return true;
  return false;
}

// The published columns' labels, in order of first appearance over the rows.
std::vector<std::string> publishedLabels(const CompareResults& res) {
  std::vector<std::string> labels;
  for (const auto& row : res.rows)
    for (const auto& p : row.published)
      if (std::find(labels.begin(), labels.end(), p.label) == labels.end()) labels.push_back(p.label);
  return labels;
}

const PublishedResult* publishedFor(const CompareRow& row, const std::string& label) {
  for (const auto& p : row.published)
    if (p.label == label) return &p;
  return nullptr;
}

}  // namespace

void writePlan(const ComparePlan& plan) {
  json seqs = json::array();
  for (const auto& s : plan.sequences)
    seqs.push_back({{"name", s.name},
                    {"published", publishedJson(s.published)},
                    {"dataset", s.dataset.string()},
                    {"settings", s.settings.string()},
                    {"ground_truth", s.groundTruth ? json(s.groundTruth->string()) : json(nullptr)},
                    {"ground_truth_format", s.groundTruth ? json(s.groundTruthFormat) : json(nullptr)},
                    {"ground_truth_times",
                     s.groundTruthTimes.empty() ? json(nullptr) : json(s.groundTruthTimes.string())}});
  json runs = json::array();
  for (const auto& r : plan.runs)
    runs.push_back({{"sequence", plan.sequences.at(r.sequence).name},
                    {"config", r.config},
                    {"repeat", r.repeat},
                    {"dir", r.dir.lexically_relative(plan.out).string()},
                    {"argv", r.argv}});
  json j = {{"interpslam_compare", 1},
            {"out", plan.out.string()},
            {"configs", plan.configs},
            {"repeat", plan.repeat},
            {"min_tracked_fraction", kMinTrackedFraction},
            {"sequences", seqs},
            {"runs", runs}};
  if (!plan.missing.empty()) {
    j["missing"] = plan.missing;
    j["missing_from"] = plan.missingFrom.string();
  }
  fs::create_directories(plan.out);
  writeFileAtomic(plan.out / "compare.json", j.dump(1) + "\n");
}

ComparePlan readPlan(const fs::path& out) {
  const fs::path file = absolutePath(out) / "compare.json";
  if (!fs::is_regular_file(file))
    throw Error(file.string(),
                "not found (write it with `interpslam compare ... --emit-jobs FILE --out OUT`)");
  ComparePlan plan;
  try {
    const json j = json::parse(readWhole(file));
    if (!j.contains("interpslam_compare")) throw Error(file.string(), "not a compare plan");
    plan.out = absolutePath(out);  // the run folders are below it wherever it was moved
    plan.configs = j.at("configs").get<std::vector<std::string>>();
    plan.repeat = j.at("repeat").get<int>();
    if (j.contains("missing")) {
      plan.missing = j.at("missing").get<std::vector<std::string>>();
      plan.missingFrom = j.at("missing_from").get<std::string>();
    }
    std::map<std::string, std::size_t> index;
    for (const auto& s : j.at("sequences")) {
      CompareSequence c;
      c.name = s.at("name").get<std::string>();
      c.dataset = s.at("dataset").get<std::string>();
      c.settings = s.at("settings").get<std::string>();
      if (!s.at("ground_truth").is_null()) {
        c.groundTruth = fs::path(s.at("ground_truth").get<std::string>());
        c.groundTruthFormat = s.at("ground_truth_format").get<std::string>();
      }
      if (!s.at("ground_truth_times").is_null())
        c.groundTruthTimes = s.at("ground_truth_times").get<std::string>();
      if (s.contains("published")) c.published = publishedFromJson(s.at("published"));
      index[c.name] = plan.sequences.size();
      plan.sequences.push_back(std::move(c));
    }
    for (const auto& r : j.at("runs")) {
      CompareRun c;
      const std::string seq = r.at("sequence").get<std::string>();
      if (!index.count(seq)) throw Error(file.string(), "run of unknown sequence '" + seq + "'");
      c.sequence = index[seq];
      c.config = r.at("config").get<std::string>();
      c.repeat = r.at("repeat").get<int>();
      c.dir = plan.out / r.at("dir").get<std::string>();
      c.argv = r.at("argv").get<std::vector<std::string>>();
      plan.runs.push_back(std::move(c));
    }
  } catch (const json::exception& e) {
    throw Error(file.string(), std::string("malformed compare plan: ") + e.what());
  }
  return plan;
}

// --------------------------------------------------------------------------------- running

std::string shellQuote(const std::string& w) {
  if (!w.empty() &&
      w.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=./:,@%") ==
          std::string::npos)
    return w;
  std::string out = "'";
  for (char c : w) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string jobLine(const CompareRun& run) {
  std::string line;
  for (const auto& a : run.argv) line += (line.empty() ? "" : " ") + shellQuote(a);
  // the exit code kept beside the log (a failed cell then says which), the line's own status the run's
  // success (a runner sees failures), without `exit` (a line pasted into a shell leaves it open)
  return line + " > " + shellQuote((run.dir / "run.log").string()) + " 2>&1; rc=$?; echo $rc > " +
         shellQuote((run.dir / "exit_code.txt").string()) + "; [ $rc -eq 0 ]";
}

bool runFinished(const CompareRun& run) {
  const fs::path stats = run.dir / "stats.json", command = run.dir / "command.txt";
  if (!fs::is_regular_file(stats) || !fs::is_regular_file(command)) return false;
  if (readWhole(command) != commandText(run)) return false;
  try {
    const json j = json::parse(readWhole(stats));
    return j.contains("frames") && j.contains("tracked") &&
           (!j.contains("interrupted") || j["interrupted"].is_null());
  } catch (const json::exception&) {
    return false;
  }
}

std::string slurmArrayScript(const fs::path& script, const fs::path& jobsFile, std::size_t count, int maxParallel,
                             const fs::path& logDir, const fs::path& out) {
  const std::string self = shellQuote(script.string());
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "#SBATCH --job-name=interpslam-compare\n"
    << "#SBATCH --array=0-" << (count == 0 ? 0 : count - 1) << "%" << std::max(1, maxParallel) << "\n"
    << "#SBATCH --output=" << shellQuote((logDir / "%A_%a.log").string()) << "\n"
    << "#SBATCH --cpus-per-task=2\n"
    << "# interpslam compare: one array task a line of " << jobsFile.string() << " (" << count << " runs).\n"
    << "# Submit: sbatch " << self << "; when all tasks are done: interpslam compare --collect "
    << shellQuote(out.string()) << "\n"
    << "# Without Slurm: SLURM_ARRAY_TASK_ID=k bash " << self << " runs task k.\n"
    << "set -u\n"
    << "task=\"${SLURM_ARRAY_TASK_ID:?not a Slurm array task (set SLURM_ARRAY_TASK_ID)}\"\n"
    << "line=$(sed -n \"$((task + 1))p\" " << shellQuote(jobsFile.string()) << ")\n"
    << "if [ -z \"$line\" ]; then echo \"interpslam compare: no job line for task $task\" >&2; exit 2; fi\n"
    << "exec bash -c \"$line\"\n";
  return s.str();
}

void recordRunCommand(const CompareRun& run) {
  fs::create_directories(run.dir);
  writeFileAtomic(run.dir / "command.txt", commandText(run));
}

std::vector<const CompareRun*> prepareRuns(const ComparePlan& plan) {
  std::vector<const CompareRun*> pending;
  for (const auto& r : plan.runs) {
    if (runFinished(r)) continue;
    fs::create_directories(r.dir);
    for (const char* f : {"stats.json", "trajectory.txt", "keyframes.txt", "run.log", "exit_code.txt"}) {
      std::error_code ec;
      fs::remove(r.dir / f, ec);
    }
    writeFileAtomic(r.dir / "command.txt", commandText(r));
    pending.push_back(&r);
  }
  return pending;
}

PoolResult runPending(const std::vector<const CompareRun*>& runs, int jobs, bool quiet) {
  PoolResult result;
  struct Active {
    pid_t pid;
    const CompareRun* run;
  };
  std::vector<Active> active;
  std::size_t next = 0, done = 0;
  Progress progress("compare", runs.size(), quiet || runs.empty(), "runs");
  progress.update(0);
  const auto finish = [&](const CompareRun& run, int code, const std::string& how) {
    writeFileAtomic(run.dir / "exit_code.txt", std::to_string(code) + "\n");
    ++done;
    ++result.ran;
    if (code != 0) {
      ++result.failed;
      result.failures.push_back(run.dir.string() + ": " + how + " (see " + (run.dir / "run.log").string() +
                                ")");
    }
  };
  while (next < runs.size() || !active.empty()) {
    if (const int sig = interruptSignal(); sig && !result.interruptedBy) {
      // stop: no new run; the running ones get SIGTERM (a Ctrl-C on the terminal reached them too:
      // a second SIGINT would kill them at once, while their SIGTERM handler is still unused)
      result.interruptedBy = sig;
      next = runs.size();
      for (const auto& a : active) ::kill(a.pid, SIGTERM);
    }
    while (next < runs.size() && static_cast<int>(active.size()) < jobs) {
      const CompareRun& run = *runs[next++];
      std::vector<char*> argv;
      for (const auto& a : run.argv) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      const std::string log = (run.dir / "run.log").string();
      posix_spawn_file_actions_t fa;
      posix_spawn_file_actions_init(&fa);
      posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
      posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      posix_spawn_file_actions_adddup2(&fa, 1, 2);
      pid_t pid = 0;
      const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
      posix_spawn_file_actions_destroy(&fa);
      if (rc != 0) {
        writeFileAtomic(run.dir / "run.log",
                        "interpslam compare: cannot start " + run.argv[0] + ": " + std::strerror(rc) + "\n");
        finish(run, 127, "could not start");
        continue;
      }
      active.push_back({pid, &run});
    }
    for (auto it = active.begin(); it != active.end();) {
      int st = 0;
      const pid_t w = ::waitpid(it->pid, &st, WNOHANG);
      if (w == 0) {
        ++it;
        continue;
      }
      if (w < 0) {
        finish(*it->run, 127, "lost track of the process");
      } else if (WIFSIGNALED(st)) {
        finish(*it->run, 128 + WTERMSIG(st), "killed by signal " + std::to_string(WTERMSIG(st)));
      } else {
        const int code = WIFEXITED(st) ? WEXITSTATUS(st) : 127;
        finish(*it->run, code, "exit " + std::to_string(code));
      }
      it = active.erase(it);
    }
    progress.update(done);
    if (!active.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  progress.finish();
  return result;
}

// ------------------------------------------------------------------------------ evaluation

Spread spreadOf(std::vector<double> v) {
  Spread s;
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.min = v.front();
  s.max = v.back();
  const std::size_t n = v.size();
  s.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  return s;
}

// Medians over the finished runs of a cell.
CellStats cellStats(const CompareCell& c) {
  std::vector<double> pct, resets, synth, ms, interp, drift;
  for (const auto& r : c.runs) {
    if (r.scaleDrift) drift.push_back(*r.scaleDrift);
    if (!finishedRun(r)) continue;
    pct.push_back(r.frames ? 100.0 * r.tracked / r.frames : 0.0);
    resets.push_back(static_cast<double>(r.resets));
    synth.push_back(static_cast<double>(r.synthesized));
    ms.push_back(r.trackingMsPerFrame);
    interp.push_back(r.interpolationMsPerFrame);
  }
  CellStats s;
  s.finished = pct.size();
  s.trackedPct = spreadOf(pct);
  s.resets = spreadOf(resets);
  s.synthesized = spreadOf(synth);
  s.trackingMs = spreadOf(ms);
  s.interpolationMs = spreadOf(interp);
  s.scaleDrift = spreadOf(drift);
  return s;
}

const char* runStatusName(RunStatus status) {
  switch (status) {
    case RunStatus::Ok:
      return "ok";
    case RunStatus::Lost:
      return "lost";
    case RunStatus::NoGroundTruth:
      return "no_ground_truth";
    case RunStatus::Failed:
      return "failed";
    case RunStatus::Missing:
      return "not_run";
  }
  return "?";
}

namespace {

RunOutcome evaluateRunWith(const Trajectory* gt, const CompareRun& run) {
  RunOutcome r;
  const fs::path exitFile = run.dir / "exit_code.txt";
  if (fs::is_regular_file(exitFile)) {
    try {
      r.exitCode = std::stoi(readWhole(exitFile));
    } catch (const std::exception&) {
    }
  }
  if (!runFinished(run)) {
    if ((r.exitCode && *r.exitCode != 0) || fs::is_regular_file(run.dir / "run.log")) {
      r.status = RunStatus::Failed;
      r.note = "no finished result; see " + (run.dir / "run.log").string();
    } else {
      r.status = RunStatus::Missing;
      r.note = "not run";
    }
    return r;
  }
  try {
    const json j = json::parse(readWhole(run.dir / "stats.json"));
    r.mode = j.value("mode", std::string());
    r.frames = j.at("frames").get<std::size_t>();
    r.tracked = j.at("tracked").get<std::size_t>();
    r.resets = j.value("resets", std::size_t{0});
    if (j.contains("interpolation"))
      r.synthesized = j["interpolation"].value("synthesized_frames", std::size_t{0});
    if (j.contains("tracking_ms")) r.trackingMsPerFrame = j["tracking_ms"].value("mean", 0.0);
    // the time spent synthesizing frames (all attempts) over the real frames
    if (j.contains("interpolation") && r.frames > 0)
      r.interpolationMsPerFrame = j["interpolation"].value("total_ms", 0.0) / static_cast<double>(r.frames);
  } catch (const json::exception& e) {
    r.status = RunStatus::Failed;
    r.note = (run.dir / "stats.json").string() + ": " + e.what();
    return r;
  }
  if (!gt) {
    r.status = RunStatus::NoGroundTruth;
    return r;
  }
  if (r.frames == 0 || static_cast<double>(r.tracked) < kMinTrackedFraction * static_cast<double>(r.frames)) {
    r.status = RunStatus::Lost;
    r.note = "tracked " + std::to_string(r.tracked) + " of " + std::to_string(r.frames) + " frames";
    return r;
  }
  try {
    const Trajectory est = readTumTrajectory(run.dir / "trajectory.txt");
    const AteResult ate = computeAte(*gt, est, r.mode == "mono" ? AlignMode::Sim3 : AlignMode::Se3);
    r.atePairs = ate.stats.count;
    if (ate.stats.count < 3) {
      r.status = RunStatus::Lost;
      r.note = "only " + std::to_string(ate.stats.count) + " poses matched to the ground truth";
      return r;
    }
    r.ateRmse = ate.stats.rmse;
    r.status = RunStatus::Ok;
    if (r.mode == "mono") r.scaleDrift = computeScaleDrift(*gt, est, ate.matches, kCompareScaleWindowSeconds).drift;
  } catch (const Error& e) {
    r.status = RunStatus::Lost;
    r.note = e.what();
  }
  return r;
}

}  // namespace

RunOutcome evaluateRun(const ComparePlan& plan, const CompareRun& run) {
  const CompareSequence& seq = plan.sequences.at(run.sequence);
  std::optional<Trajectory> gt;
  if (seq.groundTruth) gt = readGroundTruth(seq);
  return evaluateRunWith(gt ? &*gt : nullptr, run);
}

CompareResults evaluatePlan(const ComparePlan& plan) {
  CompareResults res;
  res.configs = plan.configs;
  res.repeat = plan.repeat;
  res.missing = plan.missing;
  res.missingFrom = plan.missingFrom;
  for (std::size_t si = 0; si < plan.sequences.size(); ++si) {
    const CompareSequence& seq = plan.sequences[si];
    std::optional<Trajectory> gt;
    if (seq.groundTruth) gt = readGroundTruth(seq);
    CompareRow row;
    row.sequence = seq.name;
    row.hasGroundTruth = seq.groundTruth.has_value();
    row.published = seq.published;
    for (const auto& config : plan.configs) {
      CompareCell cell;
      cell.config = config;
      for (const auto& run : plan.runs)
        if (run.sequence == si && run.config == config)
          cell.runs.push_back(evaluateRunWith(gt ? &*gt : nullptr, run));
      row.cells.push_back(std::move(cell));
    }
    res.rows.push_back(std::move(row));
  }
  return res;
}

// ---------------------------------------------------------------------------- presentation

std::optional<Spread> cellAte(const CompareCell& cell) {
  std::vector<double> v;
  for (const auto& r : cell.runs)
    if (r.status == RunStatus::Ok && r.ateRmse) v.push_back(*r.ateRmse);
  if (v.empty()) return std::nullopt;
  return spreadOf(v);
}

std::string formatAteCell(const CompareCell& cell, bool hasGroundTruth, int repeat) {
  if (const auto ate = cellAte(cell)) {
    std::string s = fixed(ate->median, 4);
    if (repeat > 1) s += " (" + fixed(ate->min, 4) + "-" + fixed(ate->max, 4) + ")";
    if (ate->count < cell.runs.size())
      s += " [" + std::to_string(ate->count) + "/" + std::to_string(cell.runs.size()) + "]";
    return s;
  }
  const std::string status = cellStatus(cell, hasGroundTruth);
  if (status == "failed") {
    for (const auto& r : cell.runs)
      if (r.status == RunStatus::Failed) return failureText(r);
  }
  if (status == "not_run") return "not run";
  if (status == "no_ground_truth") return "tracked " + fixed(cellStats(cell).trackedPct.median, 0) + "%";
  return "-";
}

std::string formatTableMarkdown(const CompareResults& res) {
  std::ostringstream os;
  const std::vector<std::string> labels = publishedLabels(res);
  os << "## ATE rmse (m)\n\n| sequence |";
  for (const auto& c : res.configs) os << " " << c << " |";
  for (const auto& l : labels) os << " " << markdownEscape(l) << " |";
  os << "\n|---|";
  for (std::size_t i = 0; i < res.configs.size() + labels.size(); ++i) os << "---:|";
  os << "\n";
  std::vector<std::string> noGt;
  for (const auto& row : res.rows) {
    if (!row.hasGroundTruth) noGt.push_back(row.sequence);
    std::optional<double> best;
    for (const auto& cell : row.cells)
      if (const auto a = cellAte(cell)) best = best ? std::min(*best, a->median) : a->median;
    os << "| " << markdownEscape(row.sequence) << (row.hasGroundTruth ? "" : " (no ground truth)") << " |";
    for (const auto& cell : row.cells) {
      const std::string text = formatAteCell(cell, row.hasGroundTruth, res.repeat);
      const auto a = cellAte(cell);
      // bold: the row's best, ties included (compared as printed)
      const bool bold = a && best && fixed(a->median, 4) == fixed(*best, 4);
      os << " " << (bold ? "**" + text + "**" : text) << " |";
    }
    for (const auto& l : labels) {
      const PublishedResult* p = publishedFor(row, l);
      os << " " << (p ? publishedText(*p) : "") << " |";
    }
    os << "\n";
  }
  char pct[16];
  std::snprintf(pct, sizeof pct, "%.0f%%", 100.0 * kMinTrackedFraction);
  os << "\nATE rmse in metres against the ground truth (Sim3 alignment for monocular runs, SE3 for RGB-D)";
  if (res.repeat > 1)
    os << "; median (min-max) over " << res.repeat << " repeats, [k/" << res.repeat
       << "]: only k repeats kept tracking";
  os << ". **Bold**: the best of the row. `-`: tracking lost for good (fewer than " << pct
     << " of the frames tracked, or no pose matched to the ground truth).";
  if (!labels.empty())
    os << " The paper's columns are its published numbers (config/paper-tables.csv; `-`: it lost track; empty: "
          "not in its table), measured on the full sequences on the paper's machine; ours are this run's.";
  if (!noGt.empty()) {
    os << " No ground truth for ";
    for (std::size_t i = 0; i < noGt.size(); ++i) os << (i ? ", " : "") << markdownEscape(noGt[i]);
    os << ": tracked % only.";
  }
  if (!res.missing.empty()) {
    os << " Not found under " << markdownEscape(res.missingFrom.string()) << " (not run): ";
    for (std::size_t i = 0; i < res.missing.size(); ++i) os << (i ? ", " : "") << markdownEscape(res.missing[i]);
    os << ".";
  }
  const bool drift = anyScaleDrift(res);
  os << "\n\n## Tracking\n\n| sequence | config | tracked | resets | synthesized | tracking ms/frame | "
        "interpolation ms/frame |"
     << (drift ? " scale drift |" : "") << "\n|---|---|---:|---:|---:|---:|---:|" << (drift ? "---:|" : "") << "\n";
  for (const auto& row : res.rows)
    for (const auto& cell : row.cells) {
      const CellStats s = cellStats(cell);
      os << "| " << markdownEscape(row.sequence) << " | " << cell.config << " |";
      if (s.finished == 0) {
        os << " " << formatAteCell(cell, row.hasGroundTruth, res.repeat) << " | | | | |" << (drift ? " |" : "") << "\n";
        continue;
      }
      os << " " << fixed(s.trackedPct.median, 1) << "% | " << countText(s.resets.median) << " | "
         << countText(s.synthesized.median) << " | " << fixed(s.trackingMs.median, 1) << " | "
         << fixed(s.interpolationMs.median, 1) << " |";
      if (drift) os << " " << (s.scaleDrift.count ? fixed(s.scaleDrift.median, 2) : std::string()) << " |";
      os << "\n";
    }
  os << "\nTracking ms/frame: the mean time of tracking a real frame; interpolation ms/frame: the time spent "
        "synthesizing frames (all attempts) over the real frames.";
  if (drift) {
    char w[32];
    std::snprintf(w, sizeof w, "%.0f", kCompareScaleWindowSeconds);
    os << " Scale drift (monocular runs): the largest over the smallest Sim3 scale of " << w
       << "-s windows (`eval --scale-windows " << w << "`; 1 when the scale holds).";
  }
  if (res.repeat > 1) os << " Medians over the repeats that finished.";
  os << "\n";
  return os.str();
}

std::string resultsCsv(const CompareResults& res) {
  std::ostringstream os;
  const bool withPublished = !publishedLabels(res).empty();
  const bool withDrift = anyScaleDrift(res);
  os << "sequence,config,status,runs,usable,ate_rmse_median,ate_rmse_min,ate_rmse_max,tracked_pct,resets,"
        "synthesized,tracking_ms_per_frame,interpolation_ms_per_frame,cell"
     << (withDrift ? ",scale_drift" : "") << (withPublished ? ",published" : "") << "\n";
  for (const auto& row : res.rows)
    for (const auto& cell : row.cells) {
      const auto ate = cellAte(cell);
      const CellStats s = cellStats(cell);
      const bool any = s.finished > 0;
      os << csvField(row.sequence) << "," << cell.config << "," << cellStatus(cell, row.hasGroundTruth) << ","
         << cell.runs.size() << "," << (ate ? ate->count : 0) << ","
         << csvNumber(ate ? std::optional(ate->median) : std::nullopt, 6) << ","
         << csvNumber(ate ? std::optional(ate->min) : std::nullopt, 6) << ","
         << csvNumber(ate ? std::optional(ate->max) : std::nullopt, 6) << ","
         << csvNumber(any ? std::optional(s.trackedPct.median) : std::nullopt, 2) << ","
         << csvNumber(any ? std::optional(s.resets.median) : std::nullopt, 1) << ","
         << csvNumber(any ? std::optional(s.synthesized.median) : std::nullopt, 1) << ","
         << csvNumber(any ? std::optional(s.trackingMs.median) : std::nullopt, 3) << ","
         << csvNumber(any ? std::optional(s.interpolationMs.median) : std::nullopt, 3) << ","
         << csvField(formatAteCell(cell, row.hasGroundTruth, res.repeat));
      if (withDrift)
        os << "," << csvNumber(s.scaleDrift.count ? std::optional(s.scaleDrift.median) : std::nullopt, 3);
      if (withPublished) {
        // a preset's published results: "paper ORB-SLAM2 0.3077; paper InterpolationSLAM 0.3545"
        std::string published;
        for (const auto& p : row.published)
          if (p.inTable) published += (published.empty() ? "" : "; ") + p.label + " " + publishedText(p);
        os << "," << csvField(published);
      }
      os << "\n";
    }
  return os.str();
}

std::string resultsJson(const CompareResults& res) {
  json seqs = json::array();
  for (const auto& row : res.rows) {
    json cells = json::object();
    for (const auto& cell : row.cells) {
      const auto ate = cellAte(cell);
      const CellStats s = cellStats(cell);
      json runs = json::array();
      for (std::size_t k = 0; k < cell.runs.size(); ++k) {
        const RunOutcome& r = cell.runs[k];
        runs.push_back({{"repeat", k + 1},
                        {"status", runStatusName(r.status)},
                        {"exit_code", r.exitCode ? json(*r.exitCode) : json(nullptr)},
                        {"mode", r.mode.empty() ? json(nullptr) : json(r.mode)},
                        {"frames", r.frames},
                        {"tracked", r.tracked},
                        {"resets", r.resets},
                        {"synthesized", r.synthesized},
                        {"tracking_ms_per_frame", r.trackingMsPerFrame},
                        {"interpolation_ms_per_frame", r.interpolationMsPerFrame},
                        {"ate_rmse", r.ateRmse ? json(*r.ateRmse) : json(nullptr)},
                        {"scale_drift", r.scaleDrift ? json(*r.scaleDrift) : json(nullptr)},
                        {"ate_pairs", r.atePairs},
                        {"note", r.note}});
      }
      const bool any = s.finished > 0;
      cells[cell.config] = {
          {"status", cellStatus(cell, row.hasGroundTruth)},
          {"text", formatAteCell(cell, row.hasGroundTruth, res.repeat)},
          {"ate_rmse", ate ? spreadJson(*ate) : json(nullptr)},
          {"tracked_pct", any ? spreadJson(s.trackedPct) : json(nullptr)},
          {"resets", any ? spreadJson(s.resets) : json(nullptr)},
          {"synthesized", any ? spreadJson(s.synthesized) : json(nullptr)},
          {"tracking_ms_per_frame", any ? spreadJson(s.trackingMs) : json(nullptr)},
          {"interpolation_ms_per_frame", any ? spreadJson(s.interpolationMs) : json(nullptr)},
          {"scale_drift", s.scaleDrift.count ? spreadJson(s.scaleDrift) : json(nullptr)},
          {"runs", runs}};
    }
    seqs.push_back({{"name", row.sequence},
                    {"ground_truth", row.hasGroundTruth},
                    {"published", publishedJson(row.published)},
                    {"cells", cells}});
  }
  json j = {{"configs", res.configs},
             {"repeat", res.repeat},
             {"min_tracked_fraction", kMinTrackedFraction},
             {"sequences", seqs}};
  if (!res.missing.empty()) {
    j["missing"] = res.missing;
    j["missing_from"] = res.missingFrom.string();
  }
  return j.dump(1) + "\n";
}

bool allRunsSucceeded(const CompareResults& res) {
  for (const auto& row : res.rows)
    for (const auto& cell : row.cells)
      for (const auto& r : cell.runs)
        if (!finishedRun(r)) return false;
  return true;
}

std::string writeResults(const ComparePlan& plan, const CompareResults& res) {
  const std::string table = formatTableMarkdown(res);
  fs::create_directories(plan.out);
  writeFileAtomic(plan.out / "results.json", resultsJson(res));
  writeFileAtomic(plan.out / "results.csv", resultsCsv(res));
  writeFileAtomic(plan.out / "table.md", table);
  writeReport(plan, res);
  return table;
}

std::string collectComparison(const ComparePlan& plan) { return writeResults(plan, evaluatePlan(plan)); }

}  // namespace interpslam
