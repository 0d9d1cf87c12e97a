#pragma once
// Presentation of evaluation results: a readable table, JSON (summary and full report) and an SVG
// plot (top-down view of ground truth vs aligned estimate, translational error over time).
// JSON is built with nlohmann::json inside report.cpp; this header stays light (strings only).
#include <filesystem>
#include <optional>
#include <string>

#include "eval/ate.hpp"
#include "eval/kitti_metric.hpp"
#include "eval/rpe.hpp"
#include "eval/scale_drift.hpp"

namespace interpslam {

struct EvalReport {
  std::string groundTruthPath;
  std::string estimatePath;
  double maxDiff = 0.02;
  std::size_t groundTruthPoses = 0;
  std::size_t estimatePoses = 0;
  AteResult ate;
  std::optional<RpeResult> rpe;
  std::optional<KittiResult> kitti;
  std::optional<ScaleDriftResult> scaleDrift;  // `eval --scale-windows`
};

// Multi-line human-readable table (ATE, and RPE / KITTI / scale per window when present).
std::string formatTable(const EvalReport& report);
// One-line JSON object with exactly the keys rmse, mean, median, std, min, max, pairs, scale, and
// "scale_drift" added when scaleDrift is set.
std::string ateSummaryJson(const AteResult& ate, const std::optional<ScaleDriftResult>& scaleDrift = std::nullopt);
// Pretty-printed JSON of the whole report ("ate", and "rpe" / "kitti" / "scale_drift" when present).
std::string reportJson(const EvalReport& report);
void writeReportJson(const std::filesystem::path& path, const EvalReport& report);  // atomic

// SVG document: ground truth vs aligned estimate projected on the two axes of largest
// ground-truth extent, and translational error over time; with scaleDrift a third panel (id "scale"):
// the Sim3 scale of each window over time, dashed at the median.
std::string svgPlot(const Trajectory& groundTruth, const AteResult& ate, const std::string& title = "",
                    const std::optional<ScaleDriftResult>& scaleDrift = std::nullopt);
void writeSvgPlot(const std::filesystem::path& path, const Trajectory& groundTruth, const AteResult& ate,
                  const std::string& title = "",
                  const std::optional<ScaleDriftResult>& scaleDrift = std::nullopt);  // atomic

}  // namespace interpslam
