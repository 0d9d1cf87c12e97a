#pragma once
// `interpslam compare`: every interpolation configuration on every sequence, each run a child
// process `interpslam run ...` into its own folder OUT/runs/<sequence>/<config>[-r<k>]/ (its log in
// run.log there), then each run's trajectory evaluated against the sequence's ground truth and the
// comparison written as OUT/results.json, OUT/results.csv and OUT/table.md.
//
// The steps are separate so that other tools can run the jobs: planComparison() checks all input
// (before anything is written) and names the runs; writePlan() stores the plan as OUT/compare.json
// (everything the evaluation needs); runPending() runs the unfinished runs in a local pool;
// jobLines() writes them as shell commands instead (GNU parallel, a cluster); collectComparison()
// evaluates whatever run folders are finished, whatever ran them. A run is finished when its
// folder holds a stats.json (written atomically, last, by `run`) of a run that was not interrupted
// and the command.txt that compare wrote there is the current command: re-running compare skips
// finished runs (resume), and a changed command runs again.
//
// The tables: one row a sequence, one column a configuration; a cell is the ATE rmse (metres;
// Sim3 alignment for monocular runs, SE3 for RGB-D, as `eval`), the median over --repeat runs
// with the spread (min-max); `-` where tracking was lost for good (fewer than kMinTrackedFraction
// of the frames tracked, or no trajectory pose matched to the ground truth); the best value of a
// row in bold. A second table gives tracked %, resets, synthesized frames, tracking ms/frame
// and interpolation ms/frame, and, where a run is monocular, its scale drift over 4-s windows.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "run/compare_preset.hpp"

