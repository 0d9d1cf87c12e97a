// The pure parts of `interpslam compare` (src/run/compare.hpp): configuration lists, medians and
// spreads, the table with its bold best and `-`, the CSV, shell quoting, resume detection, the
// plan's checks and its file.
#include "run/compare.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace interpslam;
using namespace interpslam::test;
namespace fs = std::filesystem;

namespace {

RunOutcome ok(double rmse, std::size_t tracked = 40, std::size_t frames = 40) {
  RunOutcome r;
  r.status = RunStatus::Ok;
  r.mode = "rgbd";
  r.frames = frames;
  r.tracked = tracked;
  r.resets = 1;
  r.synthesized = 12;
  r.trackingMsPerFrame = 20.5;
  r.interpolationMsPerFrame = 4.25;
  r.ateRmse = rmse;
  r.atePairs = tracked;
  return r;
}
RunOutcome lost() {
  RunOutcome r = ok(0.5, 10, 40);
  r.status = RunStatus::Lost;
  r.ateRmse.reset();
  return r;
}
RunOutcome failed(int code) {
  RunOutcome r;
  r.status = RunStatus::Failed;
  r.exitCode = code;
  return r;
}
CompareCell cell(const std::string& config, std::vector<RunOutcome> runs) {
  return {config, std::move(runs)};
}

// Two sequences, three configs: row a has a best (adaptive) and a lost cell, row b a failed one.
CompareResults sample() {
  CompareResults r;
  r.configs = {"off", "paper", "adaptive"};
  r.rows.push_back(
      {"a", true, {cell("off", {lost()}), cell("paper", {ok(0.0456)}), cell("adaptive", {ok(0.0123)})}});
  r.rows.push_back(
      {"b", true, {cell("off", {ok(0.2)}), cell("paper", {failed(2)}), cell("adaptive", {ok(0.3)})}});
  return r;
}

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> out;
  std::size_t p = 0;
  while (p < s.size()) {
    std::size_t q = s.find('\n', p);
    if (q == std::string::npos) q = s.size();
    out.push_back(s.substr(p, q - p));
    p = q + 1;
  }
  return out;
}

std::string lineStarting(const std::string& text, const std::string& prefix) {
  for (const auto& l : lines(text))
    if (l.rfind(prefix, 0) == 0) return l;
  return "";
}

CompareRun runIn(const fs::path& dir) {
  CompareRun r;
  r.config = "off";
  r.dir = dir;
  r.argv = {"/bin/interpslam",  "run",   "--dataset",  "/d",       "--settings",
            "/d/settings.yaml", "--out", dir.string(), "--interp", "off"};
  return r;
}

void writeFinished(const CompareRun& r, const std::string& stats) {
  writeText(r.dir / "stats.json", stats);
  std::string cmd;
  for (std::size_t i = 1; i < r.argv.size(); ++i) cmd += r.argv[i] + "\n";
  writeText(r.dir / "command.txt", cmd);
}

// A folder dataset of two (empty) image files: opening lists them without reading them.
fs::path folderDataset(const fs::path& dir, bool withSettings) {
  writeText(dir / "000000.png", "");
  writeText(dir / "000001.png", "");
  if (withSettings) writeText(dir / "settings.yaml", "%YAML:1.0\n");
  return dir;
}

}  // namespace

TEST(CompareConfigs, ParsesKnownPoliciesInOrder) {
  EXPECT_EQ(parseConfigList("off,adaptive"), (std::vector<std::string>{"off", "adaptive"}));
  EXPECT_EQ(parseConfigList("always,paper,off,adaptive").size(), 4u);
  EXPECT_NE(errorOf([] { parseConfigList("off,turbo"); }).find("--configs: unknown configuration 'turbo'"),
            std::string::npos);
  EXPECT_NE(errorOf([] { parseConfigList("off,off"); }).find("'off' is given twice"), std::string::npos);
  EXPECT_NE(errorOf([] { parseConfigList("off,"); }).find("--configs: an empty name"), std::string::npos);
  EXPECT_NE(errorOf([] { parseConfigList(""); }).find("--configs"), std::string::npos);
}

