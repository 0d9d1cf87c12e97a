// The HTML report of `interpslam compare` (src/run/compare_report.hpp) on small hand-made results,
// and the SVG chart it draws with (src/eval/svg_chart.hpp): every section and plot present, text
// escaped, markers where interpolation fired and where tracking was lost, a failed run that says
// so, no non-finite coordinates.
#include "run/compare_report.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <regex>
#include <sstream>

#include "eval/svg_chart.hpp"
#include "test_support.hpp"

using namespace interpslam;
using namespace interpslam::test;
namespace fs = std::filesystem;

namespace {

// A plan of one sequence "s" and one run of "off" in t/runs/s/off (not run yet).
ComparePlan oneRunPlan(const TempDir& t) {
  ComparePlan plan;
  plan.out = t.path();
  plan.configs = {"off"};
  CompareSequence seq;
  seq.name = "s";
  plan.sequences = {seq};
  CompareRun run;
  run.config = "off";
  run.dir = t.path() / "runs" / "s" / "off";
  run.argv = {"interpslam", "run"};
  plan.runs = {run};
  return plan;
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t k = s.find(what); k != std::string::npos; k = s.find(what, k + what.size())) ++n;
  return n;
}

Trajectory line(std::size_t n, double t0, double dx, double wiggle = 0.0) {
  Trajectory t;
  for (std::size_t i = 0; i < n; ++i) {
    StampedPose p;
    p.timestamp = t0 + 0.1 * static_cast<double>(i);
    p.T_wc.t = Eigen::Vector3d(dx * static_cast<double>(i), 0.02 * std::sin(static_cast<double>(i)) + wiggle,
                               0.5 * dx * static_cast<double>(i * i) / static_cast<double>(n));
    t.push_back(p);
  }
  return t;
}

// A run with per-frame data and a trajectory aligned to gt; `interpolatedAt` / `lostAt`: frame indices.
ReportRun okRun(const std::string& config, const Trajectory& gt, std::vector<std::size_t> interpolatedAt = {},
                std::vector<std::size_t> lostAt = {}) {
  ReportRun r;
  r.config = config;
  r.dir = "runs/seq/" + config;
  r.hasStats = true;
  r.beta = 0.03;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    r.timestamps.push_back(gt[i].timestamp);
    r.theta.push_back(0.01 + 0.005 * static_cast<double>(i % 5));
    r.inliers.push_back(200.0 + static_cast<double>(i));
    r.interpolated.push_back(std::find(interpolatedAt.begin(), interpolatedAt.end(), i) != interpolatedAt.end());
    r.tracked.push_back(std::find(lostAt.begin(), lostAt.end(), i) == lostAt.end());
  }
  r.ate = computeAte(gt, line(gt.size(), gt.front().timestamp, 0.1, 0.01), AlignMode::Se3);
  return r;
}

RunOutcome okOutcome(double rmse) {
  RunOutcome o;
  o.status = RunStatus::Ok;
  o.mode = "rgbd";
  o.frames = o.tracked = 20;
  o.ateRmse = rmse;
  o.atePairs = 20;
  return o;
}
RunOutcome failedOutcome(int code) {
  RunOutcome o;
  o.status = RunStatus::Failed;
  o.exitCode = code;
  return o;
}

struct Sample {
  CompareResults results;
  std::vector<ReportSequence> sequences;
};

// Two sequences, configs off and adaptive; the second's name needs escaping and its adaptive run failed.
Sample sample() {
  Sample s;
  s.results.configs = {"off", "adaptive"};
  const Trajectory gt = line(20, 100.0, 0.1);
  ReportSequence a;
  a.name = "room";
  a.groundTruth = gt;
  a.runs = {okRun("off", gt, {}, {7}), okRun("adaptive", gt, {3, 4})};
  a.links = {{"off", "runs/room/off"}, {"adaptive", "runs/room/adaptive"}};
  s.results.rows.push_back({"room", true, {{"off", {okOutcome(0.02)}}, {"adaptive", {okOutcome(0.01)}}}});
  ReportSequence b;
  b.name = "a<b>&\"c' d";
  b.groundTruth = gt;
  ReportRun failed;
  failed.config = "adaptive";
  failed.dir = "runs/a<b>&\"c' d/adaptive";
  failed.note = "failed: no finished result (see run.log)";
  b.runs = {okRun("off", gt), failed};
  b.links = {{"off", "runs/a<b>&\"c' d/off"}, {"adaptive", failed.dir}};
  s.results.rows.push_back({b.name, true, {{"off", {okOutcome(0.05)}}, {"adaptive", {failedOutcome(2)}}}});
  s.sequences = {a, b};
  return s;
}

void expectNoNonFiniteCoordinates(const std::string& html) {
  const std::regex attr("(points|d|cx|cy|x|y|x1|x2|y1|y2)=\"([^\"]*)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), attr); it != std::sregex_iterator(); ++it) {
    const std::string v = (*it)[2];
    EXPECT_EQ(v.find("nan"), std::string::npos) << v;
    EXPECT_EQ(v.find("inf"), std::string::npos) << v;
  }
}

}  // namespace

