// interpslam eval GT EST: ATE (and RPE / KITTI metric) of an estimated trajectory against ground truth.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "commands.hpp"
#include "eval/ate.hpp"
#include "eval/association.hpp"
#include "eval/kitti_metric.hpp"
#include "eval/report.hpp"
#include "eval/rpe.hpp"
#include "eval/scale_drift.hpp"
#include "io/trajectory.hpp"
#include "util/error.hpp"
#include "util/parse.hpp"

namespace interpslam::cli {

namespace {

struct EvalOptions {
  std::string gt, est;
  std::string align = "se3";
  double maxDiff = 0.02;
  std::string format, gtFormat, estFormat;
  std::string times, gtTimes, estTimes;
  bool json = false;
  bool rpe = false;
  double delta = 1.0;
  std::string deltaUnit = "frames";
  bool kitti = false;
  std::string plot, report;
  std::string scaleWindows;  // seconds; parsed in runEval so that a bad value is one Error line
  bool scaleWindowsGiven = false;
};

// A positive finite number of seconds, the whole string.
double scaleWindowsOption(const std::string& value) {
  const auto bad = [&] {
    return Error("--scale-windows: must be a positive number of seconds, got '" + value + "'");
  };
  const std::optional<double> v = parseFinite(value);
  if (!v || !(*v > 0.0)) throw bad();
  return *v;
}

std::optional<TrajectoryFormat> formatOption(const std::string& option, const std::string& value) {
  if (value.empty()) return std::nullopt;
  if (value == "tum") return TrajectoryFormat::Tum;
  if (value == "kitti") return TrajectoryFormat::Kitti;
  throw Error(option + ": unknown trajectory format '" + value + "' (expected tum or kitti)");
}

std::optional<std::filesystem::path> pathOption(const std::string& a, const std::string& b) {
  if (!a.empty()) return std::filesystem::path(a);
  if (!b.empty()) return std::filesystem::path(b);
  return std::nullopt;
}

int runEval(const EvalOptions& o) {
  // Validate every option before reading any file.
  AlignMode align;
  try {
    align = parseAlignMode(o.align);
  } catch (const Error& e) {
    throw Error(std::string("--align: ") + e.what());
  }
  if (!(o.maxDiff > 0.0) || !std::isfinite(o.maxDiff))
    throw Error("--max-diff: must be a positive number of seconds, got " + std::to_string(o.maxDiff));
  if (!(o.delta > 0.0) || !std::isfinite(o.delta))
    throw Error("--delta: must be a positive number, got " + std::to_string(o.delta));
  DeltaUnit unit;
  try {
    unit = parseDeltaUnit(o.deltaUnit);
  } catch (const Error& e) {
    throw Error(std::string("--delta-unit: ") + e.what());
  }
  if (unit == DeltaUnit::Frames && o.delta != static_cast<double>(static_cast<long long>(o.delta)))
    throw Error("--delta: a delta in frames must be a whole number, got " + std::to_string(o.delta));
  auto common = formatOption("--format", o.format);
  auto gtFormat = formatOption("--gt-format", o.gtFormat);
  auto estFormat = formatOption("--est-format", o.estFormat);
  if (!gtFormat) gtFormat = common;
  if (!estFormat) estFormat = common;
  std::optional<double> scaleWindows;
  if (o.scaleWindowsGiven) scaleWindows = scaleWindowsOption(o.scaleWindows);

  Trajectory gt = readTrajectory(o.gt, gtFormat, pathOption(o.gtTimes, o.times));
  Trajectory est = readTrajectory(o.est, estFormat, pathOption(o.estTimes, o.times));

  auto matches = associate(gt, est, o.maxDiff);
  if (matches.empty()) {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "no timestamps of %s match %s within --max-diff %g s (ground truth %.6f..%.6f, estimate "
                  "%.6f..%.6f)",
                  o.est.c_str(), o.gt.c_str(), o.maxDiff, gt.front().timestamp, gt.back().timestamp,
                  est.front().timestamp, est.back().timestamp);
    throw Error(buf);
  }

