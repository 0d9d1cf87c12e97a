#include "eval/report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "eval/svg_chart.hpp"
#include "util/atomic_file.hpp"

namespace interpslam {

namespace {

using nlohmann::json;

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

json statsJson(const ErrorStats& s) {
  return {{"rmse", s.rmse}, {"mean", s.mean}, {"median", s.median}, {"std", s.std},
          {"min", s.min},   {"max", s.max},   {"count", s.count}};
}

json ateJson(const AteResult& a) {
  json j = {{"rmse", a.stats.rmse}, {"mean", a.stats.mean}, {"median", a.stats.median}, {"std", a.stats.std},
            {"min", a.stats.min},   {"max", a.stats.max},   {"pairs", a.stats.count},   {"scale", a.scale}};
  return j;
}

void statsRow(std::ostringstream& o, const std::string& name, const ErrorStats& s, const char* unit) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "  %-18s %10.6f %10.6f %10.6f %10.6f %10.6f %10.6f  %s\n", name.c_str(), s.rmse,
                s.mean, s.median, s.std, s.min, s.max, unit);
  o << buf;
}

json optionalJson(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

json scaleDriftJson(const ScaleDriftResult& d) {
  json windows = json::array(), skipped = json::array();
  for (const auto& w : d.windows) {
    if (w.usable)
      windows.push_back({{"index", w.index},
                         {"start", w.start},
                         {"end", w.end},
                         {"pairs", w.pairs},
                         {"scale", w.scale},
                         {"rmse", w.rmse}});
    else
      skipped.push_back(
          {{"index", w.index}, {"start", w.start}, {"end", w.end}, {"pairs", w.pairs}, {"reason", w.reason}});
  }
  return {{"window_s", d.windowSeconds},
          {"windows", windows},
          {"drift", optionalJson(d.drift)},
          {"min_scale", optionalJson(d.minScale)},
          {"max_scale", optionalJson(d.maxScale)},
          {"median_scale", optionalJson(d.medianScale)},
          {"skipped", skipped},
          {"empty_windows", d.emptyWindows}};
}

void scaleDriftRows(std::ostringstream& o, const ScaleDriftResult& d) {
  char buf[320];
  o << "\nScale per " << fmt("%g", d.windowSeconds)
    << "-s window (own Sim3 each, estimate -> ground truth):\n";
  std::snprintf(buf, sizeof buf, "  %6s %16s %16s %7s %12s %12s\n", "window", "t start", "t end", "pairs",
                "scale", "ATE rmse");
  o << buf;
  for (const auto& w : d.windows) {
    if (w.usable)
      std::snprintf(buf, sizeof buf, "  %6zu %16.3f %16.3f %7zu %12.6f %12.6f\n", w.index, w.start, w.end,
                    w.pairs, w.scale, w.rmse);
    else
      std::snprintf(buf, sizeof buf, "  %6zu %16.3f %16.3f %7zu   skipped: %s\n", w.index, w.start, w.end,
                    w.pairs, w.reason.c_str());
    o << buf;
  }
  if (d.emptyWindows > 0) o << "  (" << d.emptyWindows << " windows without any pair)\n";
  if (d.drift) {
    std::snprintf(buf, sizeof buf,
                  "  scale drift (largest / smallest): %.6f over %zu windows (min %.6f, max %.6f)\n",
                  *d.drift, d.usableWindows, *d.minScale, *d.maxScale);
    o << buf;
  } else {
    o << "  scale drift: needs at least 2 windows with motion (" << d.usableWindows << " usable)\n";
  }
}

}  // namespace

std::string ateSummaryJson(const AteResult& ate, const std::optional<ScaleDriftResult>& scaleDrift) {
  json j = ateJson(ate);
  if (scaleDrift) j["scale_drift"] = scaleDriftJson(*scaleDrift);
  return j.dump();
}