TEST(CompareReport, EverySectionAndPlotIsPresent) {
  const Sample s = sample();
  const std::string html = reportHtml(s.results, s.sequences);
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("</html>"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("http://cdn"), std::string::npos);
  EXPECT_EQ(count(html, "<section class=\"sequence\""), 2u);
  EXPECT_EQ(count(html, "<svg"), 8u);
  EXPECT_EQ(count(html, "</svg>"), 8u);
  for (const char* seq : {"seq-1", "seq-2"}) {
    for (const char* plot : {"-top", "-error", "-theta", "-inliers"})
      EXPECT_NE(html.find(std::string("<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"") + seq + plot + "\""),
                std::string::npos)
          << seq << plot;
    EXPECT_NE(html.find(std::string("id=\"") + seq + "-gt\""), std::string::npos);
  }
  for (const char* id : {"seq-1-traj-off", "seq-1-traj-adaptive", "seq-1-error-off", "seq-1-error-adaptive",
                         "seq-1-theta-off", "seq-1-theta-adaptive", "seq-1-inliers-off", "seq-1-inliers-adaptive"})
    EXPECT_NE(html.find(std::string("<polyline id=\"") + id + "\""), std::string::npos) << id;
  // beta as a dashed line in each theta plot
  EXPECT_EQ(count(html, "class=\"hline\""), 2u);
  EXPECT_NE(html.find("beta 0.0300"), std::string::npos);
  // the tables: the ATE row with its bold best, the tracking rows
  EXPECT_EQ(count(html, "<table class=\"ate\">"), 2u);
  EXPECT_EQ(count(html, "<table class=\"tracking\">"), 2u);
  EXPECT_NE(html.find("<td>0.0200</td><td><b>0.0100</b></td>"), std::string::npos) << html;
  // links to the run folders, relative
  EXPECT_NE(html.find("<a href=\"runs/room/off/\">off</a>"), std::string::npos);
  EXPECT_NE(html.find("<a href=\"runs/room/adaptive/\">adaptive</a>"), std::string::npos);
  expectNoNonFiniteCoordinates(html);
}

TEST(CompareReport, NamesAndPathsAreEscaped) {
  const Sample s = sample();
  const std::string html = reportHtml(s.results, s.sequences);
  EXPECT_EQ(html.find("a<b>"), std::string::npos);
  EXPECT_NE(html.find("<h2>a&lt;b&gt;&amp;&quot;c&#39; d</h2>"), std::string::npos);
  EXPECT_NE(html.find("href=\"runs/a%3Cb%3E%26%22c%27%20d/off/\""), std::string::npos) << html;
  EXPECT_EQ(urlPath("runs/x y/off"), "runs/x%20y/off");
  EXPECT_EQ(xmlEscape("<&>\"'"), "&lt;&amp;&gt;&quot;&#39;");
}

TEST(CompareReport, InterpolatedFramesAreMarkedOnTheTrajectory) {
  const Sample s = sample();
  const std::string html = reportHtml(s.results, s.sequences);
  // adaptive fired on frames 3 and 4 of the first sequence, nothing else fired
  EXPECT_EQ(count(html, "class=\"interp-marker\""), 2u);
  EXPECT_NE(html.find("adaptive interpolated"), std::string::npos);
  Sample none = sample();
  for (auto& seq : none.sequences)
    for (auto& r : seq.runs) std::fill(r.interpolated.begin(), r.interpolated.end(), false);
  EXPECT_EQ(count(reportHtml(none.results, none.sequences), "class=\"interp-marker\""), 0u);
}

TEST(CompareReport, LostFramesAreMarkedInTheInlierPlot) {
  const Sample s = sample();
  const std::string html = reportHtml(s.results, s.sequences);
  EXPECT_EQ(count(html, "class=\"lost-marker\""), 1u);  // off lost frame 7 of the first sequence
  EXPECT_NE(html.find("off lost"), std::string::npos);
}

TEST(CompareReport, AFailedRunRendersAndSaysSo) {
  const Sample s = sample();
  const std::string html = reportHtml(s.results, s.sequences);
  EXPECT_NE(html.find("failed (exit 2)"), std::string::npos);  // its table cells
  EXPECT_NE(html.find("<li>adaptive: failed: no finished result (see run.log)</li>"), std::string::npos);
  // the second sequence plots off only
  EXPECT_NE(html.find("id=\"seq-2-traj-off\""), std::string::npos);
  EXPECT_EQ(html.find("id=\"seq-2-traj-adaptive\""), std::string::npos);
  EXPECT_EQ(html.find("id=\"seq-2-theta-adaptive\""), std::string::npos);
}

TEST(CompareReport, NonFiniteValuesAndMissingDataAreLeftOut) {
  Sample s = sample();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.sequences[0].runs[0].theta[2] = nan;
  s.sequences[0].runs[0].inliers[5] = std::numeric_limits<double>::infinity();
  s.sequences[0].runs[1].beta = nan;
  // a sequence without ground truth and a run not run: plots that say so
  ReportSequence c;
  c.name = "no-gt";
  ReportRun missing;
  missing.config = "off";
  missing.note = "not run";
  c.runs = {missing};
  s.sequences.push_back(c);
  s.results.rows.push_back({"no-gt", false, {{"off", {RunOutcome{}}}, {"adaptive", {RunOutcome{}}}}});
  const std::string html = reportHtml(s.results, s.sequences);
  expectNoNonFiniteCoordinates(html);
  EXPECT_EQ(count(html, "<section class=\"sequence\""), 3u);
  EXPECT_EQ(count(html, "<svg"), count(html, "</svg>"));
  EXPECT_NE(html.find(">no ground truth</text>"), std::string::npos);
  EXPECT_NE(html.find("not run"), std::string::npos);
}

TEST(CompareReport, LoadReportDataNotesRunsWithoutResults) {
  TempDir t("report-load");
  const ComparePlan plan = oneRunPlan(t);
  const auto data = loadReportData(plan);
  ASSERT_EQ(data.size(), 1u);
  ASSERT_EQ(data[0].runs.size(), 1u);
  EXPECT_FALSE(data[0].runs[0].hasStats);
  EXPECT_EQ(data[0].runs[0].note, "not run");
  EXPECT_EQ(data[0].runs[0].dir, "runs/s/off");
  ASSERT_EQ(data[0].links.size(), 1u);
  EXPECT_EQ(data[0].links[0].second, "runs/s/off");
}

TEST(SvgChart, EqualAspectEmptyAndNonFinite) {
  SvgChartOptions o;
  o.id = "c";
  o.title = "t & <u>";
  const std::string empty = svgChart(o, {});
  EXPECT_NE(empty.find("class=\"no-data\""), std::string::npos);
  EXPECT_NE(empty.find("t &amp; &lt;u&gt;"), std::string::npos);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  SvgSeries s{"s", "#000", "s1", {0, 1, nan, 3}, {0, 1, 2, 3}};
  SvgMarkers m{"m", "#f00", "mk", {1, nan}, {1, 1}, false};
  const std::string svg = svgChart(o, {s}, {m}, {{0.5, "half"}, {nan, "never"}});
  EXPECT_EQ(svg.find("no-data"), std::string::npos);
  EXPECT_EQ(count(svg, "class=\"mk\""), 1u);
  EXPECT_EQ(count(svg, "class=\"hline\""), 1u);
  expectNoNonFiniteCoordinates(svg);
  // 3 finite points in the polyline
  const std::size_t p = svg.find("points=\"");
  ASSERT_NE(p, std::string::npos);
  const std::string pts = svg.substr(p + 8, svg.find('"', p + 8) - p - 8);
  EXPECT_EQ(count(pts, ","), 3u);
  // equal aspect: a 1 x 1 square is as wide as it is high on the page
  o.equalAspect = true;
  o.width = 400;
  o.height = 300;
  SvgSeries sq{"sq", "#000", "", {0, 1, 1, 0}, {0, 0, 1, 1}};
  const std::string e = svgChart(o, {sq});
  const std::size_t q = e.find("points=\"");
  std::vector<double> v;
  std::string list = e.substr(q + 8, e.find('"', q + 8) - q - 8);
  for (char& c : list)
    if (c == ',') c = ' ';
  std::istringstream is(list);
  for (double d; is >> d;) v.push_back(d);
  ASSERT_EQ(v.size(), 8u);
  EXPECT_NEAR(std::abs(v[2] - v[0]), std::abs(v[5] - v[3]), 0.02);
  // planeAxes: the axes of largest extent
  Trajectory flat = line(10, 0, 0.1);  // x and z vary, y barely
  const PlaneAxes a = planeAxes(flat);
  EXPECT_EQ(a.horizontal, 0);
  EXPECT_EQ(a.vertical, 2);
}

TEST(CompareReport, LoadReportDataLeavesOutAnUnknownTheta) {
  // stats.json's theta is -1 where it is not known (the first frames): not a value to plot (it
  // stretched the theta axis down to -1)
  TempDir t("report-theta");
  const ComparePlan plan = oneRunPlan(t);
  const CompareRun& run = plan.runs[0];
  prepareRuns(plan);  // the run's folder and command.txt, as before a run
  writeText(run.dir / "stats.json",
            R"({"frames": 3, "tracked": 3, "mode": "rgbd", "interpolation": {"beta": 0.03}, "per_frame": [)"
            R"({"timestamp": 0.0, "theta": -1, "inliers": 300, "tracked": true},)"
            R"({"timestamp": 0.1, "theta": 0.02, "inliers": 280, "tracked": true},)"
            R"({"timestamp": 0.2, "theta": 0.04, "inliers": 260, "tracked": true}]})");
  const auto data = loadReportData(plan);
  ASSERT_EQ(data.size(), 1u);
  ASSERT_EQ(data[0].runs.size(), 1u);
  const ReportRun& r = data[0].runs[0];
  ASSERT_TRUE(r.hasStats) << r.note;
  ASSERT_EQ(r.theta.size(), 3u);
  EXPECT_TRUE(std::isnan(r.theta[0]));
  EXPECT_DOUBLE_EQ(r.theta[1], 0.02);
  EXPECT_DOUBLE_EQ(r.beta, 0.03);
}
