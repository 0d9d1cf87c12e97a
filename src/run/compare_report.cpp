#include "run/compare_report.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "eval/svg_chart.hpp"
#include "io/dataset.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"

namespace interpslam {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string readWhole(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}
std::string countText(double v) {
  return v == std::floor(v) ? std::to_string(static_cast<long long>(v)) : fixed(v, 1);
}

// One per-frame quantity of a run over time since t0 (the theta and inlier plots).
SvgSeries perFrameSeries(const ReportRun& r, const std::vector<double>& values, double t0, std::string id,
                         const char* color) {
  SvgSeries s{r.config, color, std::move(id), {}, {}, 1.2, false};
  for (std::size_t i = 0; i < r.timestamps.size(); ++i) {
    s.x.push_back(r.timestamps[i] - t0);
    s.y.push_back(values[i]);
  }
  return s;
}

const char* configColor(const std::string& config, std::size_t index) {
  if (config == "off") return "#1f77b4";
  if (config == "paper") return "#ff7f0e";
  if (config == "always") return "#2ca02c";
  if (config == "adaptive") return "#d62728";
  static const char* palette[] = {"#9467bd", "#8c564b", "#e377c2", "#17becf"};
  return palette[index % 4];
}

double number(const json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) return kNaN;
  return j[key].get<double>();
}

ReportRun loadRun(const std::optional<Trajectory>& gt, const CompareRun& run, const fs::path& out) {
  ReportRun r;
  r.config = run.config;
  r.dir = run.dir.lexically_relative(out).generic_string();
  if (!runFinished(run)) {
    r.note = fs::is_regular_file(run.dir / "run.log") ? "failed: no finished result (see run.log)" : "not run";
    return r;
  }
  std::string mode;
  try {
    const json j = json::parse(readWhole(run.dir / "stats.json"));
    mode = j.value("mode", std::string());
    if (j.contains("interpolation")) r.beta = number(j["interpolation"], "beta");
    if (j.contains("per_frame"))
      for (const auto& f : j["per_frame"]) {
        r.timestamps.push_back(number(f, "timestamp"));
        const double theta = number(f, "theta");  // -1: not known (the first frames)
        r.theta.push_back(theta >= 0 ? theta : kNaN);
        r.inliers.push_back(number(f, "inliers"));
        r.interpolated.push_back(f.value("interpolated", false));
        r.tracked.push_back(f.value("tracked", false));
      }
    r.hasStats = true;
  } catch (const json::exception& e) {
    r.note = std::string("stats.json: ") + e.what();
    return r;
  }
  if (!gt) {
    r.note = "no ground truth: not aligned";
    return r;
  }
  try {
    const Trajectory est = readTumTrajectory(run.dir / "trajectory.txt");
    AteResult ate = computeAte(*gt, est, mode == "mono" ? AlignMode::Sim3 : AlignMode::Se3);
    if (ate.stats.count < 3)
      r.note = "only " + std::to_string(ate.stats.count) + " poses matched to the ground truth: not aligned";
    else
      r.ate = std::move(ate);
  } catch (const Error& e) {
    r.note = std::string("not aligned: ") + e.what();
  }
  return r;
}

const CompareRow* findRow(const CompareResults& res, const std::string& name) {
  for (const auto& row : res.rows)
    if (row.sequence == name) return &row;
  return nullptr;
}