namespace interpslam {

// A run that tracked fewer than this fraction of its frames lost tracking for good: its ATE
// (over the few frames it kept) is not comparable and the cell says `-`.
inline constexpr double kMinTrackedFraction = 0.5;

// Monocular runs: the scale drift (largest over smallest Sim3 scale of windows of this many seconds,
// as `eval --scale-windows`) goes into the tracking table.
inline constexpr double kCompareScaleWindowSeconds = 4.0;

// Exit code of compare when every run finished but some failed (their cells say so); 0 when all
// succeeded; bad input is 2 (interpslam::Error).
inline constexpr int kCompareSomeRunsFailed = 3;

// What a preset (run/compare_preset.hpp) knows of a dataset beyond its folder.
struct DatasetExtras {
  std::string name;                                  // the row's name ("" : the folder's)
  std::filesystem::path settings;                    // "" : settings.yaml in the folder, else --settings
  std::optional<std::filesystem::path> groundTruth;  // where the dataset reader would not look
  std::vector<PublishedResult> published;            // columns beside ours
};

struct CompareOptions {
  std::vector<std::filesystem::path> datasets;
  std::vector<DatasetExtras> extras;  // empty, or one per dataset
  // A preset's sequences that are not under its data root (listed in table.md, not run).
  std::vector<std::string> missing;
  std::filesystem::path missingFrom;  // the data root they were looked for in
  std::vector<std::string> configs = {"off", "paper", "always", "adaptive"};
  std::string interpolator;  // "" : run's default (settings, else flow)
  int repeat = 1;
  int jobs = 1;
  bool threaded = false;             // runs without --sequential
  std::uint64_t seed = 0;            // repeat k (1-based) runs with --seed seed + k - 1
  std::filesystem::path settings;    // for sequences without their own settings.yaml
  std::vector<std::string> runArgs;  // passed to every run as given
  std::filesystem::path out;
  std::filesystem::path executable;  // the interpslam binary the runs use
  bool quiet = false;
};

// "off,adaptive" -> {"off", "adaptive"}; each must be an interpolation policy, none twice. Throws
// Error naming --configs.
std::vector<std::string> parseConfigList(const std::string& text);

struct CompareSequence {
  std::string name;  // the dataset folder's basename, "-2", "-3" ... appended to repeated names
  std::filesystem::path dataset, settings;
  std::optional<std::filesystem::path> groundTruth;
  std::string groundTruthFormat;           // tum | kitti | euroc
  std::filesystem::path groundTruthTimes;  // kitti: times.txt
  std::vector<PublishedResult> published = {};  // a preset's published results for the sequence
};

struct CompareRun {
  std::size_t sequence = 0;  // index into ComparePlan::sequences
  std::string config;
  int repeat = 1;  // 1-based
  std::filesystem::path dir;
  std::vector<std::string> argv;  // the command: executable, "run", ...
};

struct ComparePlan {
  std::filesystem::path out;
  std::vector<CompareSequence> sequences;
  std::vector<std::string> configs;
  int repeat = 1;
  std::vector<CompareRun> runs;  // sequence-major, then config, then repeat
  std::vector<std::string> missing;  // CompareOptions::missing
  std::filesystem::path missingFrom;
};

// Checks every option and input (datasets, settings, ground truth files present) and names the
// runs. Writes nothing. Throws Error naming the option, the file or the sequence.
ComparePlan planComparison(const CompareOptions& options);

// Sequence names from dataset folders: basenames, repeated ones made unique ("seq", "seq-2").
std::vector<std::string> sequenceNames(const std::vector<std::filesystem::path>& datasets);

// OUT/compare.json: the plan (sequences, configs, ground truth, runs and their commands). Atomic.
void writePlan(const ComparePlan& plan);
// Reads OUT/compare.json; throws Error naming the file when missing or malformed.
ComparePlan readPlan(const std::filesystem::path& out);

// POSIX shell quoting: 'a b' -> "'a b'", a plain word stays as it is.
std::string shellQuote(const std::string& word);
// The run's command as one POSIX shell line: its output to run.log and its exit code to
// exit_code.txt in its folder; the line succeeds when the run does.
std::string jobLine(const CompareRun& run);

// A Slurm job-array script for the job lines in jobsFile (one array task a line, task k runs line
// k + 1; `--array=0-(count-1)%maxParallel`; each task's log in logDir/%A_%a.log), to submit with
// `sbatch FILE`; `SLURM_ARRAY_TASK_ID=k bash FILE` runs task k without Slurm.
std::string slurmArrayScript(const std::filesystem::path& script, const std::filesystem::path& jobsFile,
                             std::size_t count, int maxParallel, const std::filesystem::path& logDir,
                             const std::filesystem::path& out);

// Resume: the run's folder holds a finished result of this command (see above).
bool runFinished(const CompareRun& run);
// For a run folder that another tool filled (demo runs in-process): records the run's command
// there, so that the folder counts as a finished run of it.
void recordRunCommand(const CompareRun& run);

// Gets the runs' folders ready (command.txt written, the files of an older try removed) and
// returns the unfinished runs.
std::vector<const CompareRun*> prepareRuns(const ComparePlan& plan);

struct PoolResult {
  std::size_t ran = 0, failed = 0;
  int interruptedBy = 0;              // the signal that stopped the pool (util/interrupt), 0: none
  std::vector<std::string> failures;  // "seq/config: exit 2 (see .../run.log)"
};
// Runs the given runs as child processes, `jobs` at a time, each with stdout and stderr into its
// run.log; a run's exit code goes to exit_code.txt in its folder. One progress line on stderr.
// With an armed InterruptGuard (util/interrupt.hpp), SIGINT / SIGTERM stops it: no new run starts,
// the running ones get SIGTERM (they stop between frames; interrupted runs are not finished and
// run again next time) and it returns once they have ended.
PoolResult runPending(const std::vector<const CompareRun*>& runs, int jobs, bool quiet);

// ---- evaluation and presentation (pure functions over the results, tested by themselves)

struct Spread {
  double median = 0, min = 0, max = 0;
  std::size_t count = 0;
};
// Median (mean of the two middle values for an even count), smallest, largest. Empty: count 0.
Spread spreadOf(std::vector<double> values);

enum class RunStatus { Ok, Lost, NoGroundTruth, Failed, Missing };
const char* runStatusName(RunStatus status);

struct RunOutcome {
  RunStatus status = RunStatus::Missing;
  std::optional<int> exitCode;  // Failed: the exit code when it is known
  std::string mode;             // mono | rgbd
  std::size_t frames = 0, tracked = 0, resets = 0, synthesized = 0;
  double trackingMsPerFrame = 0;       // stats.json tracking_ms mean (a real frame)
  double interpolationMsPerFrame = 0;  // interpolation total_ms (synthesizing, all attempts) / frames
  std::optional<double> ateRmse;       // Ok only
  std::optional<double> scaleDrift;    // Ok monocular runs with at least two usable 4-s windows
  std::size_t atePairs = 0;
  std::string note;  // why Lost / Failed / Missing, in words
};

struct CompareCell {
  std::string config;
  std::vector<RunOutcome> runs;  // one per repeat
};
struct CompareRow {
  std::string sequence;
  bool hasGroundTruth = true;
  std::vector<CompareCell> cells;  // in the plan's config order
  std::vector<PublishedResult> published = {};  // columns after ours (a preset's)
};
struct CompareResults {
  std::vector<std::string> configs;
  int repeat = 1;
  std::vector<CompareRow> rows;
  std::vector<std::string> missing;  // a preset's sequences not found (ComparePlan::missing)
  std::filesystem::path missingFrom;
};

// Evaluates one run folder (stats.json, trajectory.txt, exit_code.txt, run.log).
RunOutcome evaluateRun(const ComparePlan& plan, const CompareRun& run);
CompareResults evaluatePlan(const ComparePlan& plan);

// The text of a cell of the ATE table: "0.0123", "0.0123 (0.0101-0.0150)" with repeats, "3/3"
// counts of usable repeats when some were lost, `-`, "failed (exit 2)", "not run", or for a
// sequence without ground truth "tracked 87%". Bold marks are added by formatTableMarkdown.
std::string formatAteCell(const CompareCell& cell, bool hasGroundTruth, int repeat);
// The ATE median of a cell over its Ok runs (none: nullopt).
std::optional<Spread> cellAte(const CompareCell& cell);

// The tracking table's numbers of a cell: medians over its finished runs (ok, lost, no ground truth).
struct CellStats {
  std::size_t finished = 0;
  Spread trackedPct, resets, synthesized, trackingMs, interpolationMs;
  Spread scaleDrift;  // over the runs that have one (count 0: none)
};
CellStats cellStats(const CompareCell& cell);

std::string formatTableMarkdown(const CompareResults& results);
std::string resultsCsv(const CompareResults& results);
std::string resultsJson(const CompareResults& results);

// Every run finished (ok, lost or without ground truth): none failed, none left to run.
bool allRunsSucceeded(const CompareResults& results);

// Writes OUT/results.json, results.csv, table.md and report.html (run/compare_report.hpp;
// atomically); returns the markdown table.
std::string writeResults(const ComparePlan& plan, const CompareResults& results);
// evaluatePlan, then writeResults.
std::string collectComparison(const ComparePlan& plan);

}  // namespace interpslam
