#pragma once
// OUT/report.html of `interpslam compare`: one self-contained page (inline SVG, no script, no
// external file; links to the run folders only) with a section per sequence: the top view of the
// ground truth and every configuration's trajectory (aligned as the table's ATE: Sim3 for monocular
// runs, SE3 for RGB-D) with the frames where interpolation fired marked, the translational error
// over time, the rotation speed theta per frame with beta, the inliers per frame with the frames
// where tracking was lost marked, the sequence's rows of table.md, and links to the run folders.
// The plots show the first repeat of each configuration; the links name every repeat.
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "eval/ate.hpp"
#include "io/trajectory.hpp"
#include "run/compare.hpp"

namespace interpslam {

// What the plots need of one run (read from its stats.json and trajectory.txt).
struct ReportRun {
  std::string config;
  std::string dir;   // the run's folder relative to OUT ("runs/seq/off")
  bool hasStats = false;  // false: failed or not run; `note` says why
  double beta = std::numeric_limits<double>::quiet_NaN();  // stats.json interpolation.beta
  std::vector<double> timestamps, theta, inliers;          // per_frame, one entry a real frame
  std::vector<bool> interpolated, tracked;
  std::optional<AteResult> ate;  // aligned to the ground truth (none: `note` says why)
  std::string note;
};

struct ReportSequence {
  std::string name;
  std::optional<Trajectory> groundTruth;
  std::vector<ReportRun> runs;  // one a configuration, in the plan's order (the first repeat)
  std::vector<std::pair<std::string, std::string>> links;  // (label, folder relative to OUT), every run
};

// Reads every sequence's first-repeat runs (stats.json per_frame, trajectory.txt aligned as in
// evaluateRun). A missing or unreadable file is a note, never an error.
std::vector<ReportSequence> loadReportData(const ComparePlan& plan);

// The whole HTML document. `results` gives the tables (its rows matched to `sequences` by name).
std::string reportHtml(const CompareResults& results, const std::vector<ReportSequence>& sequences);

// A relative path for an href: every byte but [A-Za-z0-9-._~/] percent-encoded.
std::string urlPath(const std::string& path);

// loadReportData + reportHtml into OUT/report.html (atomic); returns its path.
std::filesystem::path writeReport(const ComparePlan& plan, const CompareResults& results);

}  // namespace interpslam
