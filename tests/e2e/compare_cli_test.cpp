// interpslam compare end to end on two small sequences rendered by `interpslam synth`: the runs as
// child processes, the three result files agreeing with each other and with `eval`, resume, a
// failed run as a cell, bad input as one error line, and --emit-jobs + GNU parallel + --collect.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <vector>

#include "test_support.hpp"

using namespace interpslam;
using namespace interpslam::test;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream is(s);
  std::string l;
  while (std::getline(is, l)) out.push_back(l);
  return out;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t p = 0;
  while (true) {
    const std::size_t k = s.find(sep, p);
    out.push_back(s.substr(p, k == std::string::npos ? std::string::npos : k - p));
    if (k == std::string::npos) return out;
    p = k + 1;
  }
}

std::string listedFile(const fs::path& index, int n) {
  std::istringstream is(readText(index));
  std::string line;
  int k = 0;
  while (std::getline(is, line))
    if (!line.empty() && line[0] != '#' && ++k == n) return line.substr(line.find(' ') + 1);
  return {};
}

// results.json, results.csv and table.md say the same of every cell; returns the JSON.
json expectResultsAgree(const fs::path& out) {
  const json j = json::parse(readText(out / "results.json"));
  const std::string table = readText(out / "table.md");
  const auto csv = lines(readText(out / "results.csv"));
  EXPECT_EQ(csv.size(), 1 + j["sequences"].size() * j["configs"].size());
  std::size_t row = 1;
  for (const auto& s : j["sequences"]) {
    const std::string name = s["name"].get<std::string>();
    for (const auto& c : j["configs"]) {
      const json& cell = s["cells"][c.get<std::string>()];
      const auto f = split(csv.at(row++), ',');
      EXPECT_EQ(f.at(0), name);
      EXPECT_EQ(f.at(1), c);
      EXPECT_EQ(f.at(2), cell["status"]);
      EXPECT_EQ(f.at(13), cell["text"]);
      if (cell["ate_rmse"].is_null()) {
        EXPECT_EQ(f.at(5), "");
      } else {
        EXPECT_NEAR(std::stod(f.at(5)), cell["ate_rmse"]["median"].get<double>(), 1e-6);
      }
    }
    // the table's row (the first that starts with the name: the ATE table) holds every cell's
    // text in order, bold marks aside
    std::string tableRow;
    for (const auto& l : lines(table))
      if (l.rfind("| " + name + " ", 0) == 0) {
        tableRow = l;
        break;
      }
    for (std::size_t k; (k = tableRow.find("**")) != std::string::npos;) tableRow.erase(k, 2);
    EXPECT_FALSE(tableRow.empty()) << name << " in " << table;
    std::size_t at = 0;
    for (const auto& c : j["configs"]) {
      const std::string text = "| " + s["cells"][c.get<std::string>()]["text"].get<std::string>() + " |";
      const std::size_t k = tableRow.find(text, at);
      EXPECT_NE(k, std::string::npos) << text << " in " << tableRow;
      if (k != std::string::npos) at = k + text.size() - 1;
    }
  }
  return j;
}

// report.html, checked as text: a document with the given sections, every <svg> closed before the
// next opens, no non-finite number in a coordinate attribute; returns it.
std::string expectReport(const fs::path& out, const std::vector<std::string>& sequences) {
  const std::string html = readText(out / "report.html");
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("</html>"), std::string::npos);
  std::size_t svgs = 0;
  for (std::size_t k = html.find("<svg"); k != std::string::npos; k = html.find("<svg", k + 4)) {
    const std::size_t end = html.find("</svg>", k);
    EXPECT_NE(end, std::string::npos) << "an <svg> not closed";
    if (end == std::string::npos) break;
    const std::size_t next = html.find("<svg", k + 4);
    EXPECT_TRUE(next == std::string::npos || next > end) << "an <svg> opens inside another";
    ++svgs;
  }
  std::size_t closes = 0;
  for (std::size_t k = html.find("</svg>"); k != std::string::npos; k = html.find("</svg>", k + 6)) ++closes;
  EXPECT_EQ(svgs, closes);
  EXPECT_EQ(svgs, 4 * sequences.size()) << "four plots a sequence";
  for (const char* attr : {" points=\"", " d=\"", " cx=\"", " cy=\"", " x=\"", " y=\"", " y1=\"", " y2=\""})
    for (std::size_t k = html.find(attr); k != std::string::npos; k = html.find(attr, k + 1)) {
      const std::size_t b = k + std::string(attr).size();
      const std::string v = html.substr(b, html.find('"', b) - b);
      EXPECT_EQ(v.find("nan"), std::string::npos) << attr << v;
      EXPECT_EQ(v.find("inf"), std::string::npos) << attr << v;
    }
  std::size_t sections = 0;
  for (std::size_t k = html.find("<section class=\"sequence\""); k != std::string::npos;
       k = html.find("<section class=\"sequence\"", k + 1))
    ++sections;
  EXPECT_EQ(sections, sequences.size());
  for (const auto& s : sequences) EXPECT_NE(html.find("<h2>" + s + "</h2>"), std::string::npos) << s;
  EXPECT_EQ(html.find("<script"), std::string::npos) << "no script needed";
  return html;
}