TEST(CompareSpread, MedianMinMax) {
  Spread s = spreadOf({3, 1, 2});
  EXPECT_EQ(s.count, 3u);
  EXPECT_DOUBLE_EQ(s.median, 2);
  EXPECT_DOUBLE_EQ(s.min, 1);
  EXPECT_DOUBLE_EQ(s.max, 3);
  s = spreadOf({4, 1, 2, 10});
  EXPECT_DOUBLE_EQ(s.median, 3);  // the mean of the two middle values
  EXPECT_DOUBLE_EQ(s.max, 10);
  EXPECT_EQ(spreadOf({}).count, 0u);
  EXPECT_DOUBLE_EQ(spreadOf({0.7}).median, 0.7);
}

TEST(CompareTable, BoldBestDashForLostAndFailedCells) {
  const std::string t = formatTableMarkdown(sample());
  EXPECT_NE(t.find("| sequence | off | paper | adaptive |"), std::string::npos) << t;
  EXPECT_EQ(lineStarting(t, "| a |"), "| a | - | 0.0456 | **0.0123** |") << t;
  EXPECT_EQ(lineStarting(t, "| b |"), "| b | **0.2000** | failed (exit 2) | 0.3000 |") << t;
  EXPECT_NE(t.find("fewer than 50% of the frames tracked"), std::string::npos) << t;
  // the tracking table: one row a sequence and configuration
  EXPECT_EQ(lineStarting(t, "| a | adaptive |"), "| a | adaptive | 100.0% | 1 | 12 | 20.5 | 4.2 |") << t;
  EXPECT_EQ(lineStarting(t, "| a | off |"), "| a | off | 25.0% | 1 | 12 | 20.5 | 4.2 |") << t;
  EXPECT_EQ(lineStarting(t, "| b | paper |"), "| b | paper | failed (exit 2) | | | | |") << t;
}

TEST(CompareTable, TiesAreAllBoldAndNoValueNoBold) {
  CompareResults r;
  r.configs = {"off", "adaptive"};
  r.rows.push_back({"t", true, {cell("off", {ok(0.01)}), cell("adaptive", {ok(0.01)})}});
  r.rows.push_back({"l", true, {cell("off", {lost()}), cell("adaptive", {RunOutcome{}})}});
  const std::string t = formatTableMarkdown(r);
  EXPECT_EQ(lineStarting(t, "| t |"), "| t | **0.0100** | **0.0100** |") << t;
  EXPECT_EQ(lineStarting(t, "| l |"), "| l | - | not run |") << t;
}

TEST(CompareTable, RepeatsGiveMedianAndSpread) {
  CompareCell c = cell("off", {ok(0.02), ok(0.01), ok(0.05)});
  EXPECT_EQ(formatAteCell(c, true, 3), "0.0200 (0.0100-0.0500)");
  c = cell("off", {ok(0.02), lost(), ok(0.04)});
  EXPECT_EQ(formatAteCell(c, true, 3), "0.0300 (0.0200-0.0400) [2/3]");
  c = cell("off", {lost(), lost(), lost()});
  EXPECT_EQ(formatAteCell(c, true, 3), "-");
  c = cell("off", {lost(), failed(139), lost()});
  EXPECT_EQ(formatAteCell(c, true, 3), "failed (signal 11)");
  c = cell("off", {failed(143)});
  EXPECT_EQ(formatAteCell(c, true, 1), "interrupted (SIGTERM)");
  CompareResults r;
  r.configs = {"off"};
  r.repeat = 3;
  r.rows.push_back({"s", true, {cell("off", {ok(0.02), ok(0.01), ok(0.05)})}});
  const std::string t = formatTableMarkdown(r);
  EXPECT_NE(t.find("median (min-max) over 3 repeats"), std::string::npos) << t;
}

TEST(CompareTable, SequenceWithoutGroundTruthShowsTrackedOnly) {
  RunOutcome r = ok(0.0, 30, 40);
  r.status = RunStatus::NoGroundTruth;
  r.ateRmse.reset();
  CompareResults res;
  res.configs = {"off"};
  res.rows.push_back({"nogt", false, {cell("off", {r})}});
  const std::string t = formatTableMarkdown(res);
  EXPECT_EQ(lineStarting(t, "| nogt (no ground truth) |"), "| nogt (no ground truth) | tracked 75% |") << t;
  EXPECT_NE(t.find("No ground truth for nogt: tracked % only."), std::string::npos) << t;
}

