#pragma once
// Small SVG building blocks shared by the plots of `eval` (svgPlot, report.hpp) and the HTML report
// of `compare` (run/compare_report.hpp): text escaping, the top-view plane of a trajectory, and a
// chart of polylines and markers on linear axes (an <svg> element to inline in HTML).
// Non-finite values (NaN, inf) are left out of the drawing, never written as coordinates.
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "io/trajectory.hpp"

namespace interpslam {

// & < > " ' as entities: safe in XML/HTML text and in quoted attribute values.
std::string xmlEscape(const std::string& text);

// The two axes (0 x, 1 y, 2 z) of largest ground-truth extent, in x, y, z order: the top view;
// lo, hi: the ground truth's bounding box (zero when it is empty).
struct PlaneAxes {
  int horizontal = 0, vertical = 1;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
};
PlaneAxes planeAxes(const Trajectory& groundTruth);

struct SvgSeries {  // a polyline
  std::string label, color, id;  // id: the polyline's id attribute (escaped); may be empty
  std::vector<double> x, y;
  double width = 1.5;
  bool dashed = false;
};
struct SvgMarkers {  // a set of points drawn as small symbols
  std::string label, color, cssClass;  // cssClass: the class of every symbol (e.g. "interp-marker")
  std::vector<double> x, y;
  bool cross = false;  // an x instead of a circle
};
struct SvgHLine {
  double y = 0;
  std::string label;
};
struct SvgChartOptions {
  std::string id, title, xLabel, yLabel;
  double width = 720, height = 260;  // of the whole element (plot area plus margins)
  bool equalAspect = false;          // the same metres per pixel on both axes (top views)
  bool yFromZero = false;            // the y axis includes 0
  std::string emptyText = "no data";
};

// An <svg> element (no XML declaration): frame, axis range labels, the series, markers, horizontal
// dashed lines, and a legend (series and markers with a label).
std::string svgChart(const SvgChartOptions& options, const std::vector<SvgSeries>& series,
                     const std::vector<SvgMarkers>& markers = {}, const std::vector<SvgHLine>& hlines = {});

}  // namespace interpslam
