// `interpslam eval` end to end: files in a temp dir, the real binary, its stdout and exit code.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "eval/ate.hpp"
#include "geometry/se3.hpp"
#include "io/trajectory.hpp"
#include "test_support.hpp"

using namespace interpslam;
using interpslam::test::runCli;
using interpslam::test::TempDir;
using interpslam::test::writeText;

namespace {

std::string tumLine(double t, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", t, p.x(), p.y(), p.z(), q.x(), q.y(),
                q.z(), q.w());
  return buf;
}

// Ground truth and a noisy, scaled, moved estimate (TUM), with the estimate's stamps 5 ms late.
void writePair(const TempDir& dir, int n = 100) {
  std::mt19937 rng(5);
  std::normal_distribution<double> N(0.0, 1.0);
  std::string gt = "# timestamp tx ty tz qx qy qz qw\n", est;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d Ra = expSO3({0.1, 0.2, -0.3});
  const Eigen::Vector3d ta(1, 2, 3);
  for (int i = 0; i < n; ++i) {
    gt += tumLine(0.1 * i, p, Eigen::Quaterniond(R));
    Eigen::Vector3d pe = 0.5 * (Ra * p) + ta + 0.02 * Eigen::Vector3d(N(rng), N(rng), N(rng));
    est += tumLine(0.1 * i + 0.005, pe, Eigen::Quaterniond(Ra * R));
    p += Eigen::Vector3d(0.3, 0.1 * N(rng), 0.05 * N(rng));
    R = R * expSO3({0.02 * N(rng), 0.02 * N(rng), 0.05 * N(rng)});
  }
  writeText(dir / "gt.txt", gt);
  writeText(dir / "est.txt", est);
}

std::string q(const std::filesystem::path& p) { return "'" + p.string() + "'"; }

// Exit code 2 and exactly one line of output.
void expectOneLineError(const test::CommandResult& r, const std::string& mustContain) {
  EXPECT_EQ(r.exitCode, 2) << r.output;
  std::string out = r.output;
  while (!out.empty() && out.back() == '\n') out.pop_back();
  EXPECT_FALSE(out.empty());
  EXPECT_EQ(out.find('\n'), std::string::npos) << r.output;
  EXPECT_NE(out.find(mustContain), std::string::npos) << "expected '" << mustContain << "' in: " << r.output;
}

}  // namespace

TEST(EvalCli, JsonHasExactlyTheEightKeysAndTheLibraryValues) {
  TempDir dir("evalcli");
  writePair(dir);
  auto r = runCli("eval " + q(dir / "gt.txt") + " " + q(dir / "est.txt") + " --align sim3 --json");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  auto j = nlohmann::json::parse(r.output);  // the whole output is one JSON object
  std::set<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.insert(it.key());
  EXPECT_EQ(keys, (std::set<std::string>{"rmse", "mean", "median", "std", "min", "max", "pairs", "scale"}));

  AteResult ref = computeAte(readTrajectory(dir / "gt.txt"), readTrajectory(dir / "est.txt"), AlignMode::Sim3);
  EXPECT_EQ(j["pairs"].get<int>(), 100);
  EXPECT_NEAR(j["rmse"].get<double>(), ref.stats.rmse, 1e-12);
  EXPECT_NEAR(j["mean"].get<double>(), ref.stats.mean, 1e-12);
  EXPECT_NEAR(j["median"].get<double>(), ref.stats.median, 1e-12);
  EXPECT_NEAR(j["std"].get<double>(), ref.stats.std, 1e-12);
  EXPECT_NEAR(j["min"].get<double>(), ref.stats.min, 1e-12);
  EXPECT_NEAR(j["max"].get<double>(), ref.stats.max, 1e-12);
  EXPECT_NEAR(j["scale"].get<double>(), 2.0, 0.01);  // the estimate is at half scale
  EXPECT_NEAR(j["rmse"].get<double>(), 2 * 0.02 * std::sqrt(3.0), 0.015);  // the noise, back at full scale
}

