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

/// A linear map from a data rectangle onto a pixel rectangle (y upwards).
struct PlotFrame {
  double x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;    // data
  double left = 0, top = 0, width = 1, height = 1;  // pixels
  double X(double x) const { return left + (x - x_lo) / (x_hi - x_lo) * width; }
  double Y(double y) const { return top + (y_hi - y) / (y_hi - y_lo) * height; }
};

/// SVG elements of a frame's axes: grid lines with tick values (about five per axis; none on y
/// without `y_ticks`, for a strip), the border, and the axis labels (below, and rotated 54 px left
/// of the frame).
std::string AxesSvg(const PlotFrame& frame, const std::string& x_label, const std::string& y_label,
                    bool y_ticks = true);

/// A self-contained `<svg>` element (no scripts, no external references).
std::string LinePlot(const PlotOptions& options, const std::vector<PlotSeries>& series);

/// Escapes &, <, >, " for XML text and attributes.
std::string XmlEscape(const std::string& text);

}  // namespace qsc::runtime
