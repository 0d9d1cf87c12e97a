#include "eval/svg_chart.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace interpslam {

namespace {

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}
std::string label(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

}  // namespace

std::string xmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

PlaneAxes planeAxes(const Trajectory& gt) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const auto& p : gt) {
    lo = lo.cwiseMin(p.T_wc.t);
    hi = hi.cwiseMax(p.T_wc.t);
  }
  if (gt.empty()) lo = hi = Eigen::Vector3d::Zero();
  const Eigen::Vector3d ext = hi - lo;
  int drop = 0;
  for (int k = 1; k < 3; ++k)
    if (ext(k) < ext(drop)) drop = k;
  PlaneAxes a;
  a.horizontal = drop == 0 ? 1 : 0;
  a.vertical = drop == 2 ? 1 : 2;
  a.lo = lo;
  a.hi = hi;
  return a;
}

std::string svgChart(const SvgChartOptions& o, const std::vector<SvgSeries>& series,
                     const std::vector<SvgMarkers>& markers, const std::vector<SvgHLine>& hlines) {
  const double left = 64, right = 170, top = 28, bottom = 36;
  const double pw = std::max(o.width - left - right, 10.0), ph = std::max(o.height - top - bottom, 10.0);
  Range xr, yr;
  for (const auto& s : series)
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i)
      if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) xr.add(s.x[i]), yr.add(s.y[i]);
  for (const auto& m : markers)
    for (std::size_t i = 0; i < std::min(m.x.size(), m.y.size()); ++i)
      if (std::isfinite(m.x[i]) && std::isfinite(m.y[i])) xr.add(m.x[i]), yr.add(m.y[i]);
  const bool empty = xr.empty();
  for (const auto& h : hlines) yr.add(h.y);
  if (o.yFromZero) yr.add(0.0);
  if (empty) xr = {0, 1};
  if (yr.empty()) yr = {0, 1};
  double x0 = xr.lo, x1 = xr.hi, y0 = yr.lo, y1 = yr.hi;
  if (o.equalAspect) {
    // the same units per pixel on both axes, the data centred
    const double per = std::max({(x1 - x0) / pw, (y1 - y0) / ph, 1e-12}) * 1.05;
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    x0 = cx - per * pw / 2, x1 = cx + per * pw / 2, y0 = cy - per * ph / 2, y1 = cy + per * ph / 2;
  } else {
    if (x1 - x0 < 1e-12) x0 -= 0.5, x1 += 0.5;
    if (y1 - y0 < 1e-12) y0 -= 0.5, y1 += 0.5;
    const double pad = 0.04 * (y1 - y0);
    y1 += pad;
    if (!(o.yFromZero && y0 == 0.0)) y0 -= pad;
  }
  auto px = [&](double x) { return left + (x - x0) / (x1 - x0) * pw; };
  auto py = [&](double y) { return top + ph - (y - y0) / (y1 - y0) * ph; };

  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\"";
  if (!o.id.empty()) s << " id=\"" << xmlEscape(o.id) << "\"";
  s << " width=\"" << num(o.width) << "\" height=\"" << num(o.height) << "\" viewBox=\"0 0 " << num(o.width)
    << " " << num(o.height) << "\" font-family=\"sans-serif\" font-size=\"11\">\n";
  s << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (!o.title.empty())
    s << "<text x=\"" << num(left + pw / 2) << "\" y=\"16\" text-anchor=\"middle\" font-size=\"13\">"
      << xmlEscape(o.title) << "</text>\n";
  s << "<rect x=\"" << num(left) << "\" y=\"" << num(top) << "\" width=\"" << num(pw) << "\" height=\""
    << num(ph) << "\" fill=\"none\" stroke=\"#888\"/>\n";
  // axis ranges and names
  s << "<text x=\"" << num(left) << "\" y=\"" << num(top + ph + 14) << "\">" << label(x0) << "</text>\n";
  s << "<text x=\"" << num(left + pw) << "\" y=\"" << num(top + ph + 14) << "\" text-anchor=\"end\">"
    << label(x1) << "</text>\n";
  s << "<text x=\"" << num(left + pw / 2) << "\" y=\"" << num(top + ph + 28) << "\" text-anchor=\"middle\">"
    << xmlEscape(o.xLabel) << "</text>\n";
  s << "<text x=\"" << num(left - 4) << "\" y=\"" << num(top + 10) << "\" text-anchor=\"end\">" << label(y1)
    << "</text>\n";
  s << "<text x=\"" << num(left - 4) << "\" y=\"" << num(top + ph) << "\" text-anchor=\"end\">" << label(y0)
    << "</text>\n";
  s << "<text x=\"" << num(left - 4) << "\" y=\"" << num(top + ph / 2) << "\" text-anchor=\"end\">"
    << xmlEscape(o.yLabel) << "</text>\n";
  if (empty)
    s << "<text class=\"no-data\" x=\"" << num(left + pw / 2) << "\" y=\"" << num(top + ph / 2)
      << "\" text-anchor=\"middle\" fill=\"#a00\">" << xmlEscape(o.emptyText) << "</text>\n";

  for (const auto& h : hlines) {
    if (!std::isfinite(h.y)) continue;
    s << "<line class=\"hline\" x1=\"" << num(left) << "\" y1=\"" << num(py(h.y)) << "\" x2=\"" << num(left + pw)
      << "\" y2=\"" << num(py(h.y)) << "\" stroke=\"#555\" stroke-dasharray=\"5,4\"/>\n";
    s << "<text x=\"" << num(left + pw - 4) << "\" y=\"" << num(py(h.y) - 4)
      << "\" text-anchor=\"end\" fill=\"#555\">" << xmlEscape(h.label) << "</text>\n";
  }
  for (const auto& sr : series) {
    s << "<polyline";
    if (!sr.id.empty()) s << " id=\"" << xmlEscape(sr.id) << "\"";
    s << " fill=\"none\" stroke=\"" << xmlEscape(sr.color) << "\" stroke-width=\"" << num(sr.width) << "\"";
    if (sr.dashed) s << " stroke-dasharray=\"6,3\"";
    s << " points=\"";
    for (std::size_t i = 0; i < std::min(sr.x.size(), sr.y.size()); ++i)
      if (std::isfinite(sr.x[i]) && std::isfinite(sr.y[i])) s << num(px(sr.x[i])) << "," << num(py(sr.y[i])) << " ";
    s << "\"><title>" << xmlEscape(sr.label) << "</title></polyline>\n";
  }
  for (const auto& m : markers) {
    s << "<g fill=\"none\" stroke=\"" << xmlEscape(m.color) << "\" stroke-width=\"1.2\"><title>"
      << xmlEscape(m.label) << "</title>\n";
    for (std::size_t i = 0; i < std::min(m.x.size(), m.y.size()); ++i) {
      if (!std::isfinite(m.x[i]) || !std::isfinite(m.y[i])) continue;
      const double X = px(m.x[i]), Y = py(m.y[i]);
      if (m.cross)
        s << "<path class=\"" << xmlEscape(m.cssClass) << "\" d=\"M" << num(X - 3) << "," << num(Y - 3) << "L"
          << num(X + 3) << "," << num(Y + 3) << "M" << num(X - 3) << "," << num(Y + 3) << "L" << num(X + 3)
          << "," << num(Y - 3) << "\"/>\n";
      else
        s << "<circle class=\"" << xmlEscape(m.cssClass) << "\" cx=\"" << num(X) << "\" cy=\"" << num(Y)
          << "\" r=\"3\"/>\n";
    }
    s << "</g>\n";
  }
  // legend
  double ly = top + 10;
  for (const auto& sr : series) {
    if (sr.label.empty()) continue;
    s << "<line x1=\"" << num(left + pw + 8) << "\" y1=\"" << num(ly - 4) << "\" x2=\"" << num(left + pw + 26)
      << "\" y2=\"" << num(ly - 4) << "\" stroke=\"" << xmlEscape(sr.color) << "\" stroke-width=\"2\""
      << (sr.dashed ? " stroke-dasharray=\"6,3\"" : "") << "/>\n";
    s << "<text x=\"" << num(left + pw + 30) << "\" y=\"" << num(ly) << "\">" << xmlEscape(sr.label) << "</text>\n";
    ly += 15;
  }
  for (const auto& m : markers) {
    if (m.label.empty()) continue;
    const double X = left + pw + 17, Y = ly - 4;
    if (m.cross)
      s << "<path d=\"M" << num(X - 3) << "," << num(Y - 3) << "L" << num(X + 3) << "," << num(Y + 3) << "M"
        << num(X - 3) << "," << num(Y + 3) << "L" << num(X + 3) << "," << num(Y - 3) << "\" stroke=\""
        << xmlEscape(m.color) << "\" fill=\"none\"/>\n";
    else
      s << "<circle cx=\"" << num(X) << "\" cy=\"" << num(Y) << "\" r=\"3\" stroke=\"" << xmlEscape(m.color)
        << "\" fill=\"none\"/>\n";
    s << "<text x=\"" << num(left + pw + 30) << "\" y=\"" << num(ly) << "\">" << xmlEscape(m.label) << "</text>\n";
    ly += 15;
  }
  s << "</svg>\n";
  return s.str();
}

}  // namespace interpslam
