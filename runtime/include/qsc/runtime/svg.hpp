#pragma once
/// A small SVG plot writer shared by every report: line/marker series on linear axes.

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace qsc::runtime {

struct PlotSeries {
  std::string label;
  std::vector<std::pair<double, double>> points;
  std::string colour = "#1f77b4";
  bool line = true;
  bool markers = true;
};

struct PlotMarker {  // a labelled vertical (x) or horizontal (y) reference line
  std::string label;
  double value = 0;
  bool vertical = true;
  std::string colour = "#d62728";
};

struct PlotOptions {
  std::string title, x_label, y_label;
  int width = 640, height = 400;
  std::vector<PlotMarker> markers;
  std::optional<std::pair<double, double>> x_range;  // default: fit the data
};

/// A self-contained `<svg>` element (no scripts, no external references).
std::string LinePlot(const PlotOptions& options, const std::vector<PlotSeries>& series);

/// Escapes &, <, >, " for XML text and attributes.
std::string XmlEscape(const std::string& text);

}  // namespace qsc::runtime