std::size_t occurrences(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t k = s.find(what); k != std::string::npos; k = s.find(what, k + 1)) ++n;
  return n;
}

class CompareCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("comparecli");
    auto a = runCli("synth slow-pan --out " + q(panA()) + " --frames 30 --size 320x240 --quiet");
    ASSERT_EQ(a.exitCode, 0) << a.output;
    auto b = runCli("synth slow-pan --out " + q(panB()) +
                    " --frames 30 --size 320x240 --seed 2 --start 100 --quiet");
    ASSERT_EQ(b.exitCode, 0) << b.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static fs::path panA() { return dir_->path() / "pan-a"; }
  static fs::path panB() { return dir_->path() / "pan-b"; }
  static std::string datasets() { return "--dataset " + q(panA()) + " --dataset " + q(panB()); }
  static TempDir* dir_;
};
TempDir* CompareCli::dir_ = nullptr;

}  // namespace

TEST_F(CompareCli, RunsEveryConfigOnEverySequenceThenResumes) {
  TempDir t("compare-run");
  const fs::path out = t / "out";
  const std::string cmd = "compare " + datasets() + " --configs off,adaptive -j 2 --quiet --out " + q(out) +
                          " -- --max-frames 25";
  auto r = runCli(cmd);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("| sequence | off | adaptive |"), std::string::npos) << r.output;
  for (const char* f : {"compare.json", "results.json", "results.csv", "table.md"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const json j = expectResultsAgree(out);
  ASSERT_EQ(j["sequences"].size(), 2u);
  EXPECT_EQ(j["sequences"][0]["name"], "pan-a");
  EXPECT_EQ(j["sequences"][1]["name"], "pan-b");
  for (const auto& s : j["sequences"])
    for (const char* c : {"off", "adaptive"}) {
      const json& cell = s["cells"][c];
      EXPECT_EQ(cell["status"], "ok") << cell.dump();
      EXPECT_EQ(cell["runs"][0]["frames"], 25) << "the run argument after -- reached the run";
      EXPECT_EQ(cell["runs"][0]["exit_code"], 0);
      EXPECT_EQ(cell["runs"][0]["mode"], "rgbd");
      EXPECT_DOUBLE_EQ(cell["tracked_pct"]["median"].get<double>(), 100.0);
      const fs::path run = out / "runs" / s["name"].get<std::string>() / c;
      for (const char* f : {"run.log", "stats.json", "trajectory.txt", "command.txt", "exit_code.txt"})
        EXPECT_TRUE(fs::exists(run / f)) << run / f;
      EXPECT_NE(readText(run / "run.log").find("tracking time per frame"), std::string::npos);
      EXPECT_TRUE(json::parse(readText(run / "stats.json"))["sequential"].get<bool>());
      // the cell's ATE is eval's (SE3 for RGB-D)
      const fs::path gt = (s["name"] == "pan-a" ? panA() : panB()) / "groundtruth.txt";
      auto e = runCli("eval " + q(gt) + " " + q(run / "trajectory.txt") + " --json");
      ASSERT_EQ(e.exitCode, 0) << e.output;
      EXPECT_NEAR(json::parse(e.output)["rmse"].get<double>(), cell["ate_rmse"]["median"].get<double>(),
                  1e-9);
      EXPECT_LT(cell["ate_rmse"]["median"].get<double>(), 0.05);
    }
  // the best of each row in bold
  const std::string table = readText(out / "table.md");
  EXPECT_NE(table.find("**"), std::string::npos) << table;

  // resume: nothing runs again, the results are the same
  const auto stamp = fs::last_write_time(out / "runs" / "pan-a" / "off" / "stats.json");
  const std::string before = readText(out / "results.json");
  auto again = runCli(cmd);
  ASSERT_EQ(again.exitCode, 0) << again.output;
  EXPECT_EQ(fs::last_write_time(out / "runs" / "pan-a" / "off" / "stats.json"), stamp);
  EXPECT_EQ(readText(out / "results.json"), before);
  // one run's result gone: only that one runs again
  fs::remove(out / "runs" / "pan-b" / "adaptive" / "stats.json");
  auto third =
      runCli("compare " + datasets() + " --configs off,adaptive --out " + q(out) + " -- --max-frames 25");
  ASSERT_EQ(third.exitCode, 0) << third.output;
  EXPECT_NE(third.output.find("4 runs (3 finished before)"), std::string::npos) << third.output;
  EXPECT_EQ(fs::last_write_time(out / "runs" / "pan-a" / "off" / "stats.json"), stamp);
  EXPECT_TRUE(fs::exists(out / "runs" / "pan-b" / "adaptive" / "stats.json"));
  // another run argument is another command: every run runs again
  auto changed =
      runCli("compare --dataset " + q(panA()) + " --configs off --out " + q(out) + " -- --max-frames 20");
  ASSERT_EQ(changed.exitCode, 0) << changed.output;
  EXPECT_NE(changed.output.find("1 runs (0 finished before)"), std::string::npos) << changed.output;
  EXPECT_EQ(json::parse(readText(out / "runs" / "pan-a" / "off" / "stats.json"))["frames"], 20);
}

TEST_F(CompareCli, AFailedRunIsACellAndTheComparisonGoesOn) {
  TempDir t("compare-fail");
  // a copy whose 20th image is damaged (found by run at that frame, not when compare opens the
  // dataset), and a copy without ground truth
  fs::copy(panA(), t / "broken", fs::copy_options::recursive);
  const std::string victim = listedFile(t / "broken" / "rgb.txt", 20);
  ASSERT_FALSE(victim.empty());
  writeText(t / "broken" / victim, "garbage");
  fs::copy(panA(), t / "nogt", fs::copy_options::recursive);
  fs::remove(t / "nogt" / "groundtruth.txt");
  const fs::path out = t / "out";
  auto r = runCli("compare --dataset " + q(panA()) + " --dataset " + q(t / "broken") + " --dataset " +
                  q(t / "nogt") + " --configs off --quiet --out " + q(out));
  EXPECT_EQ(r.exitCode, 3) << r.output;  // documented: some run failed
  EXPECT_NE(r.output.find("run failed: " + (out / "runs" / "broken" / "off").string() + ": exit 2"),
            std::string::npos)
      << r.output;
  const json j = expectResultsAgree(out);
  EXPECT_EQ(j["sequences"][0]["cells"]["off"]["status"], "ok");
  EXPECT_EQ(j["sequences"][1]["cells"]["off"]["status"], "failed");
  EXPECT_EQ(j["sequences"][1]["cells"]["off"]["text"], "failed (exit 2)");
  EXPECT_EQ(j["sequences"][1]["cells"]["off"]["runs"][0]["exit_code"], 2);
  EXPECT_EQ(j["sequences"][2]["cells"]["off"]["status"], "no_ground_truth");
  EXPECT_EQ(j["sequences"][2]["cells"]["off"]["text"], "tracked 100%");
  EXPECT_FALSE(j["sequences"][2]["ground_truth"].get<bool>());
  EXPECT_NE(readText(out / "runs" / "broken" / "off" / "run.log").find("cannot read image"),
            std::string::npos);
  const std::string table = readText(out / "table.md");
  EXPECT_NE(table.find("| broken | failed (exit 2) |"), std::string::npos) << table;
  EXPECT_NE(table.find("No ground truth for nogt"), std::string::npos) << table;
  // the report: every sequence a section; the failed run's cell and note, the plots without it
  const std::string html = expectReport(out, {"pan-a", "broken", "nogt"});
  EXPECT_NE(html.find("<td>failed (exit 2)</td>"), std::string::npos);
  EXPECT_NE(html.find("<li>off: failed: no finished result (see run.log)</li>"), std::string::npos);
  EXPECT_EQ(html.find("id=\"seq-2-traj-off\""), std::string::npos);
  EXPECT_NE(html.find("id=\"seq-3-inliers-off\""), std::string::npos) << "no ground truth: still its per-frame plots";
  EXPECT_NE(html.find(">no ground truth</text>"), std::string::npos);
}

TEST_F(CompareCli, BadInputIsOneErrorLineAndWritesNothing) {
  TempDir t("compare-bad");
  const fs::path out = t / "out";
  fs::create_directories(t / "nosettings");
  fs::copy(panA() / "rgb.txt", t / "nosettings" / "rgb.txt");
  fs::copy(panA() / "rgb", t / "nosettings" / "rgb", fs::copy_options::recursive);
  const std::string o = " --out " + q(out);
  expectOneLineError(runCli("compare " + datasets() + " --configs off,turbo" + o),
                     "--configs: unknown configuration 'turbo'");
  expectOneLineError(runCli("compare --dataset " + q(t / "missing") + o),
                     "--dataset: " + (t / "missing").string());
  expectOneLineError(runCli("compare " + datasets() + " --repeat 0" + o),
                     "--repeat: must be at least 1, got 0");
  expectOneLineError(runCli("compare " + datasets() + " -j 0" + o), "-j: must be at least 1");
  expectOneLineError(runCli("compare " + datasets() + " --bogus" + o), "--bogus");
  expectOneLineError(runCli("compare " + datasets() + " --interpolator magic" + o),
                     "--interpolator: 'magic'");
  expectOneLineError(runCli("compare " + datasets() + " --dataset " + q(t / "nosettings") + o),
                     "sequence 'nosettings' (" + (t / "nosettings").string() +
                         "): no settings.yaml in the dataset folder and no --settings FILE");
  expectOneLineError(runCli("compare " + datasets() + o + " -- --no-such-run-option"),
                     "--no-such-run-option");
  expectOneLineError(runCli("compare " + datasets() + o + " -- --out /tmp/x"), "compare sets --out");
  expectOneLineError(runCli("compare " + datasets()), "--out");
  expectOneLineError(runCli("compare --collect " + q(t / "nothing")), "compare.json: not found");
  expectOneLineError(runCli("compare --collect " + q(out) + " --configs off"),
                     "--collect: takes the output folder only, not --configs");
  expectOneLineError(runCli("compare " + datasets() + o + " --emit-jobs " + q(t / "no" / "jobs.txt")),
                     "--emit-jobs: ");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(t / "nosettings" / "settings.yaml"));
}