std::string formatTable(const EvalReport& r) {
  std::ostringstream o;
  if (!r.groundTruthPath.empty()) o << "ground truth: " << r.groundTruthPath << " (" << r.groundTruthPoses << " poses)\n";
  if (!r.estimatePath.empty()) o << "estimate:     " << r.estimatePath << " (" << r.estimatePoses << " poses)\n";
  o << "pairs: " << r.ate.stats.count << " (max-diff " << fmt("%g", r.maxDiff) << " s), alignment: "
    << alignModeName(r.ate.mode);
  if (r.ate.mode == AlignMode::Sim3) o << ", scale " << fmt("%.6f", r.ate.scale);
  o << "\n\n";
  char head[256];
  std::snprintf(head, sizeof head, "  %-18s %10s %10s %10s %10s %10s %10s\n", "", "rmse", "mean", "median", "std",
                "min", "max");
  o << head;
  statsRow(o, "ATE trans", r.ate.stats, "m");
  statsRow(o, "ATE rot", r.ate.rotationDeg, "deg");
  if (r.rpe) {
    const std::string d = fmt("%g", r.rpe->options.delta) + " " + deltaUnitName(r.rpe->options.unit);
    statsRow(o, "RPE trans", r.rpe->translation, ("m (delta " + d + ", " + std::to_string(r.rpe->translation.count) + " pairs)").c_str());
    statsRow(o, "RPE rot", r.rpe->rotationDeg, "deg");
  }
  if (r.kitti) {
    o << "\nKITTI odometry metric (ground-truth path " << fmt("%.1f", r.kitti->pathLength) << " m):\n";
    if (r.kitti->pathTooShort) {
      o << "  " << r.kitti->message << "\n";
    } else {
      char buf[256];
      std::snprintf(buf, sizeof buf, "  %-10s %10s %14s %16s\n", "length", "segments", "trans err %", "rot deg/100m");
      o << buf;
      for (const auto& l : r.kitti->perLength) {
        std::snprintf(buf, sizeof buf, "  %-10s %10zu %14.4f %16.4f\n", (fmt("%.0f", l.length) + " m").c_str(),
                      l.segments, l.translationPercent, l.rotationDegPer100m);
        o << buf;
      }
      std::snprintf(buf, sizeof buf, "  %-10s %10zu %14.4f %16.4f\n", "all", r.kitti->segments,
                    r.kitti->translationPercent, r.kitti->rotationDegPer100m);
      o << buf;
    }
  }
  if (r.scaleDrift) scaleDriftRows(o, *r.scaleDrift);
  return o.str();
}

std::string reportJson(const EvalReport& r) {
  json j;
  j["ground_truth"] = {{"path", r.groundTruthPath}, {"poses", r.groundTruthPoses}};
  j["estimate"] = {{"path", r.estimatePath}, {"poses", r.estimatePoses}};
  j["max_diff"] = r.maxDiff;
  json ate = ateJson(r.ate);
  ate["align"] = alignModeName(r.ate.mode);
  json R = json::array();
  for (int i = 0; i < 3; ++i) R.push_back({r.ate.alignment.R(i, 0), r.ate.alignment.R(i, 1), r.ate.alignment.R(i, 2)});
  ate["alignment"] = {{"scale", r.ate.alignment.scale},
                      {"R", R},
                      {"t", {r.ate.alignment.t.x(), r.ate.alignment.t.y(), r.ate.alignment.t.z()}}};
  ate["timestamps"] = r.ate.timestamps;
  ate["errors"] = r.ate.errors;
  ate["rotation_deg"] = {{"rmse", r.ate.rotationDeg.rmse}, {"mean", r.ate.rotationDeg.mean},
                         {"median", r.ate.rotationDeg.median}, {"max", r.ate.rotationDeg.max}};
  ate["rotation_errors_deg"] = r.ate.rotationErrorsDeg;
  j["ate"] = ate;
  if (r.rpe) {
    j["rpe"] = {{"delta", r.rpe->options.delta},
                {"delta_unit", deltaUnitName(r.rpe->options.unit)},
                {"pairs", r.rpe->translation.count},
                {"translation_m", statsJson(r.rpe->translation)},
                {"rotation_rad", statsJson(r.rpe->rotationRad)},
                {"rotation_deg", statsJson(r.rpe->rotationDeg)}};
  }
  if (r.kitti) {
    json per = json::array();
    for (const auto& l : r.kitti->perLength)
      per.push_back({{"length", l.length},
                     {"segments", l.segments},
                     {"translation_percent", l.translationPercent},
                     {"rotation_deg_per_100m", l.rotationDegPer100m}});
    j["kitti"] = {{"path_too_short", r.kitti->pathTooShort},
                  {"path_length", r.kitti->pathLength},
                  {"segments", r.kitti->segments},
                  {"translation_percent", r.kitti->translationPercent},
                  {"rotation_deg_per_100m", r.kitti->rotationDegPer100m},
                  {"per_length", per}};
    if (!r.kitti->message.empty()) j["kitti"]["message"] = r.kitti->message;
  }
  if (r.scaleDrift) j["scale_drift"] = scaleDriftJson(*r.scaleDrift);
  return j.dump(2) + "\n";
}

void writeReportJson(const std::filesystem::path& path, const EvalReport& report) {
  writeFileAtomic(path, reportJson(report));
}