// The sequence's rows of table.md: the ATE row (bold best) and the tracking rows.
void tables(std::ostringstream& h, const CompareResults& res, const CompareRow& row) {
  std::optional<double> best;
  for (const auto& cell : row.cells)
    if (const auto a = cellAte(cell)) best = best ? std::min(*best, a->median) : a->median;
  h << "<table class=\"ate\">\n<tr><th>ATE rmse (m)</th>";
  for (const auto& cell : row.cells) h << "<th>" << xmlEscape(cell.config) << "</th>";
  h << "</tr>\n<tr><td>" << xmlEscape(row.sequence) << (row.hasGroundTruth ? "" : " (no ground truth)") << "</td>";
  for (const auto& cell : row.cells) {
    const std::string text = xmlEscape(formatAteCell(cell, row.hasGroundTruth, res.repeat));
    const auto a = cellAte(cell);
    const bool bold = a && best && fixed(a->median, 4) == fixed(*best, 4);
    h << "<td>" << (bold ? "<b>" + text + "</b>" : text) << "</td>";
  }
  h << "</tr>\n</table>\n";
  h << "<table class=\"tracking\">\n<tr><th>config</th><th>tracked</th><th>resets</th><th>synthesized</th>"
       "<th>tracking ms/frame</th><th>interpolation ms/frame</th></tr>\n";
  for (const auto& cell : row.cells) {
    const CellStats s = cellStats(cell);
    h << "<tr><td>" << xmlEscape(cell.config) << "</td>";
    if (s.finished == 0) {
      h << "<td colspan=\"5\">" << xmlEscape(formatAteCell(cell, row.hasGroundTruth, res.repeat)) << "</td></tr>\n";
      continue;
    }
    h << "<td>" << fixed(s.trackedPct.median, 1) << "%</td><td>" << countText(s.resets.median) << "</td><td>"
      << countText(s.synthesized.median) << "</td><td>" << fixed(s.trackingMs.median, 1) << "</td><td>"
      << fixed(s.interpolationMs.median, 1) << "</td></tr>\n";
  }
  h << "</table>\n";
}

std::string anchorId(std::size_t index) { return "seq-" + std::to_string(index + 1); }

