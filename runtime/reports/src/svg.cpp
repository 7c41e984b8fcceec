#include "qsc/runtime/reports/svg.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <tuple>

namespace qsc::runtime {

std::string XmlEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

namespace {

// About five round tick values covering [lo, hi].
std::vector<double> Ticks(double lo, double hi) {
  const double span = hi - lo;
  const double raw = span / 5;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double f : {1.0, 2.0, 5.0, 10.0})
    if (f * magnitude >= raw) {
      step = f * magnitude;
      break;
    }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) ticks.push_back(std::abs(t) < step * 1e-9 ? 0 : t);
  return ticks;
}

std::string Number(double x) {
  std::ostringstream out;
  out.precision(4);
  out << x;
  return out.str();
}

}  // namespace

std::string AxesSvg(const PlotFrame& frame, const std::string& x_label, const std::string& y_label, bool y_ticks) {
  const double left = frame.left, top = frame.top, pw = frame.width, ph = frame.height;
  std::ostringstream svg;
  for (double t : Ticks(frame.x_lo, frame.x_hi)) {
    svg << "<line x1=\"" << frame.X(t) << "\" y1=\"" << top << "\" x2=\"" << frame.X(t) << "\" y2=\"" << top + ph
        << "\" stroke=\"#eee\"/>\n<text x=\"" << frame.X(t) << "\" y=\"" << top + ph + 16 << "\" text-anchor=\"middle\">"
        << Number(t) << "</text>\n";
  }
  for (double t : y_ticks ? Ticks(frame.y_lo, frame.y_hi) : std::vector<double>()) {
    svg << "<line x1=\"" << left << "\" y1=\"" << frame.Y(t) << "\" x2=\"" << left + pw << "\" y2=\"" << frame.Y(t)
        << "\" stroke=\"#eee\"/>\n<text x=\"" << left - 6 << "\" y=\"" << frame.Y(t) + 4 << "\" text-anchor=\"end\">"
        << Number(t) << "</text>\n";
  }
  svg << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
      << "\" fill=\"none\" stroke=\"#333\"/>\n"
      << "<text x=\"" << left + pw / 2 << "\" y=\"" << top + ph + 36 << "\" text-anchor=\"middle\">"
      << XmlEscape(x_label) << "</text>\n"
      << "<text transform=\"translate(" << left - 54 << " " << top + ph / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
      << XmlEscape(y_label) << "</text>\n";
  return svg.str();
}

std::string LinePlot(const PlotOptions& options, const std::vector<PlotSeries>& series) {
  double x_lo = HUGE_VAL, x_hi = -HUGE_VAL, y_lo = HUGE_VAL, y_hi = -HUGE_VAL;
  auto extend = [](double v, double& lo, double& hi) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  };
  for (const PlotSeries& s : series)
    for (const auto& [x, y] : s.points) {
      extend(x, x_lo, x_hi);
      extend(y, y_lo, y_hi);
    }
  for (const PlotMarker& m : options.markers) m.vertical ? extend(m.value, x_lo, x_hi) : extend(m.value, y_lo, y_hi);
  if (options.x_range) std::tie(x_lo, x_hi) = *options.x_range;
  if (!(x_lo <= x_hi)) x_lo = 0, x_hi = 1;
  if (!(y_lo <= y_hi)) y_lo = 0, y_hi = 1;
  if (x_hi - x_lo < 1e-12) x_lo -= 0.5, x_hi += 0.5;
  if (y_hi - y_lo < 1e-12) y_lo -= 0.5, y_hi += 0.5;
  const double y_pad = 0.05 * (y_hi - y_lo);
  y_lo -= y_pad;
  y_hi += y_pad;

  const double left = 70, right = 20, top = 40, bottom = 55 + 18.0 * static_cast<double>(series.size() + options.markers.size());
  const double w = options.width, h = options.height;
  const double pw = w - left - right, ph = h - top - bottom;
  const PlotFrame frame{x_lo, x_hi, y_lo, y_hi, left, top, pw, ph};
  auto px = [&](double x) { return frame.X(x); };
  auto py = [&](double y) { return frame.Y(y); };

  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w << "\" height=\"" << h << "\" viewBox=\"0 0 " << w
      << " " << h << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
      << "<rect x=\"0\" y=\"0\" width=\"" << w << "\" height=\"" << h << "\" fill=\"white\"/>\n"
      << "<text x=\"" << w / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">" << XmlEscape(options.title)
      << "</text>\n";
  svg << AxesSvg(frame, options.x_label, options.y_label);
  double legend_y = top + ph + 56;
  for (const PlotMarker& m : options.markers) {
    if (m.vertical) {
      svg << "<line x1=\"" << px(m.value) << "\" y1=\"" << top << "\" x2=\"" << px(m.value) << "\" y2=\"" << top + ph;
    } else {
      svg << "<line x1=\"" << left << "\" y1=\"" << py(m.value) << "\" x2=\"" << left + pw << "\" y2=\"" << py(m.value);
    }
    svg << "\" stroke=\"" << m.colour << "\" stroke-dasharray=\"6 4\"/>\n<line x1=\"" << left << "\" y1=\"" << legend_y - 4
        << "\" x2=\"" << left + 24 << "\" y2=\"" << legend_y - 4 << "\" stroke=\"" << m.colour
        << "\" stroke-dasharray=\"6 4\"/>\n<text x=\"" << left + 30 << "\" y=\"" << legend_y << "\">"
        << XmlEscape(m.label) << "</text>\n";
    legend_y += 18;
  }
  for (const PlotSeries& s : series) {
    if (s.line && s.points.size() > 1) {
      svg << "<polyline fill=\"none\" stroke=\"" << s.colour << "\" stroke-width=\"2\" points=\"";
      for (const auto& [x, y] : s.points) svg << px(x) << "," << py(y) << " ";
      svg << "\"/>\n";
    }
    if (s.markers)
      for (const auto& [x, y] : s.points)
        svg << "<circle cx=\"" << px(x) << "\" cy=\"" << py(y) << "\" r=\"3\" fill=\"" << s.colour << "\"/>\n";
    svg << "<line x1=\"" << left << "\" y1=\"" << legend_y - 4 << "\" x2=\"" << left + 24 << "\" y2=\"" << legend_y - 4
        << "\" stroke=\"" << s.colour << "\" stroke-width=\"2\"/>\n<text x=\"" << left + 30 << "\" y=\"" << legend_y
        << "\">" << XmlEscape(s.label) << "</text>\n";
    legend_y += 18;
  }
  svg << "</svg>\n";
  return svg.str();
}

}  // namespace qsc::runtime