  EvalReport report;
  report.groundTruthPath = o.gt;
  report.estimatePath = o.est;
  report.maxDiff = o.maxDiff;
  report.groundTruthPoses = gt.size();
  report.estimatePoses = est.size();
  report.ate = computeAte(gt, est, matches, align);
  // Relative metrics use the aligned estimate: the same as the raw one for se3 / none, with the
  // scale corrected for sim3.
  if (o.rpe) report.rpe = computeRpe(gt, report.ate.alignedEstimate, matches, RpeOptions{o.delta, unit});
  if (o.kitti) report.kitti = computeKittiMetric(gt, report.ate.alignedEstimate, matches);
  // Each window gets its own Sim3 on the raw estimate, whatever --align: the scales do not depend on it.
  if (scaleWindows) report.scaleDrift = computeScaleDrift(gt, est, matches, *scaleWindows);

  if (!o.plot.empty())
    writeSvgPlot(o.plot, gt, report.ate, std::filesystem::path(o.est).filename().string(), report.scaleDrift);
  if (!o.report.empty()) writeReportJson(o.report, report);

  if (o.json)
    std::cout << ateSummaryJson(report.ate, report.scaleDrift) << "\n";
  else
    std::cout << formatTable(report);
  std::cout.flush();
  return 0;
}

}  // namespace

void addEvalCommand(CLI::App& root, Commands& cmds) {
  auto o = std::make_shared<EvalOptions>();
  auto* app = root.add_subcommand("eval", "Evaluate an estimated trajectory against ground truth (ATE, RPE, KITTI)");
  app->add_option("gt", o->gt, "Ground-truth trajectory (TUM or KITTI format)")->required();
  app->add_option("est", o->est, "Estimated trajectory (TUM or KITTI format)")->required();
  app->add_option("--align", o->align, "Alignment of the estimate to the ground truth: se3, sim3 or none")
      ->capture_default_str();
  app->add_option("--max-diff", o->maxDiff, "Maximum timestamp difference for association (s)")
      ->capture_default_str();
  app->add_option("--format", o->format, "Format of both files: tum or kitti (default: detected)");
  app->add_option("--gt-format", o->gtFormat, "Format of the ground truth: tum or kitti (default: --format or detected)");
  app->add_option("--est-format", o->estFormat, "Format of the estimate: tum or kitti (default: --format or detected)");
  app->add_option("--times", o->times, "Timestamps (KITTI times.txt) for KITTI-format files (default: line index)");
  app->add_option("--gt-times", o->gtTimes, "Timestamps for a KITTI-format ground truth (overrides --times)");
  app->add_option("--est-times", o->estTimes, "Timestamps for a KITTI-format estimate (overrides --times)");
  app->add_flag("--json", o->json,
                "Print only one JSON object {rmse, mean, median, std, min, max, pairs, scale} of the ATE "
                "(and scale_drift with --scale-windows)");
  app->add_flag("--rpe", o->rpe, "Also compute the relative pose error");
  app->add_option("--delta", o->delta, "RPE delta (frames or seconds, see --delta-unit)")->capture_default_str();
  app->add_option("--delta-unit", o->deltaUnit, "RPE delta unit: frames or seconds")->capture_default_str();
  app->add_flag("--kitti", o->kitti, "Also compute the KITTI odometry metric (100..800 m segments)");
  app->add_option("--plot", o->plot, "Write an SVG plot (trajectories and error over time)");
  app->add_option("--report", o->report, "Write a full JSON report (ATE, RPE, KITTI when asked)");
  auto* scaleOpt =
      app->add_option("--scale-windows", o->scaleWindows,
                      "Scale drift: a Sim3 per window of SECONDS, drift = largest / smallest scale");
  scaleOpt->type_name("SECONDS");
  cmds.push_back({app, [o, scaleOpt] {
                    o->scaleWindowsGiven = scaleOpt->count() > 0;
                    return runEval(*o);
                  }});
}

}  // namespace interpslam::cli