TEST(EvalCli, JsonValuesWithoutAlignmentAreHandChecked) {
  TempDir dir("evalcli");
  std::string gt, est;
  for (int i = 0; i < 4; ++i) {
    gt += tumLine(i, {double(i), 0, 0}, Eigen::Quaterniond::Identity());
    est += tumLine(i, {double(i), i + 1.0, 0}, Eigen::Quaterniond::Identity());
  }
  writeText(dir / "gt.txt", gt);
  writeText(dir / "est.txt", est);
  auto r = runCli("eval " + q(dir / "gt.txt") + " " + q(dir / "est.txt") + " --align none --json");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  auto j = nlohmann::json::parse(r.output);
  EXPECT_NEAR(j["rmse"].get<double>(), std::sqrt(7.5), 1e-9);
  EXPECT_NEAR(j["mean"].get<double>(), 2.5, 1e-9);
  EXPECT_NEAR(j["median"].get<double>(), 2.5, 1e-9);
  EXPECT_NEAR(j["std"].get<double>(), std::sqrt(1.25), 1e-9);
  EXPECT_NEAR(j["min"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(j["max"].get<double>(), 4.0, 1e-9);
  EXPECT_EQ(j["pairs"].get<int>(), 4);
  EXPECT_EQ(j["scale"].get<double>(), 1.0);
}

TEST(EvalCli, DefaultPrintsATableWithRpeAndKitti) {
  TempDir dir("evalcli");
  writePair(dir);
  auto r = runCli("eval " + q(dir / "gt.txt") + " " + q(dir / "est.txt") + " --rpe --delta 2 --kitti");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("ATE trans"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("RPE trans"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("path too short"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("pairs: 100"), std::string::npos) << r.output;
}

TEST(EvalCli, KittiFormatWithTimes) {
  TempDir dir("evalcli");
  std::string gt, est, times;
  for (int i = 0; i < 1101; ++i) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "1 0 0 0 0 1 0 0 0 0 1 %d\n", i);
    gt += buf;
    std::snprintf(buf, sizeof buf, "1 0 0 0 0 1 0 0 0 0 1 %.4f\n", 1.02 * i);
    est += buf;
    std::snprintf(buf, sizeof buf, "%.2f\n", 0.1 * i);
    times += buf;
  }
  writeText(dir / "gt.txt", gt);
  writeText(dir / "est.txt", est);
  writeText(dir / "times.txt", times);
  auto r = runCli("eval " + q(dir / "gt.txt") + " " + q(dir / "est.txt") + " --format kitti --times " +
                  q(dir / "times.txt") + " --align none --kitti --report " + q(dir / "r.json"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  auto j = nlohmann::json::parse(test::readText(dir / "r.json"));
  EXPECT_FALSE(j["kitti"]["path_too_short"].get<bool>());
  EXPECT_NEAR(j["kitti"]["translation_percent"].get<double>(), 2.0, 0.05);
  EXPECT_EQ(j["ate"]["pairs"].get<int>(), 1101);
}

TEST(EvalCli, PlotWritesAValidSvgAndReportWritesJson) {
  TempDir dir("evalcli");
  writePair(dir);
  auto r = runCli("eval " + q(dir / "gt.txt") + " " + q(dir / "est.txt") + " --align sim3 --rpe --plot " +
                  q(dir / "plot.svg") + " --report " + q(dir / "report.json") + " --json");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_TRUE(nlohmann::json::accept(r.output)) << r.output;  // stdout still only the summary
  std::string svg = test::readText(dir / "plot.svg");
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("<svg xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("<polyline id=\"estimate\""), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  auto j = nlohmann::json::parse(test::readText(dir / "report.json"));
  EXPECT_EQ(j["ate"]["pairs"].get<int>(), 100);
  EXPECT_EQ(j["ate"]["align"].get<std::string>(), "sim3");
  EXPECT_TRUE(j.contains("rpe"));
  EXPECT_FALSE(j.contains("kitti"));
  EXPECT_EQ(j["rpe"]["pairs"].get<int>(), 99);
  // nothing but the inputs and the two outputs (no temporary files left)
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 4);
}

TEST(EvalCli, MissingFile) {
  TempDir dir("evalcli");
  writePair(dir);
  expectOneLineError(runCli("eval " + q(dir / "gt.txt") + " " + q(dir / "nope.txt")), "nope.txt: file not found");
}

TEST(EvalCli, MalformedLineNamesFileAndLine) {
  TempDir dir("evalcli");
  writePair(dir);
  writeText(dir / "bad.txt", "0.0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 1\n0.2 0 0 0 0 0 1\n");
  expectOneLineError(runCli("eval " + q(dir / "bad.txt") + " " + q(dir / "est.txt")), "bad.txt:3:");
}

TEST(EvalCli, NaNIsRejected) {
  TempDir dir("evalcli");
  writePair(dir);
  writeText(dir / "nan.txt", "0.0 0 0 0 0 0 0 1\n0.1 nan 0 0 0 0 0 1\n");
  expectOneLineError(runCli("eval " + q(dir / "gt.txt") + " " + q(dir / "nan.txt")), "nan.txt:2:");
}

TEST(EvalCli, UnsortedTimestamps) {
  TempDir dir("evalcli");
  writePair(dir);
  writeText(dir / "uns.txt", "0.0 0 0 0 0 0 0 1\n0.2 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 1\n");
  expectOneLineError(runCli("eval " + q(dir / "uns.txt") + " " + q(dir / "est.txt")), "uns.txt:3:");
}

TEST(EvalCli, EmptyGroundTruth) {
  TempDir dir("evalcli");
  writePair(dir);
  writeText(dir / "empty.txt", "# nothing here\n\n");
  expectOneLineError(runCli("eval " + q(dir / "empty.txt") + " " + q(dir / "est.txt")), "empty.txt");
}

TEST(EvalCli, NoOverlapWithinMaxDiffLeavesNoOutputFiles) {
  TempDir dir("evalcli");
  writePair(dir);
  writeText(dir / "late.txt", "100.0 0 0 0 0 0 0 1\n100.1 0 0 0 0 0 0 1\n");
  expectOneLineError(runCli("eval " + q(dir / "gt.txt") + " " + q(dir / "late.txt") + " --plot " +
                            q(dir / "p.svg") + " --report " + q(dir / "r.json")),
                     "--max-diff");
  EXPECT_FALSE(std::filesystem::exists(dir / "p.svg"));
  EXPECT_FALSE(std::filesystem::exists(dir / "r.json"));
  // 5 ms late stamps do not match with a 1 ms window either
  expectOneLineError(runCli("eval " + q(dir / "gt.txt") + " " + q(dir / "est.txt") + " --max-diff 0.001"),
                     "no timestamps");
}

TEST(EvalCli, BadOptions) {
  TempDir dir("evalcli");
  writePair(dir);
  const std::string files = q(dir / "gt.txt") + " " + q(dir / "est.txt");
  expectOneLineError(runCli("eval " + files + " --frobnicate"), "frobnicate");
  expectOneLineError(runCli("eval " + files + " --align affine"), "--align");
  expectOneLineError(runCli("eval " + files + " --format euroc"), "--format");
  expectOneLineError(runCli("eval " + files + " --max-diff -1"), "--max-diff");
  expectOneLineError(runCli("eval " + files + " --max-diff nan"), "--max-diff");
  expectOneLineError(runCli("eval " + files + " --rpe --delta 0"), "--delta");
  expectOneLineError(runCli("eval " + files + " --rpe --delta-unit meters"), "--delta-unit");
  expectOneLineError(runCli("eval " + files + " --rpe --delta 1.5"), "--delta");
  expectOneLineError(runCli("eval " + files + " --rpe --delta 1000"), "RPE");
  expectOneLineError(runCli("eval " + q(dir / "gt.txt")), "est");
}