TEST(CompareTable, MonocularRunsGetAScaleDriftColumn) {
  // RGB-D only: no column (the table above); a monocular run's drift: a column in the tracking
  // table, the CSV and the JSON, the median over the repeats that have one
  CompareResults r;
  r.configs = {"off", "adaptive"};
  r.repeat = 2;
  RunOutcome a = ok(0.03), b = ok(0.05), c = ok(0.04), d = ok(0.06);
  for (RunOutcome* m : {&a, &b, &c, &d}) m->mode = "mono";
  a.scaleDrift = 1.2;
  b.scaleDrift = 1.4;
  c.scaleDrift = 9.0;  // d: fewer than two usable windows, no drift
  r.rows.push_back({"m", true, {cell("off", {a, b}), cell("adaptive", {c, d})}});
  const std::string t = formatTableMarkdown(r);
  EXPECT_NE(t.find("| interpolation ms/frame | scale drift |"), std::string::npos) << t;
  EXPECT_EQ(lineStarting(t, "| m | off |"), "| m | off | 100.0% | 1 | 12 | 20.5 | 4.2 | 1.30 |") << t;
  EXPECT_EQ(lineStarting(t, "| m | adaptive |"), "| m | adaptive | 100.0% | 1 | 12 | 20.5 | 4.2 | 9.00 |") << t;
  EXPECT_NE(t.find("Scale drift (monocular runs)"), std::string::npos) << t;
  const auto csv = lines(resultsCsv(r));
  EXPECT_NE(csv[0].find(",cell,scale_drift"), std::string::npos) << csv[0];
  EXPECT_EQ(csv[1].substr(csv[1].rfind(',') + 1), "1.300") << csv[1];
  const auto j = nlohmann::json::parse(resultsJson(r));
  EXPECT_DOUBLE_EQ(j["sequences"][0]["cells"]["off"]["scale_drift"]["median"].get<double>(), 1.3);
  EXPECT_TRUE(j["sequences"][0]["cells"]["adaptive"]["runs"][1]["scale_drift"].is_null());
  EXPECT_EQ(formatTableMarkdown(sample()).find("scale drift"), std::string::npos);
  EXPECT_EQ(resultsCsv(sample()).find("scale_drift"), std::string::npos);
}

TEST(CompareCsv, OneRowPerCellAgreeingWithTheTable) {
  const std::string csv = resultsCsv(sample());
  const auto l = lines(csv);
  ASSERT_EQ(l.size(), 7u) << csv;
  EXPECT_EQ(l[0],
            "sequence,config,status,runs,usable,ate_rmse_median,ate_rmse_min,ate_rmse_max,tracked_pct,resets,"
            "synthesized,tracking_ms_per_frame,interpolation_ms_per_frame,cell");
  EXPECT_EQ(l[1], "a,off,lost,1,0,,,,25.00,1.0,12.0,20.500,4.250,-");
  EXPECT_EQ(l[3], "a,adaptive,ok,1,1,0.012300,0.012300,0.012300,100.00,1.0,12.0,20.500,4.250,0.0123");
  EXPECT_EQ(l[5], "b,paper,failed,1,0,,,,,,,,,failed (exit 2)");
  CompareResults q;
  q.configs = {"off"};
  q.rows.push_back({"x,\"y\"", true, {cell("off", {ok(0.1)})}});
  EXPECT_EQ(lines(resultsCsv(q))[1].substr(0, 9), "\"x,\"\"y\"\"\"");
}

TEST(CompareJson, CellsCarryStatusTextAndRuns) {
  const auto j = nlohmann::json::parse(resultsJson(sample()));
  EXPECT_EQ(j["configs"].size(), 3u);
  const auto& a = j["sequences"][0];
  EXPECT_EQ(a["name"], "a");
  EXPECT_EQ(a["cells"]["adaptive"]["status"], "ok");
  EXPECT_DOUBLE_EQ(a["cells"]["adaptive"]["ate_rmse"]["median"].get<double>(), 0.0123);
  EXPECT_TRUE(a["cells"]["off"]["ate_rmse"].is_null());
  EXPECT_EQ(a["cells"]["off"]["text"], "-");
  EXPECT_EQ(j["sequences"][1]["cells"]["paper"]["runs"][0]["exit_code"], 2);
  EXPECT_DOUBLE_EQ(j["min_tracked_fraction"].get<double>(), kMinTrackedFraction);
}