void sequenceSection(std::ostringstream& h, const CompareResults& res, const ReportSequence& seq,
                     std::size_t index) {
  h << "<section class=\"sequence\" id=\"" << anchorId(index) << "\">\n<h2>" << xmlEscape(seq.name) << "</h2>\n";
  // the time axis: seconds from the sequence's first timestamp
  double t0 = kNaN;
  if (seq.groundTruth && !seq.groundTruth->empty()) t0 = seq.groundTruth->front().timestamp;
  for (const auto& r : seq.runs)
    if (!r.timestamps.empty() && std::isfinite(r.timestamps.front()))
      t0 = std::isfinite(t0) ? std::min(t0, r.timestamps.front()) : r.timestamps.front();
  if (!std::isfinite(t0)) t0 = 0;
  const char* axisNames = "xyz";

  // notes: runs without data or alignment
  std::vector<std::string> notes;
  for (const auto& r : seq.runs)
    if (!r.note.empty()) notes.push_back(r.config + ": " + r.note);
  if (!notes.empty()) {
    h << "<ul class=\"notes\">\n";
    for (const auto& n : notes) h << "<li>" << xmlEscape(n) << "</li>\n";
    h << "</ul>\n";
  }

  // (1) top view
  {
    SvgChartOptions o;
    o.id = anchorId(index) + "-top";
    o.title = "Top view (aligned to the ground truth)";
    o.height = 460;
    o.equalAspect = true;
    o.emptyText = seq.groundTruth ? "no aligned trajectory" : "no ground truth";
    std::vector<SvgSeries> series;
    std::vector<SvgMarkers> markers;
    if (seq.groundTruth) {
      const PlaneAxes a = planeAxes(*seq.groundTruth);
      o.xLabel = std::string(1, axisNames[a.horizontal]) + " (m)";
      o.yLabel = std::string(1, axisNames[a.vertical]) + " (m)";
      SvgSeries g{"ground truth", "#222222", anchorId(index) + "-gt", {}, {}, 2.0, true};
      for (const auto& p : *seq.groundTruth) {
        g.x.push_back(p.T_wc.t(a.horizontal));
        g.y.push_back(p.T_wc.t(a.vertical));
      }
      series.push_back(std::move(g));
      for (std::size_t k = 0; k < seq.runs.size(); ++k) {
        const ReportRun& r = seq.runs[k];
        if (!r.ate) continue;
        const char* color = configColor(r.config, k);
        SvgSeries s{r.config, color, anchorId(index) + "-traj-" + r.config, {}, {}, 1.5, false};
        std::map<double, Eigen::Vector3d> byTime;
        for (const auto& p : r.ate->alignedEstimate) {
          s.x.push_back(p.T_wc.t(a.horizontal));
          s.y.push_back(p.T_wc.t(a.vertical));
          byTime[p.timestamp] = p.T_wc.t;
        }
        series.push_back(std::move(s));
        // the real frames where interpolation fired: at the trajectory pose of that frame
        SvgMarkers m{r.config + " interpolated", color, "interp-marker", {}, {}, false};
        for (std::size_t i = 0; i < r.timestamps.size(); ++i) {
          if (!r.interpolated[i] || byTime.empty()) continue;
          auto it = byTime.lower_bound(r.timestamps[i] - 1e-6);
          if (it == byTime.end() || std::abs(it->first - r.timestamps[i]) > 1e-3) continue;
          m.x.push_back(it->second(a.horizontal));
          m.y.push_back(it->second(a.vertical));
        }
        if (!m.x.empty()) markers.push_back(std::move(m));
      }
    }
    h << "<figure>\n" << svgChart(o, series, markers) << "<figcaption>Ground truth (dashed) and each "
      << "configuration's trajectory, aligned as for the ATE (Sim3 monocular, SE3 RGB-D); circles: frames "
      << "where interpolation fired.</figcaption></figure>\n";
  }
  // (2) error over time
  {
    SvgChartOptions o;
    o.id = anchorId(index) + "-error";
    o.title = "Translational error over time";
    o.xLabel = "time (s)";
    o.yLabel = "error (m)";
    o.yFromZero = true;
    o.emptyText = seq.groundTruth ? "no aligned trajectory" : "no ground truth";
    std::vector<SvgSeries> series;
    for (std::size_t k = 0; k < seq.runs.size(); ++k) {
      const ReportRun& r = seq.runs[k];
      if (!r.ate) continue;
      SvgSeries s{r.config, configColor(r.config, k), anchorId(index) + "-error-" + r.config, {}, {}, 1.2, false};
      for (std::size_t i = 0; i < r.ate->errors.size(); ++i) {
        s.x.push_back(r.ate->timestamps[i] - t0);
        s.y.push_back(r.ate->errors[i]);
      }
      series.push_back(std::move(s));
    }
    h << "<figure>\n" << svgChart(o, series) << "</figure>\n";
  }
  // (3) theta per frame with beta
  {
    SvgChartOptions o;
    o.id = anchorId(index) + "-theta";
    o.title = "Rotation speed theta per frame";
    o.xLabel = "time (s)";
    o.yLabel = "theta";
    o.yFromZero = true;
    std::vector<SvgSeries> series;
    std::vector<SvgHLine> lines;
    for (std::size_t k = 0; k < seq.runs.size(); ++k) {
      const ReportRun& r = seq.runs[k];
      if (!r.hasStats) continue;
      series.push_back(perFrameSeries(r, r.theta, t0, anchorId(index) + "-theta-" + r.config, configColor(r.config, k)));
      if (std::isfinite(r.beta) &&
          std::none_of(lines.begin(), lines.end(), [&](const SvgHLine& l) { return l.y == r.beta; }))
        lines.push_back({r.beta, "beta " + fixed(r.beta, 4)});
    }
    h << "<figure>\n" << svgChart(o, series, {}, lines) << "<figcaption>Dashed: beta, the threshold above "
      << "which interpolation may fire.</figcaption></figure>\n";
  }
  // (4) inliers per frame, lost frames marked
  {
    SvgChartOptions o;
    o.id = anchorId(index) + "-inliers";
    o.title = "Inliers per frame";
    o.xLabel = "time (s)";
    o.yLabel = "inliers";
    o.yFromZero = true;
    std::vector<SvgSeries> series;
    std::vector<SvgMarkers> markers;
    for (std::size_t k = 0; k < seq.runs.size(); ++k) {
      const ReportRun& r = seq.runs[k];
      if (!r.hasStats) continue;
      const char* color = configColor(r.config, k);
      series.push_back(perFrameSeries(r, r.inliers, t0, anchorId(index) + "-inliers-" + r.config, color));
      SvgMarkers m{r.config + " lost", color, "lost-marker", {}, {}, true};
      for (std::size_t i = 0; i < r.timestamps.size(); ++i)
        if (!r.tracked[i]) {
          m.x.push_back(r.timestamps[i] - t0);
          m.y.push_back(std::isfinite(r.inliers[i]) ? r.inliers[i] : 0.0);
        }
      if (!m.x.empty()) markers.push_back(std::move(m));
    }
    h << "<figure>\n" << svgChart(o, series, markers) << "<figcaption>Crosses: frames where tracking was "
      << "lost.</figcaption></figure>\n";
  }
  // (5) the table
  if (const CompareRow* row = findRow(res, seq.name)) tables(h, res, *row);
  // (6) links
  h << "<p class=\"links\">Run folders:";
  for (const auto& [label, dir] : seq.links)
    h << " <a href=\"" << xmlEscape(urlPath(dir)) << "/\">" << xmlEscape(label) << "</a>";
  h << "</p>\n</section>\n";
}

}  // namespace