TEST_F(CompareCli, WritesAnHtmlReportWithASectionPerSequenceAndCollectRewritesIt) {
  TempDir t("compare-report");
  const fs::path out = t / "out";
  auto r = runCli("compare " + datasets() + " --configs off,adaptive --quiet --out " + q(out) +
                  " -- --max-frames 15");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("report.html"), std::string::npos) << r.output;
  ASSERT_TRUE(fs::exists(out / "report.html"));
  const std::string html = expectReport(out, {"pan-a", "pan-b"});
  for (int k = 1; k <= 2; ++k) {
    const std::string seq = "seq-" + std::to_string(k);
    EXPECT_EQ(occurrences(html, "<polyline id=\"" + seq + "-gt\""), 1u);
    for (const char* c : {"off", "adaptive"})
      for (const char* plot : {"-traj-", "-error-", "-theta-", "-inliers-"})
        EXPECT_EQ(occurrences(html, "<polyline id=\"" + seq + plot + c + "\""), 1u) << seq << plot << c;
  }
  EXPECT_EQ(occurrences(html, "<table class=\"ate\">"), 2u);
  EXPECT_NE(html.find("beta 0.0300"), std::string::npos);
  // the links are relative and lead to the run folders
  for (const char* seq : {"pan-a", "pan-b"})
    for (const char* c : {"off", "adaptive"}) {
      const std::string href = std::string("runs/") + seq + "/" + c + "/";
      EXPECT_NE(html.find("<a href=\"" + href + "\">"), std::string::npos) << href;
      EXPECT_TRUE(fs::exists(out / href / "stats.json")) << href;
    }
  // --collect writes it again
  fs::remove(out / "report.html");
  auto c = runCli("compare --collect " + q(out));
  ASSERT_EQ(c.exitCode, 0) << c.output;
  EXPECT_EQ(readText(out / "report.html"), html);
}

