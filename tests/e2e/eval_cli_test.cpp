// `interpslam eval` end to end: files in a temp dir, the real binary, its stdout and exit code.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <random>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "eval/ate.hpp"
#include "eval/report.hpp"
#include "geometry/se3.hpp"
#include "io/trajectory.hpp"
#include "test_support.hpp"

using namespace interpslam;
using interpslam::test::runCli;
using interpslam::test::TempDir;
using interpslam::test::writeText;
using interpslam::test::expectOneLineError;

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

// Ground truth (a 3D curve, 30 Hz, 20 s) and an estimate moved rigidly and scaled by 1 / s_k in
// 4-s window k, s_k = 1.2, 1.6, 2.0, 2.4, 2.8: window scales s_k, drift 2.8 / 1.2.
void writeScaleSteps(const TempDir& dir) {
  std::string gt, est;
  const Eigen::Matrix3d Ra = expSO3({0.4, -0.2, 1.3});
  const Eigen::Vector3d ta(3.0, -1.0, 0.5);
  for (int i = 0; i < 600; ++i) {
    const double t = i / 30.0;
    const Eigen::Vector3d p(2.0 * std::cos(0.3 * t) + 0.5 * std::cos(0.9 * t),
                            2.0 * std::sin(0.3 * t) + 0.3 * std::sin(1.1 * t),
                            0.4 * std::sin(0.5 * t) + 0.1 * t);
    const Eigen::Matrix3d R = expSO3({0.1 * t, 0.05 * t, 0.2 * std::sin(t)});
    const double s = 1.2 + 0.4 * (i / 120);  // window k = i / 120 (t = 4 k exactly at i = 120 k)
    gt += tumLine(t, p, Eigen::Quaterniond(R));
    est += tumLine(t, Ra * (p / s) + ta, Eigen::Quaterniond(Ra * R));
  }
  writeText(dir / "gt.txt", gt);
  writeText(dir / "est.txt", est);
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

TEST(EvalCli, ScaleWindowsTableEndsWithTheDriftLine) {
  TempDir dir("evalcli");
  writeScaleSteps(dir);
  auto r = runCli("eval " + q(dir / "gt.txt") + " " + q(dir / "est.txt") + " --align sim3 --scale-windows 4");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("ATE trans"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("Scale per 4-s window"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("scale drift (largest / smallest): 2.333333 over 5 windows"), std::string::npos)
      << r.output;
  // one line a window
  for (const char* scale : {"1.200000", "1.600000", "2.000000", "2.400000", "2.800000"})
    EXPECT_NE(r.output.find(scale), std::string::npos) << scale << " in " << r.output;
}

TEST(EvalCli, ScaleWindowsJsonAddsScaleDriftWhateverTheAlignment) {
  TempDir dir("evalcli");
  writeScaleSteps(dir);
  const std::string files = q(dir / "gt.txt") + " " + q(dir / "est.txt");
  std::optional<double> first;
  for (const char* align : {"sim3", "se3", "none"}) {
    auto r = runCli("eval " + files + " --align " + align + " --json --scale-windows 4");
    ASSERT_EQ(r.exitCode, 0) << r.output;
    auto j = nlohmann::json::parse(r.output);
    std::set<std::string> keys;
    for (auto it = j.begin(); it != j.end(); ++it) keys.insert(it.key());
    EXPECT_EQ(keys, (std::set<std::string>{"rmse", "mean", "median", "std", "min", "max", "pairs", "scale",
                                           "scale_drift"}));
    const auto& d = j["scale_drift"];
    EXPECT_NEAR(d["drift"].get<double>(), 2.8 / 1.2, 1e-6) << align;
    EXPECT_NEAR(d["min_scale"].get<double>(), 1.2, 1e-6);
    EXPECT_NEAR(d["max_scale"].get<double>(), 2.8, 1e-6);
    EXPECT_EQ(d["window_s"].get<double>(), 4.0);
    ASSERT_EQ(d["windows"].size(), 5u);
    EXPECT_EQ(d["windows"][0]["pairs"].get<int>(), 120);
    EXPECT_NEAR(d["windows"][2]["scale"].get<double>(), 2.0, 1e-6);
    EXPECT_NEAR(d["windows"][2]["start"].get<double>(), 8.0, 1e-9);
    EXPECT_NEAR(d["windows"][2]["end"].get<double>(), 12.0, 1e-9);
    EXPECT_LT(d["windows"][2]["rmse"].get<double>(), 1e-6);
    EXPECT_TRUE(d["skipped"].empty());
    if (!first) first = d["drift"].get<double>();
    EXPECT_EQ(d["drift"].get<double>(), *first) << "the windows do not depend on --align";
    // the global ATE is as without the flag
    auto plain = runCli("eval " + files + " --align " + align + " --json");
    auto jp = nlohmann::json::parse(plain.output);
    EXPECT_EQ(j["rmse"], jp["rmse"]);
    EXPECT_EQ(j["scale"], jp["scale"]);
  }
}

TEST(EvalCli, JsonWithoutScaleWindowsIsUnchanged) {
  TempDir dir("evalcli");
  writeScaleSteps(dir);
  auto r = runCli("eval " + q(dir / "gt.txt") + " " + q(dir / "est.txt") + " --align sim3 --json");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  auto j = nlohmann::json::parse(r.output);
  std::set<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.insert(it.key());
  EXPECT_EQ(keys, (std::set<std::string>{"rmse", "mean", "median", "std", "min", "max", "pairs", "scale"}));
  // byte for byte the library's summary
  AteResult ref =
      computeAte(readTrajectory(dir / "gt.txt"), readTrajectory(dir / "est.txt"), AlignMode::Sim3);
  EXPECT_EQ(r.output, ateSummaryJson(ref) + "\n");
  auto t = runCli("eval " + q(dir / "gt.txt") + " " + q(dir / "est.txt") + " --align sim3");
  EXPECT_EQ(t.output.find("Scale per"), std::string::npos) << t.output;
}

TEST(EvalCli, ScaleWindowsPlotHasTheScalePanelAndReportTheObject) {
  TempDir dir("evalcli");
  writeScaleSteps(dir);
  const std::string files = q(dir / "gt.txt") + " " + q(dir / "est.txt");
  auto r = runCli("eval " + files + " --align sim3 --scale-windows 4 --plot " + q(dir / "plot.svg") +
                  " --report " + q(dir / "report.json"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::string svg = test::readText(dir / "plot.svg");
  EXPECT_NE(svg.find("id=\"scale\""), std::string::npos);
  EXPECT_NE(svg.find("id=\"error\""), std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  auto j = nlohmann::json::parse(test::readText(dir / "report.json"));
  ASSERT_TRUE(j.contains("scale_drift"));
  EXPECT_NEAR(j["scale_drift"]["drift"].get<double>(), 2.8 / 1.2, 1e-6);
  EXPECT_EQ(j["scale_drift"]["windows"].size(), 5u);

  auto plain = runCli("eval " + files + " --align sim3 --plot " + q(dir / "plain.svg") + " --report " +
                      q(dir / "plain.json"));
  ASSERT_EQ(plain.exitCode, 0) << plain.output;
  EXPECT_EQ(test::readText(dir / "plain.svg").find("id=\"scale\""), std::string::npos);
  EXPECT_FALSE(nlohmann::json::parse(test::readText(dir / "plain.json")).contains("scale_drift"));
}

TEST(EvalCli, ScaleWindowsWithFewerThanTwoWindowsIsNotAnError) {
  TempDir dir("evalcli");
  writeScaleSteps(dir);
  const std::string files = q(dir / "gt.txt") + " " + q(dir / "est.txt");
  auto r = runCli("eval " + files + " --scale-windows 100");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("scale drift: needs at least 2 windows with motion"), std::string::npos)
      << r.output;
  auto j = runCli("eval " + files + " --scale-windows 100 --json");
  ASSERT_EQ(j.exitCode, 0) << j.output;
  auto d = nlohmann::json::parse(j.output)["scale_drift"];
  EXPECT_TRUE(d["drift"].is_null());
  EXPECT_EQ(d["windows"].size(), 1u);
}

TEST(EvalCli, BadScaleWindowsIsOneLineAndWritesNothing) {
  TempDir dir("evalcli");
  writeScaleSteps(dir);
  const std::string files = q(dir / "gt.txt") + " " + q(dir / "est.txt");
  for (const char* bad : {"0", "-4", "nan", "inf", "abc", "4s", "''"}) {
    expectOneLineError(runCli("eval " + files + " --scale-windows " + bad + " --plot " + q(dir / "p.svg") +
                              " --report " + q(dir / "r.json")),
                       "--scale-windows");
    EXPECT_FALSE(std::filesystem::exists(dir / "p.svg")) << bad;
    EXPECT_FALSE(std::filesystem::exists(dir / "r.json")) << bad;
  }
  // validated before any file is read
  expectOneLineError(runCli("eval " + q(dir / "nope.txt") + " " + q(dir / "est.txt") + " --scale-windows 0"),
                     "--scale-windows");
}
