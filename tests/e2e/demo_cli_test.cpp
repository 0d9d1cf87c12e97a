// interpslam demo: policies x seeds on the embedded synthetic sequence, the table with the ATE over
// the frames every policy tracked, and its handling of bad options.
#include <gtest/gtest.h>

#include "io/trajectory.hpp"
#include "test_support.hpp"

using namespace interpslam;
using namespace interpslam::test;
namespace fs = std::filesystem;

TEST(DemoCli, ComparesPoliciesOverSeeds) {
  TempDir out;
  auto r = runCli("demo --scenario spin --frames 30 --seeds 1,2 --policies off,always --blur 1 --noise 0 --quiet "
                  "--windows 5-20,25-29 --out '" + out.path().string() + "'");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("mean over 2 seeds"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ATE common"), std::string::npos) << r.output;
  for (const char* seed : {"seed1", "seed2"})
    for (const char* policy : {"run-off", "run-always"}) {
      fs::path run = out / seed / policy;
      EXPECT_TRUE(fs::exists(run / "stats.json")) << run;
      EXPECT_TRUE(fs::exists(run / "trajectory.svg")) << run;
      EXPECT_EQ(readTumTrajectory(run / "trajectory.txt").size(), 30u) << run;
    }
  // one table row per seed and policy
  int rows = 0;
  for (std::size_t p = 0; (p = r.output.find("30/30", p)) != std::string::npos; ++p) ++rows;
  EXPECT_EQ(rows, 4) << r.output;
  // the windowed RPE rot: every frame tracked, so 15 + 4 pairs per run, 38 over both seeds
  EXPECT_NE(r.output.find("inside --windows 5-20,25-29"), std::string::npos) << r.output;
  int windowRows = 0;
  for (std::size_t p = 0; (p = r.output.find("(19 pairs)", p)) != std::string::npos; ++p) ++windowRows;
  EXPECT_EQ(windowRows, 4) << r.output;
  EXPECT_NE(r.output.find("(38 pairs, rms over all seeds)"), std::string::npos) << r.output;
  // compare's results of the same runs: one row a seed, the demo's ATE in the cells, the report,
  // and compare --collect rebuilds them from the run folders (they count as finished runs)
  EXPECT_NE(r.output.find("report: "), std::string::npos) << r.output;
  EXPECT_TRUE(fs::is_regular_file(out / "report.html"));
  const std::string table = readText(out / "table.md");
  EXPECT_NE(table.find("| sequence | off | always |"), std::string::npos) << table;
  EXPECT_NE(table.find("| spin-seed1 |"), std::string::npos) << table;
  EXPECT_NE(table.find("| spin-seed2 |"), std::string::npos) << table;
  EXPECT_EQ(table.find("not run"), std::string::npos) << table;
  fs::remove(out / "table.md");
  auto c = runCli("compare --collect '" + out.path().string() + "'");
  EXPECT_EQ(c.exitCode, 0) << c.output;
  EXPECT_EQ(readText(out / "table.md"), table);
}

TEST(DemoCli, BadOptionsAreOneLineExitTwo) {
  TempDir out;
  const std::string o = " --quiet --out '" + out.path().string() + "'";
  struct Case {
    std::string args, expect;
  };
  std::vector<Case> cases = {
      {"demo --policies off,bogus" + o, "--policies"},  {"demo --policies off,off" + o, "--policies"},
      {"demo --seeds 1,1" + o, "--seeds"},              {"demo --seeds x" + o, "--seeds"},
      {"demo --blur 0" + o, "--blur"},                  {"demo --noise -3" + o, "--noise"},
      {"demo --frames 10" + o, "--frames"},             {"demo --interpolator magic" + o, "--interpolator"},
      {"demo --scenario slow-pan" + o, "--scenario"},   {"demo --bogus" + o, "bogus"},
      {"demo --allow-keyframes maybe" + o, "--allow-keyframes"}, {"demo --fallback bogus" + o, "--fallback"},
      {"demo --realtime" + o, "--realtime"},
      {"demo --windows 5" + o, "--windows"},            {"demo --windows 20-5" + o, "--windows"},
      {"demo --windows 5-x" + o, "--windows"},          {"demo --frames 40 --windows 5-400" + o, "--windows"},
      {"demo --start -3" + o, "--start"},               {"demo --start 425" + o, "--start"},
      {"demo --scenario spin --start 400" + o, "--start"},
      // the values the defaults stand for ("not given") are refused when given
      {"demo --blur -1" + o, "--blur"},                 {"demo --noise -1" + o, "--noise"},
      {"demo --rate 0" + o, "--rate"},                  {"demo --frames 0" + o, "--frames"},
      {"demo --scenario pioneer --burst-frames 40" + o, "--burst-frames"},
      {"demo --scenario spin --burst-ramp 5" + o, "--burst-ramp"},
      {"demo --texture wood" + o, "--texture"},         {"demo --room-scale 0" + o, "--room-scale"},         {"demo --exposure 2" + o, "--exposure"},
  };
  for (const auto& c : cases) expectOneLineError(runCli(c.args), c.expect, c.args);
  EXPECT_TRUE(fs::is_empty(out.path()));
}