TEST_F(CompareCli, TheReportOpensInHeadlessChromium) {
  std::string browser;
  for (const char* b : {"chromium", "chromium-browser", "google-chrome"})
    if (std::system(("command -v " + std::string(b) + " > /dev/null 2>&1").c_str()) == 0) {
      browser = b;
      break;
    }
  if (browser.empty())
    GTEST_SKIP() << "no chromium, chromium-browser or google-chrome on PATH: report.html is not rendered "
                    "(the text checks of the other tests still hold)";
  TempDir t("compare-chromium");
  // a browser that cannot start here at all (no display libraries, a container without /dev/shm)
  // is as good as absent: skip, saying why; one that starts must render the report
  const std::string probe = browser + " --headless --disable-gpu --no-sandbox --dump-dom about:blank > " +
                            q(t / "probe.log") + " 2>&1";
  if (std::system(probe.c_str()) != 0)
    GTEST_SKIP() << browser << " is installed but does not start headless here: " << readText(t / "probe.log");
  const fs::path out = t / "out";
  auto r = runCli("compare --dataset " + q(panA()) + " --configs off --quiet --out " + q(out) +
                  " -- --max-frames 10");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const fs::path png = t / "report.png", log = t / "chromium.log";
  const std::string cmd = browser +
                          " --headless --disable-gpu --no-sandbox --hide-scrollbars --enable-logging=stderr --v=0"
                          " --window-size=1000,2400 --screenshot=" +
                          q(png) + " " + q("file://" + (out / "report.html").string()) + " > " + q(log) + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << readText(log);
  // no console message at all (the page has no script: any is a load or parse error)
  const std::string messages = readText(log);
  EXPECT_EQ(messages.find("CONSOLE"), std::string::npos) << messages;
  // every plot rendered: the "off" colour (#1f77b4) in four separate stretches of rows (top view,
  // error, theta, inliers), each with more of it than its legend's sample line alone
  const cv::Mat shot = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(shot.empty()) << png;
  std::vector<int> perRow(shot.rows, 0);
  for (int y = 0; y < shot.rows; ++y)
    for (int x = 0; x < shot.cols; ++x) {
      const cv::Vec3b& c = shot.at<cv::Vec3b>(y, x);  // BGR
      if (std::abs(c[0] - 180) < 40 && std::abs(c[1] - 119) < 40 && std::abs(c[2] - 31) < 40) ++perRow[y];
    }
  std::vector<int> clusters;
  int gap = 1000;
  for (int y = 0; y < shot.rows; ++y) {
    if (perRow[y] == 0) {
      ++gap;
      continue;
    }
    if (gap > 20) clusters.push_back(0);
    clusters.back() += perRow[y];
    gap = 0;
  }
  int plots = 0;
  for (int n : clusters) plots += n >= 100;
  std::printf("  off-coloured pixels per stretch of rows:");
  for (int n : clusters) std::printf(" %d", n);
  std::printf("\n");
  EXPECT_GE(plots, 4) << "stretches of rows with the off colour: " << clusters.size();
}