std::string urlPath(const std::string& path) {
  std::string out;
  for (unsigned char c : path) {
    if (std::isalnum(c) || c == '-' || c == '.' || c == '_' || c == '~' || c == '/') {
      out += static_cast<char>(c);
    } else {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", c);
      out += buf;
    }
  }
  return out;
}

std::vector<ReportSequence> loadReportData(const ComparePlan& plan) {
  std::vector<ReportSequence> out;
  for (std::size_t si = 0; si < plan.sequences.size(); ++si) {
    const CompareSequence& s = plan.sequences[si];
    ReportSequence seq;
    seq.name = s.name;
    if (s.groundTruth) {
      try {
        if (s.groundTruthFormat == "kitti")
          seq.groundTruth = readKittiTrajectory(*s.groundTruth, s.groundTruthTimes);
        else if (s.groundTruthFormat == "euroc")
          seq.groundTruth = readEurocGroundTruth(*s.groundTruth);
        else
          seq.groundTruth = readTumTrajectory(*s.groundTruth);
      } catch (const Error&) {
        seq.groundTruth.reset();
      }
    }
    for (const auto& config : plan.configs) {
      bool first = true;
      for (const auto& run : plan.runs) {
        if (run.sequence != si || run.config != config) continue;
        const std::string dir = run.dir.lexically_relative(plan.out).generic_string();
        seq.links.push_back({plan.repeat > 1 ? config + " r" + std::to_string(run.repeat) : config, dir});
        if (first) seq.runs.push_back(loadRun(seq.groundTruth, run, plan.out));
        first = false;
      }
    }
    out.push_back(std::move(seq));
  }
  return out;
}

std::string reportHtml(const CompareResults& res, const std::vector<ReportSequence>& sequences) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
       "<title>interpslam compare report</title>\n<style>\n"
       "body{font-family:sans-serif;margin:1.5em;max-width:980px}\n"
       "table{border-collapse:collapse;margin:0.6em 0}\n"
       "td,th{border:1px solid #bbb;padding:2px 8px;text-align:right}\n"
       "td:first-child,th:first-child{text-align:left}\n"
       "figure{margin:0.8em 0}\nfigcaption{font-size:90%;color:#444}\n"
       ".notes{color:#a00}\nsection{border-top:2px solid #ccc;margin-top:1.5em}\n"
       "</style>\n</head>\n<body>\n<h1>interpslam compare</h1>\n<p>Configurations:";
  for (const auto& c : res.configs) h << " " << xmlEscape(c);
  h << (res.repeat > 1 ? "; " + std::to_string(res.repeat) + " repeats (the plots show the first)" : "")
    << ". ATE rmse in metres against the ground truth (Sim3 alignment for monocular runs, SE3 for RGB-D); "
       "bold: the best of the row; <code>-</code>: tracking lost for good.</p>\n<ul class=\"toc\">\n";
  for (std::size_t i = 0; i < sequences.size(); ++i)
    h << "<li><a href=\"#" << anchorId(i) << "\">" << xmlEscape(sequences[i].name) << "</a></li>\n";
  h << "</ul>\n";
  for (std::size_t i = 0; i < sequences.size(); ++i) sequenceSection(h, res, sequences[i], i);
  h << "</body>\n</html>\n";
  return h.str();
}

fs::path writeReport(const ComparePlan& plan, const CompareResults& results) {
  const fs::path file = plan.out / "report.html";
  fs::create_directories(plan.out);
  writeFileAtomic(file, reportHtml(results, loadReportData(plan)));
  return file;
}

}  // namespace interpslam