std::string svgPlot(const Trajectory& gt, const AteResult& ate, const std::string& title,
                    const std::optional<ScaleDriftResult>& scaleDrift) {
  // The two axes with the largest ground-truth extent (the top view).
  const PlaneAxes plane = planeAxes(gt);
  const int ax = plane.horizontal, ay = plane.vertical;
  const Eigen::Vector3d& lo = plane.lo;
  const Eigen::Vector3d& hi = plane.hi;
  const char* names = "xyz";

  // Bounds of both trajectories in the chosen plane, equal scale on both axes.
  double x0 = lo(ax), x1 = hi(ax), y0 = lo(ay), y1 = hi(ay);
  for (const auto& p : ate.alignedEstimate) {
    x0 = std::min(x0, p.T_wc.t(ax));
    x1 = std::max(x1, p.T_wc.t(ax));
    y0 = std::min(y0, p.T_wc.t(ay));
    y1 = std::max(y1, p.T_wc.t(ay));
  }
  double span = std::max({x1 - x0, y1 - y0, 1e-9});
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  span *= 1.05;

  const double W = 640, mapTop = 40, mapSize = 520, errTop = mapTop + mapSize + 50, errH = 200, left = 60;
  const double scaleTop = errTop + errH + 50, scaleH = 200;
  const double H = (scaleDrift ? scaleTop + scaleH : errTop + errH) + 50;
  auto mx = [&](double x) { return left + (x - cx) / span * mapSize + mapSize / 2; };
  auto my = [&](double y) { return mapTop + mapSize / 2 - (y - cy) / span * mapSize; };

  std::ostringstream o;
  o.precision(6);
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W
    << " " << H << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  o << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  std::string t = title.empty() ? std::string("ATE (") + alignModeName(ate.mode) + ")" : title;
  o << "<text x=\"" << W / 2 << "\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">" << xmlEscape(t)
    << " rmse " << fmt("%.4f", ate.stats.rmse) << " m, " << ate.stats.count << " pairs</text>\n";
  o << "<rect x=\"" << left << "\" y=\"" << mapTop << "\" width=\"" << mapSize << "\" height=\"" << mapSize
    << "\" fill=\"none\" stroke=\"#888\"/>\n";
  auto polyline = [&](const Trajectory& tr, const char* color, const char* id) {
    o << "<polyline id=\"" << id << "\" fill=\"none\" stroke=\"" << color << "\" stroke-width=\"1.5\" points=\"";
    for (const auto& p : tr) o << mx(p.T_wc.t(ax)) << "," << my(p.T_wc.t(ay)) << " ";
    o << "\"/>\n";
  };
  polyline(gt, "#222222", "ground_truth");
  polyline(ate.alignedEstimate, "#d62728", "estimate");
  o << "<text x=\"" << left + mapSize / 2 << "\" y=\"" << mapTop + mapSize + 18 << "\" text-anchor=\"middle\">"
    << names[ax] << " (m), span " << fmt("%.3g", span) << " m</text>\n";
  o << "<text x=\"" << left - 10 << "\" y=\"" << mapTop + mapSize / 2 << "\" text-anchor=\"end\">" << names[ay]
    << " (m)</text>\n";
  o << "<text x=\"" << left + mapSize + 5 << "\" y=\"" << mapTop + 15 << "\" fill=\"#222222\">gt</text>\n";
  o << "<text x=\"" << left + mapSize + 5 << "\" y=\"" << mapTop + 30 << "\" fill=\"#d62728\">est</text>\n";

  // Error over time.
  const double ew = mapSize;
  double tmin = ate.timestamps.empty() ? 0.0 : ate.timestamps.front();
  double tmax = ate.timestamps.empty() ? 1.0 : ate.timestamps.back();
  for (double ts : ate.timestamps) {
    tmin = std::min(tmin, ts);
    tmax = std::max(tmax, ts);
  }
  const double tspan = std::max(tmax - tmin, 1e-9);
  const double emax = std::max(ate.stats.max, 1e-12) * 1.05;
  o << "<rect x=\"" << left << "\" y=\"" << errTop << "\" width=\"" << ew << "\" height=\"" << errH
    << "\" fill=\"none\" stroke=\"#888\"/>\n";
  o << "<polyline id=\"error\" fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"1.2\" points=\"";
  for (std::size_t k = 0; k < ate.errors.size(); ++k)
    o << left + (ate.timestamps[k] - tmin) / tspan * ew << "," << errTop + errH - ate.errors[k] / emax * errH << " ";
  o << "\"/>\n";
  o << "<text x=\"" << left + ew / 2 << "\" y=\"" << errTop + errH + 18 << "\" text-anchor=\"middle\">time (s) "
    << fmt("%.3f", tmin) << " .. " << fmt("%.3f", tmax) << "</text>\n";
  o << "<text x=\"" << left - 5 << "\" y=\"" << errTop + 10 << "\" text-anchor=\"end\">" << fmt("%.3g", emax)
    << "</text>\n";
  o << "<text x=\"" << left - 5 << "\" y=\"" << errTop + errH << "\" text-anchor=\"end\">0</text>\n";
  o << "<text x=\"" << left + ew + 5 << "\" y=\"" << errTop + errH / 2 << "\">error (m)</text>\n";

  // Scale of each window over time (same time axis), dashed at the median.
  if (scaleDrift) {
    const ScaleDriftResult& d = *scaleDrift;
    double s0 = d.minScale.value_or(1.0), s1 = d.maxScale.value_or(1.0);
    // a logarithmic axis where the scales span more than a factor 4 (a collapsing monocular map),
    // else a linear one that starts at zero or above
    const bool logAxis = s0 > 0 && s1 / s0 > 4.0;
    if (logAxis) {
      s0 /= 1.1;
      s1 *= 1.1;
    } else {
      const double pad = std::max(0.05 * (s1 - s0), 0.02 * std::max(std::abs(s1), 1e-9));
      s0 = std::max(0.0, s0 - pad);
      s1 += pad;
    }
    auto axis = [&](double v) { return logAxis ? std::log(v) : v; };
    auto sx = [&](double ts) { return left + std::clamp((ts - tmin) / tspan, 0.0, 1.0) * ew; };
    auto sy = [&](double s) {
      return scaleTop + scaleH - (axis(std::max(s, 1e-12)) - axis(s0)) / (axis(s1) - axis(s0)) * scaleH;
    };
    o << "<rect x=\"" << left << "\" y=\"" << scaleTop << "\" width=\"" << ew << "\" height=\"" << scaleH
      << "\" fill=\"none\" stroke=\"#888\"/>\n";
    o << "<g id=\"scale\" fill=\"none\" stroke=\"#2ca02c\" stroke-width=\"1.5\">\n";
    for (const auto& w : d.windows)
      if (w.usable)
        o << "<polyline points=\"" << sx(w.start) << "," << sy(w.scale) << " " << sx(w.end) << ","
          << sy(w.scale) << "\"/>\n";
    o << "</g>\n";
    if (d.medianScale)
      o << "<line id=\"scale_median\" x1=\"" << left << "\" y1=\"" << sy(*d.medianScale) << "\" x2=\""
        << left + ew << "\" y2=\"" << sy(*d.medianScale) << "\" stroke=\"#555\" stroke-dasharray=\"5,4\"/>\n";
    o << "<text x=\"" << left + ew / 2 << "\" y=\"" << scaleTop + scaleH + 18
      << "\" text-anchor=\"middle\">time (s) " << fmt("%.3f", tmin) << " .. " << fmt("%.3f", tmax) << ", "
      << fmt("%g", d.windowSeconds) << "-s windows";
    if (d.drift) o << ", drift " << fmt("%.4f", *d.drift);
    o << "</text>\n";
    o << "<text x=\"" << left - 5 << "\" y=\"" << scaleTop + 10 << "\" text-anchor=\"end\">"
      << fmt("%.4g", s1) << "</text>\n";
    o << "<text x=\"" << left - 5 << "\" y=\"" << scaleTop + scaleH << "\" text-anchor=\"end\">"
      << fmt("%.4g", s0) << "</text>\n";
    o << "<text x=\"" << left + ew + 5 << "\" y=\"" << scaleTop + scaleH / 2 << "\">scale</text>\n";
    if (logAxis)
      o << "<text id=\"scale_log_axis\" x=\"" << left + ew + 5 << "\" y=\"" << scaleTop + scaleH / 2 + 15
        << "\">(log)</text>\n";
    if (d.medianScale)
      o << "<text x=\"" << left + ew - 5 << "\" y=\"" << sy(*d.medianScale) - 4 << "\" text-anchor=\"end\" fill=\"#555\">median "
        << fmt("%.4g", *d.medianScale) << "</text>\n";
  }
  o << "</svg>\n";
  return o.str();
}

void writeSvgPlot(const std::filesystem::path& path, const Trajectory& gt, const AteResult& ate,
                  const std::string& title, const std::optional<ScaleDriftResult>& scaleDrift) {
  writeFileAtomic(path, svgPlot(gt, ate, title, scaleDrift));
}

}  // namespace interpslam