TEST_F(CompareCli, EmitJobsRunByGnuParallelThenCollect) {
  if (std::system("command -v parallel > /dev/null 2>&1") != 0)
    GTEST_SKIP()
        << "GNU parallel is not on PATH (scripts/install-deps.sh installs it): the emit-jobs + parallel "
           "+ collect path is not tested";
  TempDir t("compare-jobs");
  const fs::path out = t / "out", jobs = t / "jobs.txt";
  auto e = runCli("compare " + datasets() + " --configs off,adaptive --emit-jobs " + q(jobs) + " --out " +
                  q(out) + " -- --max-frames 25");
  ASSERT_EQ(e.exitCode, 0) << e.output;
  EXPECT_NE(e.output.find("wrote 4 job lines"), std::string::npos) << e.output;
  EXPECT_TRUE(fs::exists(out / "compare.json"));
  EXPECT_FALSE(fs::exists(out / "results.json")) << "emit-jobs runs nothing";
  const auto lines0 = lines(readText(jobs));
  ASSERT_EQ(lines0.size(), 4u);
  // collect before anything ran: every cell "not run", exit 3
  auto early = runCli("compare --collect " + q(out));
  EXPECT_EQ(early.exitCode, 3) << early.output;
  EXPECT_NE(early.output.find("| pan-a | not run | not run |"), std::string::npos) << early.output;
  for (const auto& l : lines0) {
    EXPECT_EQ(l.rfind(std::string(INTERPSLAM_CLI) + " run --dataset /", 0), 0u) << l;
    EXPECT_NE(l.find("--max-frames 25"), std::string::npos) << l;
    EXPECT_NE(l.find("/run.log 2>&1; rc=$?; echo $rc > "), std::string::npos) << l;
  }
  // a line is a shell command whose status is the run's: a run that fails is seen by the runner
  // and its cell gives the exit code
  {
    std::string bad = lines0[0];
    const std::string from = "--max-frames 25";
    bad.replace(bad.find(from), from.size(), "--max-frames 0");
    EXPECT_NE(std::system(bad.c_str()), 0) << bad;
    auto c = runCli("compare --collect " + q(out));
    EXPECT_EQ(c.exitCode, 3) << c.output;
    EXPECT_NE(c.output.find("| pan-a | failed (exit 2) | not run |"), std::string::npos) << c.output;
  }

  const std::string par = "cd " + q(t.path()) + " && parallel -j 2 < " + q(jobs) + " > parallel.log 2>&1";
  ASSERT_EQ(std::system(par.c_str()), 0) << readText(t / "parallel.log");
  auto c = runCli("compare --collect " + q(out));
  ASSERT_EQ(c.exitCode, 0) << c.output;
  EXPECT_NE(c.output.find("| sequence | off | adaptive |"), std::string::npos) << c.output;
  const json j = expectResultsAgree(out);
  for (const auto& s : j["sequences"])
    for (const char* cfg : {"off", "adaptive"}) EXPECT_EQ(s["cells"][cfg]["status"], "ok") << s.dump();
  // everything finished: emitting again gives no job, and a local run runs nothing
  auto again = runCli("compare " + datasets() + " --configs off,adaptive --emit-jobs " + q(jobs) + " --out " +
                      q(out) + " -- --max-frames 25");
  ASSERT_EQ(again.exitCode, 0) << again.output;
  EXPECT_NE(again.output.find("wrote 0 job lines"), std::string::npos) << again.output;
  EXPECT_TRUE(readText(jobs).empty());
}