TEST(CompareShell, QuotesWhatTheShellWouldSplit) {
  EXPECT_EQ(shellQuote("/a/b-c_d.txt"), "/a/b-c_d.txt");
  EXPECT_EQ(shellQuote("a b"), "'a b'");
  EXPECT_EQ(shellQuote("it's"), "'it'\\''s'");
  EXPECT_EQ(shellQuote(""), "''");
  EXPECT_EQ(shellQuote("$HOME"), "'$HOME'");
  CompareRun r = runIn("/o/runs/s p/off");
  EXPECT_EQ(
      jobLine(r),
      "/bin/interpslam run --dataset /d --settings /d/settings.yaml --out '/o/runs/s p/off' --interp off > "
      "'/o/runs/s p/off/run.log' 2>&1; rc=$?; echo $rc > '/o/runs/s p/off/exit_code.txt'; [ $rc -eq 0 ]");
}

TEST(CompareResume, FinishedOnlyWithStatsOfAnUninterruptedRunOfTheSameCommand) {
  TempDir dir("compare-resume");
  CompareRun r = runIn(dir / "off");
  EXPECT_FALSE(runFinished(r));  // nothing there
  writeFinished(r, R"({"frames": 40, "tracked": 38, "interrupted": null})");
  EXPECT_TRUE(runFinished(r));
  writeFinished(r, R"({"frames": 40, "tracked": 20, "interrupted": "SIGINT"})");
  EXPECT_FALSE(runFinished(r)) << "an interrupted run runs again";
  writeFinished(r, R"({"frames": 40, "tr)");
  EXPECT_FALSE(runFinished(r)) << "a malformed stats.json";
  writeFinished(r, R"({"frames": 40, "tracked": 38, "interrupted": null})");
  CompareRun other = r;
  other.argv.push_back("--max-frames");
  other.argv.push_back("10");
  EXPECT_FALSE(runFinished(other)) << "another command";
  other = r;
  other.argv[0] = "/elsewhere/interpslam";
  EXPECT_TRUE(runFinished(other)) << "the executable's place does not matter";
  fs::remove(r.dir / "command.txt");
  EXPECT_FALSE(runFinished(r)) << "not started by this compare";
}

TEST(CompareResume, PrepareRunsKeepsFinishedAndCleansTheOthers) {
  TempDir dir("compare-prepare");
  ComparePlan plan;
  plan.out = dir.path();
  plan.sequences.push_back({"s", "/d", "/d/settings.yaml", std::nullopt, "", ""});
  plan.configs = {"off", "adaptive"};
  plan.runs = {runIn(dir / "runs/s/off"), runIn(dir / "runs/s/adaptive")};
  plan.runs[1].config = "adaptive";
  writeFinished(plan.runs[0], R"({"frames": 4, "tracked": 4, "interrupted": null})");
  writeText(plan.runs[1].dir / "stats.json", R"({"frames": 4, "tracked": 1, "interrupted": "SIGTERM"})");
  writeText(plan.runs[1].dir / "run.log", "old log\n");
  const auto pending = prepareRuns(plan);
  ASSERT_EQ(pending.size(), 1u);
  EXPECT_EQ(pending[0], &plan.runs[1]);
  EXPECT_FALSE(fs::exists(plan.runs[1].dir / "stats.json"));
  EXPECT_FALSE(fs::exists(plan.runs[1].dir / "run.log"));
  EXPECT_TRUE(fs::exists(plan.runs[1].dir / "command.txt"));
  EXPECT_TRUE(fs::exists(plan.runs[0].dir / "stats.json"));
  // a run with no result and no log is not run; with a log it failed
  EXPECT_EQ(evaluateRun(plan, plan.runs[1]).status, RunStatus::Missing);
  writeText(plan.runs[1].dir / "run.log", "interpslam: error: x\n");
  EXPECT_EQ(evaluateRun(plan, plan.runs[1]).status, RunStatus::Failed);
  writeText(plan.runs[1].dir / "exit_code.txt", "2\n");
  EXPECT_EQ(evaluateRun(plan, plan.runs[1]).exitCode, 2);
  EXPECT_EQ(evaluateRun(plan, plan.runs[0]).status, RunStatus::NoGroundTruth);
}