TEST_F(CompareCli, EmitSlurmWritesAJobArrayWhoseTasksRunTheRuns) {
  // --emit-slurm: a job-array script over OUT/jobs.txt, one task a run, -j at a time. Each task is
  // run here as Slurm would run it (SLURM_ARRAY_TASK_ID set, the script run by bash); a real
  // cluster is not needed for that, and none is set up on a test machine.
  TempDir t("compare-slurm");
  const fs::path out = t / "out", script = t / "array.sh";
  auto e = runCli("compare " + datasets() + " --configs off,adaptive -j 3 --emit-slurm " + q(script) + " --out " +
                  q(out) + " -- --max-frames 12");
  ASSERT_EQ(e.exitCode, 0) << e.output;
  EXPECT_NE(e.output.find("4 tasks, at most 3 at a time"), std::string::npos) << e.output;
  const std::string text = readText(script);
  EXPECT_NE(text.find("#SBATCH --array=0-3%3\n"), std::string::npos) << text;
  EXPECT_NE(text.find("#SBATCH --output=" + (out / "slurm" / "%A_%a.log").string()), std::string::npos) << text;
  EXPECT_TRUE(fs::is_directory(out / "slurm")) << "Slurm does not create the log folder";
  EXPECT_EQ(lines(readText(out / "jobs.txt")).size(), 4u);
  EXPECT_EQ(std::system(("bash -n " + q(script)).c_str()), 0) << text;
  EXPECT_FALSE(fs::exists(out / "results.json")) << "emitting runs nothing";
  for (int k = 0; k < 4; ++k) {
    const std::string task = "SLURM_ARRAY_TASK_ID=" + std::to_string(k) + " bash " + q(script) + " > " +
                             q(t / ("task" + std::to_string(k) + ".log")) + " 2>&1";
    EXPECT_EQ(std::system(task.c_str()), 0) << readText(t / ("task" + std::to_string(k) + ".log"));
  }
  // a task beyond the array, and the script outside an array task, fail with a message
  EXPECT_NE(std::system(("SLURM_ARRAY_TASK_ID=4 bash " + q(script) + " > /dev/null 2>&1").c_str()), 0);
  EXPECT_NE(std::system(("env -u SLURM_ARRAY_TASK_ID bash " + q(script) + " > /dev/null 2>&1").c_str()), 0);
  auto c = runCli("compare --collect " + q(out));
  ASSERT_EQ(c.exitCode, 0) << c.output;
  const json j = expectResultsAgree(out);
  for (const auto& s : j["sequences"])
    for (const char* cfg : {"off", "adaptive"}) EXPECT_EQ(s["cells"][cfg]["status"], "ok") << s.dump();
  // all finished: nothing to submit
  auto again = runCli("compare " + datasets() + " --configs off,adaptive -j 3 --emit-slurm " + q(script) +
                      " --out " + q(out) + " -- --max-frames 12");
  ASSERT_EQ(again.exitCode, 0) << again.output;
  EXPECT_NE(again.output.find("nothing to submit"), std::string::npos) << again.output;
  expectOneLineError(runCli("compare " + datasets() + " --emit-slurm " + q(script) + " --emit-jobs " +
                            q(t / "j.txt") + " --out " + q(t / "o2")),
                     "--emit-slurm:");
}

TEST_F(CompareCli, EmitSlurmSubmittedToARealOneNodeClusterThenCollect) {
  // The script above, submitted to a real Slurm controller: scripts/slurm-local-cluster.sh starts
  // munged, slurmctld and slurmd on localhost (all state in a temporary folder), sbatch runs the
  // array, --collect gathers it. Skipped where a cluster cannot run (not root, slurm-wlm
  // absent, the daemons do not come up), with the script's reason.
  TempDir t("compare-slurm-cluster");
  const fs::path cluster = t / "cluster", out = t / "out", script = t / "array.sh";
  const std::string starter = q(fs::path(INTERPSLAM_SOURCE_DIR) / "scripts" / "slurm-local-cluster.sh");
  const CommandResult up = runShell(starter + " start " + q(cluster));
  if (up.exitCode != 0) GTEST_SKIP() << "no local Slurm cluster: " << up.output;
  struct Shutdown {
    std::string cmd;
    ~Shutdown() { runShell(cmd); }
  } shutdown{starter + " stop " + q(cluster)};
  const std::string env = "SLURM_CONF=" + q(cluster / "slurm.conf") + " ";

  auto e = runCli("compare " + datasets() + " --configs off,adaptive -j 2 --emit-slurm " + q(script) + " --out " +
                  q(out) + " --quiet -- --max-frames 12");
  ASSERT_EQ(e.exitCode, 0) << e.output;
  // submitted, then squeue polled until the array has left the queue (sbatch --wait polls at up
  // to 10-s intervals, which would make the test half a minute slower)
  const CommandResult sub = runShell(env + "timeout 600 sh -c 'id=$(sbatch --parsable " + script.string() +
                                     ") || exit 1; echo job $id; while squeue -h -j $id | grep -q .; do sleep 0.3; "
                                     "done'");
  ASSERT_EQ(sub.exitCode, 0) << sub.output;
  EXPECT_NE(sub.output.find("job "), std::string::npos) << sub.output;
  // one log a task, written by Slurm where the script said
  int logs = 0;
  for (const auto& f : fs::directory_iterator(out / "slurm")) logs += f.path().extension() == ".log";
  EXPECT_EQ(logs, 4) << "one Slurm log per array task";
  auto c = runCli("compare --collect " + q(out) + " --quiet");
  ASSERT_EQ(c.exitCode, 0) << c.output;
  const json j = expectResultsAgree(out);
  ASSERT_EQ(j["sequences"].size(), 2u);
  for (const auto& s : j["sequences"])
    for (const char* cfg : {"off", "adaptive"}) {
      EXPECT_EQ(s["cells"][cfg]["status"], "ok") << s.dump();
      EXPECT_GT(s["cells"][cfg]["ate_rmse"]["median"].get<double>(), 0.0) << s.dump();
    }
}

TEST_F(CompareCli, RepeatsGiveTheMedianAndTheSpread) {
  TempDir t("compare-repeat");
  const fs::path out = t / "out";
  auto r = runCli("compare --dataset " + q(panA()) + " --configs off --repeat 2 --seed 7 --quiet --out " +
                  q(out) + " -- --max-frames 20");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const json j = expectResultsAgree(out);
  const json& cell = j["sequences"][0]["cells"]["off"];
  ASSERT_EQ(cell["runs"].size(), 2u);
  EXPECT_EQ(cell["ate_rmse"]["count"], 2);
  const double a = cell["runs"][0]["ate_rmse"].get<double>(), b = cell["runs"][1]["ate_rmse"].get<double>();
  EXPECT_DOUBLE_EQ(cell["ate_rmse"]["median"].get<double>(), 0.5 * (a + b));
  EXPECT_DOUBLE_EQ(cell["ate_rmse"]["min"].get<double>(), std::min(a, b));
  EXPECT_NE(cell["text"].get<std::string>().find(" ("), std::string::npos) << cell.dump();
  for (int k = 1; k <= 2; ++k) {
    const json stats =
        json::parse(readText(out / "runs" / "pan-a" / ("off-r" + std::to_string(k)) / "stats.json"));
    EXPECT_EQ(stats["seed"], 6 + k) << "repeat k runs with seed + k - 1";
  }
}