TEST(CompareNames, BasenamesMadeUnique) {
  EXPECT_EQ(sequenceNames({"/x/seq", "/y/seq/", "/z/other", "/w/seq"}),
            (std::vector<std::string>{"seq", "seq-2", "other", "seq-3"}));
}

TEST(ComparePlan, ChecksEverythingBeforeWritingAnything) {
  TempDir dir("compare-plan");
  CompareOptions o;
  o.datasets = {folderDataset(dir / "with", true), folderDataset(dir / "bare", false)};
  o.configs = {"off", "adaptive"};
  o.out = dir / "out";
  o.executable = "/bin/true";
  EXPECT_EQ(errorOf([&] { planComparison(o); }),
            "sequence 'bare' (" + (dir / "bare").string() +
                "): no settings.yaml in the dataset folder and no --settings FILE");
  EXPECT_FALSE(fs::exists(dir / "out"));
  CompareOptions bad = o;
  bad.repeat = 0;
  EXPECT_EQ(errorOf([&] { planComparison(bad); }), "--repeat: must be at least 1, got 0");
  bad = o;
  bad.jobs = 0;
  EXPECT_EQ(errorOf([&] { planComparison(bad); }), "-j: must be at least 1 run at a time, got 0");
  bad = o;
  bad.datasets.insert(bad.datasets.begin(), dir / "missing");
  EXPECT_NE(errorOf([&] { planComparison(bad); }).find("--dataset: " + (dir / "missing").string()),
            std::string::npos);
  bad = o;
  bad.interpolator = "magic";
  EXPECT_NE(errorOf([&] { planComparison(bad); }).find("--interpolator: 'magic'"), std::string::npos);
  bad = o;
  bad.settings = dir / "nope.yaml";
  EXPECT_NE(errorOf([&] { planComparison(bad); }).find("--settings: "), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "out"));

  o.settings = dir / "with" / "settings.yaml";  // for the bare one
  o.repeat = 2;
  o.seed = 5;
  o.runArgs = {"--max-frames", "10"};
  const ComparePlan plan = planComparison(o);
  EXPECT_FALSE(fs::exists(dir / "out"));
  ASSERT_EQ(plan.runs.size(), 8u);
  EXPECT_EQ(plan.runs[0].dir, dir / "out" / "runs" / "with" / "off-r1");
  EXPECT_EQ(plan.runs[3].dir, dir / "out" / "runs" / "with" / "adaptive-r2");
  const auto& argv = plan.runs[3].argv;
  const auto has = [&](const std::vector<std::string>& seq) {
    return std::search(argv.begin(), argv.end(), seq.begin(), seq.end()) != argv.end();
  };
  EXPECT_TRUE(has({"--interp", "adaptive"}));
  EXPECT_TRUE(has({"--seed", "6"}));  // repeat 2
  EXPECT_TRUE(has({"--sequential"}));
  EXPECT_TRUE(has({"--max-frames", "10"}));
  EXPECT_EQ(plan.sequences[1].settings, dir / "with" / "settings.yaml");
  EXPECT_FALSE(plan.sequences[0].groundTruth);

  // the plan's file round trip, and a moved output folder
  writePlan(plan);
  fs::rename(dir / "out", dir / "moved");
  const ComparePlan back = readPlan(dir / "moved");
  EXPECT_EQ(back.configs, plan.configs);
  EXPECT_EQ(back.repeat, 2);
  ASSERT_EQ(back.runs.size(), plan.runs.size());
  EXPECT_EQ(back.runs[3].argv, plan.runs[3].argv);
  EXPECT_EQ(back.runs[3].dir, dir / "moved" / "runs" / "with" / "adaptive-r2");
  EXPECT_EQ(back.sequences[1].name, "bare");
  EXPECT_NE(errorOf([&] { readPlan(dir / "nowhere"); }).find("compare.json: not found"), std::string::npos);
}