TEST_F(CompareCli, ASignalStopsTheRunsWritesTheResultsSoFarAndTheSameCommandResumes) {
  TempDir t("compare-signal");
  auto s = runCli("synth slow-pan --out " + q(t / "long") + " --frames 150 --size 320x240 --quiet");
  ASSERT_EQ(s.exitCode, 0) << s.output;
  const fs::path out = t / "out";
  const std::string args =
      "compare --dataset " + q(t / "long") + " --configs off,adaptive --quiet --out " + q(out);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string cmd =
        "exec '" + std::string(INTERPSLAM_CLI) + "' " + args + " > " + q(t / "compare.log") + " 2>&1";
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // SIGTERM once the first run has started (its log exists), long before its 150 frames are done
  const fs::path firstLog = out / "runs" / "long" / "off" / "run.log";
  for (int i = 0; i < 2000 && !fs::exists(firstLog); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(fs::exists(firstLog));
  ::kill(pid, SIGTERM);
  int st = 0;
  ASSERT_EQ(::waitpid(pid, &st, 0), pid);
  ASSERT_TRUE(WIFEXITED(st)) << readText(t / "compare.log");
  EXPECT_EQ(WEXITSTATUS(st), 128 + SIGTERM) << readText(t / "compare.log");
  EXPECT_NE(readText(t / "compare.log").find("interrupted by SIGTERM"), std::string::npos)
      << readText(t / "compare.log");
  const json j = expectResultsAgree(out);
  EXPECT_EQ(j["sequences"][0]["cells"]["off"]["text"], "interrupted (SIGTERM)");
  EXPECT_EQ(j["sequences"][0]["cells"]["adaptive"]["text"], "not run");
  auto again = runCli(args);
  ASSERT_EQ(again.exitCode, 0) << again.output;
  const json k = expectResultsAgree(out);
  for (const char* c : {"off", "adaptive"})
    EXPECT_EQ(k["sequences"][0]["cells"][c]["status"], "ok") << k.dump();
  EXPECT_EQ(k["sequences"][0]["cells"]["off"]["runs"][0]["frames"], 150);
}

TEST(CompareCliMono, MonocularRunsAreAlignedWithSim3AndKittiGroundTruthIsRead) {
  // a KITTI-layout monocular sequence: poses.txt with times.txt; the cell is eval's Sim3 ATE
  TempDir t("compare-mono");
  auto s = runCli("synth street-turns --out " + q(t / "street") + " --frames 40 --size 620x188 --quiet");
  ASSERT_EQ(s.exitCode, 0) << s.output;
  const fs::path out = t / "out";
  auto r = runCli("compare --dataset " + q(t / "street") + " --configs off --quiet --out " + q(out));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const json j = expectResultsAgree(out);
  const json& cell = j["sequences"][0]["cells"]["off"];
  ASSERT_EQ(cell["status"], "ok") << cell.dump();
  EXPECT_EQ(cell["runs"][0]["mode"], "mono");
  // the report's top view holds the Sim3-aligned trajectory
  const std::string html = expectReport(out, {"street"});
  EXPECT_NE(html.find("<polyline id=\"seq-1-traj-off\""), std::string::npos);
  const std::string evalArgs = "eval " + q(t / "street" / "poses.txt") + " " +
                               q(out / "runs" / "street" / "off" / "trajectory.txt") + " --gt-times " +
                               q(t / "street" / "times.txt") + " --json --align ";
  auto sim3 = runCli(evalArgs + "sim3");
  ASSERT_EQ(sim3.exitCode, 0) << sim3.output;
  auto se3 = runCli(evalArgs + "se3");
  ASSERT_EQ(se3.exitCode, 0) << se3.output;
  const double rmse = cell["ate_rmse"]["median"].get<double>();
  EXPECT_NEAR(rmse, json::parse(sim3.output)["rmse"].get<double>(), 1e-9);
  EXPECT_GT(std::abs(rmse - json::parse(se3.output)["rmse"].get<double>()), 1e-3)
      << "a monocular map has its own scale";
}

TEST(CompareCliPreset, ThePapersExperimentsOnAFakeTreeOfRendersUnderTheRealNames) {
  // --preset paper-kitti / paper-tum over a data root laid out as the published datasets: a
  // KITTI sequences/00 with its ground truth in poses/00.txt, a TUM rgbd_dataset_freiburg1_360;
  // the runs use the paper's settings files (config/), the table puts the paper's published ATE
  // beside ours, the missing sequences are listed, and --collect keeps the published columns.
  TempDir t("compare-preset");
  const fs::path root = t / "data";
  auto k = runCli("synth street-turns --out " + q(root / "sequences" / "00") + " --frames 20 --noise 1 --quiet");
  ASSERT_EQ(k.exitCode, 0) << k.output;
  fs::create_directories(root / "poses");
  fs::rename(root / "sequences" / "00" / "poses.txt", root / "poses" / "00.txt");
  fs::remove(root / "sequences" / "00" / "settings.yaml");  // the preset brings the paper's
  auto m = runCli("synth slow-pan --out " + q(root / "rgbd_dataset_freiburg1_360") + " --frames 20 --quiet");
  ASSERT_EQ(m.exitCode, 0) << m.output;
  fs::remove(root / "rgbd_dataset_freiburg1_360" / "settings.yaml");

  const fs::path kout = t / "kitti";
  auto r = runCli("compare --preset paper-kitti --data-root " + q(root) + " --out " + q(kout) + " -- --max-frames 12");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("paper-kitti: 1 of its sequences found under"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not there: 01, 02, 03, 04, 05, 06, 07, 08, 09, 10"), std::string::npos) << r.output;
  const std::string table = readText(kout / "table.md");
  EXPECT_NE(table.find("| sequence | off | paper | adaptive | paper ORB-SLAM2 | paper InterpolationSLAM |"),
            std::string::npos) << table;
  EXPECT_NE(table.find(" | 0.3077 | 0.3545 |"), std::string::npos) << table;
  const std::string notRun = " (not run): 01, 02, 03, 04, 05, 06, 07, 08, 09, 10.";
  EXPECT_NE(table.find("Not found under "), std::string::npos) << table;
  EXPECT_NE(table.find(notRun), std::string::npos) << table;
  const json plan = json::parse(readText(kout / "compare.json"));
  EXPECT_EQ(plan["sequences"][0]["name"], "00");
  EXPECT_NE(plan["sequences"][0]["settings"].get<std::string>().find("config/KITTI00-02.yaml"), std::string::npos);
  EXPECT_EQ(fs::path(plan["sequences"][0]["ground_truth"].get<std::string>()).filename(), "00.txt");
  const json res = json::parse(readText(kout / "results.json"));
  EXPECT_EQ(res["sequences"][0]["cells"]["off"]["status"], "ok") << res.dump();
  EXPECT_EQ(res["sequences"][0]["cells"]["off"]["runs"][0]["mode"], "mono");
  EXPECT_EQ(res["missing"].size(), 10u) << res.dump();
  EXPECT_EQ(fs::path(res["missing_from"].get<std::string>()), fs::absolute(root));
  const std::string argv = plan["runs"][0]["argv"].dump();
  EXPECT_NE(argv.find("\"--beta\",\"0.03\""), std::string::npos) << argv;
  fs::remove(kout / "table.md");
  auto c = runCli("compare --collect " + q(kout));
  ASSERT_EQ(c.exitCode, 0) << c.output;
  EXPECT_NE(readText(kout / "table.md").find(" | 0.3077 | 0.3545 |"), std::string::npos);
  EXPECT_NE(readText(kout / "table.md").find(notRun), std::string::npos) << "--collect keeps the missing list";

  const fs::path tout = t / "tum";
  auto u = runCli("compare --preset paper-tum --data-root " + q(root) + " --configs off --quiet --out " + q(tout) +
                  " -- --max-frames 12");
  ASSERT_EQ(u.exitCode, 0) << u.output;
  const std::string tt = readText(tout / "table.md");
  EXPECT_NE(tt.find("| fr1\\_360 | **"), std::string::npos) << tt;
  EXPECT_NE(tt.find(" | 0.1602 | 0.1366 |"), std::string::npos) << tt;
  const json tr = json::parse(readText(tout / "results.json"));
  EXPECT_EQ(tr["sequences"][0]["cells"]["off"]["runs"][0]["mode"], "rgbd");

  expectOneLineError(runCli("compare --preset paper-kitti --data-root " + q(t / "nothing") + " --out " + q(t / "x")),
                     "--data-root:");
  expectOneLineError(runCli("compare --preset paper-kitti --data-root " + q(root) + " --dataset " + q(root) +
                            " --out " + q(t / "x")),
                     "--preset: takes its sequences from --data-root");
  EXPECT_FALSE(fs::exists(t / "x"));
}
