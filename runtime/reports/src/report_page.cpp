#include "qsc/runtime/reports/report_page.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "qsc/runtime/quantizer/quantizer.hpp"
#include "qsc/runtime/reports/svg.hpp"

namespace qsc::runtime {

std::string HtmlPage(const std::string& title, const std::string& body) {
  return "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n"
         "<title>" + XmlEscape(title) + "</title>\n<style>\n"
         "body { font-family: sans-serif; margin: 2em; color: #222; max-width: 1200px; }\n"
         "table { border-collapse: collapse; margin: 0.5em 0 1.5em 0; }\n"
         "td, th { border: 1px solid #ccc; padding: 0.25em 0.7em; text-align: left; }\n"
         ".ok { color: #1a7f37; font-weight: bold; } .bad { color: #c62828; font-weight: bold; }\n"
         "figure { display: inline-block; margin: 0 1em 1em 0; vertical-align: top; }\n"
         "figcaption { max-width: 640px; font-size: 0.9em; }\n"
         "</style>\n</head>\n<body>\n<h1>" + XmlEscape(title) + "</h1>\n" + body + "</body>\n</html>\n";
}

std::string Significant(double x, int digits) {
  std::ostringstream s;
  s.precision(digits);
  s << x;
  return s.str();
}

std::string HtmlTable(const std::vector<std::pair<std::string, std::string>>& rows) {
  std::string html = "<table>\n";
  for (const auto& [key, value] : rows) html += "<tr><th>" + XmlEscape(key) + "</th><td>" + XmlEscape(value) + "</td></tr>\n";
  return html + "</table>\n";
}

std::string HtmlGrid(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  std::string html = "<table>\n<tr>";
  for (const std::string& cell : header) html += "<th>" + XmlEscape(cell) + "</th>";
  html += "</tr>\n";
  for (const auto& row : rows) {
    html += "<tr>";
    for (const std::string& cell : row) html += "<td>" + XmlEscape(cell) + "</td>";
    html += "</tr>\n";
  }
  return html + "</table>\n";
}

namespace {

std::string StepsColour(std::uint32_t steps, std::uint32_t max_steps) {
  const double t = max_steps == 0 ? 0.0 : static_cast<double>(steps) / max_steps;
  const int g = static_cast<int>(220 - 160 * t), b = static_cast<int>(120 - 100 * t);
  std::ostringstream c;
  c << "rgb(250," << g << "," << std::max(b, 0) << ")";
  return c.str();
}

// A vertical bar of the steps' colours, top to bottom: unbounded, max_steps .. 1, 0 (in H),
// outside the basin; one swatch per value up to 12 values, else 12 evenly spaced ones, each labelled.
template <class ColourOf>
std::string StepsColourBar(double x, double y, std::uint32_t max_steps, const ColourOf& colour_of) {
  constexpr double kSwatch = 12;
  std::ostringstream bar;
  bar << "<text x=\"" << x << "\" y=\"" << y - 8 << "\">worst-case steps</text>\n";
  auto swatch = [&](const std::string& fill, const std::string& label) {
    bar << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"16\" height=\"" << kSwatch << "\" fill=\"" << fill
        << "\" stroke=\"#666666\" stroke-width=\"0.5\"/>\n<text x=\"" << x + 22 << "\" y=\"" << y + kSwatch - 2
        << "\" font-size=\"11\">" << label << "</text>\n";
    y += kSwatch;
  };
  swatch(colour_of(std::nullopt), "unbounded");
  y += 4;
  const std::uint32_t shown = std::min<std::uint32_t>(max_steps, 12);
  for (std::uint32_t k = shown; k >= 1; --k) {
    const std::uint32_t steps = shown == max_steps ? k : (max_steps * k + shown - 1) / shown;  // ceil, top = max
    swatch(colour_of(steps), std::to_string(steps));
  }
  swatch(colour_of(0u), "0 (in H)");
  y += 4;
  swatch("#eeeeee", "outside the basin");
  return bar.str();
}

}  // namespace

std::string CellMapSvg(const LinearSystem& system, const ControllerTable& table, const CellMapOptions& options,
                       const std::vector<Trajectory>& trajectories) {
  const std::size_t n = system.n();
  const std::size_t xa = options.x_axis, ya = n > 1 ? options.y_axis : options.x_axis;
  const Quantizer quantizer = Quantizer::FromTable(table);
  std::vector<std::int64_t> slice = options.slice;
  if (slice.empty()) slice = quantizer.Cell(std::vector<double>(n, 0.0));
  // The plane shows the K box; one row when n = 1.
  const double x0 = system.K.lower[xa], x1 = system.K.upper[xa];
  const double y0 = n > 1 ? system.K.lower[ya] : -table.step[xa] / 2, y1 = n > 1 ? system.K.upper[ya] : table.step[xa] / 2;
  // Room on the left and below for the axes' values and labels, on the right for the colour bar.
  // One row (n = 1) is drawn a quarter of the plot high rather than one cell high.
  const double size = options.size, margin = 50, left = 80, below = 40, bar = 150;
  const double scale = (size - 2 * margin) / std::max(x1 - x0, n > 1 ? y1 - y0 : 0.0);
  const double y_scale = n > 1 ? scale : (size - 2 * margin) / 4 / (y1 - y0);
  const double plot_height = std::max((y1 - y0) * y_scale, 220.0 - margin);  // the colour bar fits beside it
  const double width = std::max((x1 - x0) * scale + left + margin + bar, 620.0),
               height = plot_height + 2 * margin + below + 50;
  const PlotFrame frame{x0, x1, y0, y1, left, margin + plot_height - (y1 - y0) * y_scale, (x1 - x0) * scale,
                        (y1 - y0) * y_scale};
  auto px = [&](double x) { return frame.X(x); };
  auto py = [&](double y) { return frame.Y(y); };

  std::uint32_t max_steps = 0;
  for (std::size_t e = 0; e < table.size(); ++e) max_steps = std::max(max_steps, table.steps(e).value_or(0));
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height << "\" viewBox=\"0 0 "
      << width << " " << height << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"" << width
      << "\" height=\"" << height << "\" fill=\"white\"/>\n<text x=\"" << width / 2
      << "\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">" << XmlEscape(options.title) << "</text>\n"
      << "<rect x=\"" << px(x0) << "\" y=\"" << py(y1) << "\" width=\"" << (x1 - x0) * scale << "\" height=\""
      << (y1 - y0) * y_scale << "\" fill=\"#eeeeee\"/>\n";
  std::vector<std::size_t> plane;
  for (std::size_t entry = 0; entry < table.size(); ++entry) {
    bool on_plane = true;
    for (std::size_t i = 0; i < n; ++i)
      if (i != xa && i != ya && table.cell(entry)[i] != slice[i]) on_plane = false;
    if (on_plane) plane.push_back(entry);
  }
  auto colour_of = [&](const std::optional<std::uint32_t>& steps) {
    return !steps ? std::string("#b39ddb") : *steps == 0 ? std::string("#7fc97f") : StepsColour(*steps, max_steps);
  };
  const double hx = table.step[xa] / 2, hy = n > 1 ? table.step[ya] / 2 : table.step[xa] / 2;
  // Up to 200 x 200 cells one by one (with a tooltip); beyond, blocks of b x b cells showing their
  // worst cell, so that the page stays small.
  const double cells_x = (x1 - x0) / table.step[xa], cells_y = n > 1 ? (y1 - y0) / table.step[ya] : 1;
  const long block = std::max(1L, static_cast<long>(std::ceil(std::max(cells_x, cells_y) / 200)));
  if (block == 1) {
    for (std::size_t entry : plane) {
      const auto cell = table.cell(entry);
      const auto steps = table.steps(entry);
      const double cx = table.offset[xa] + cell[xa] * table.step[xa];
      const double cy = n > 1 ? table.offset[ya] + cell[ya] * table.step[ya] : 0.0;
      svg << "<rect x=\"" << px(cx - hx) << "\" y=\"" << py(cy + hy) << "\" width=\"" << 2 * hx * scale << "\" height=\""
          << 2 * hy * y_scale << "\" fill=\"" << colour_of(steps) << "\" stroke=\"white\" stroke-width=\"0.3\"><title>cell ["
          << cell[0];
      for (std::size_t i = 1; i < n; ++i) svg << ", " << cell[i];
      svg << "]: input " << table.input(entry) << ", steps " << (steps ? std::to_string(*steps) : "unbounded")
          << "</title></rect>\n";
    }
  } else {
    // The worst steps per block in a dense grid of blocks (kEmpty: no cell, kUnbounded: some cell
    // without a bound), emitted block column by block column.
    constexpr std::int64_t kEmpty = -2, kUnbounded = -1;
    auto floor_div = [](std::int64_t a, long b) { return static_cast<long>(a >= 0 ? a / b : -((-a + b - 1) / b)); };
    long bx0 = 0, bx1 = -1, by0 = 0, by1 = 0;
    for (std::size_t entry : plane) {
      const auto cell = table.cell(entry);
      const long bx = floor_div(cell[xa], block), by = n > 1 ? floor_div(cell[ya], block) : 0;
      if (bx1 < bx0) bx0 = bx1 = bx, by0 = by1 = by;
      bx0 = std::min(bx0, bx), bx1 = std::max(bx1, bx), by0 = std::min(by0, by), by1 = std::max(by1, by);
    }
    const std::size_t columns = bx1 < bx0 ? 0 : static_cast<std::size_t>(bx1 - bx0 + 1), rows = static_cast<std::size_t>(by1 - by0 + 1);
    std::vector<std::int64_t> worst(columns * rows, kEmpty);
    for (std::size_t entry : plane) {
      const auto cell = table.cell(entry);
      const auto steps = table.steps(entry);
      std::int64_t& w = worst[static_cast<std::size_t>(floor_div(cell[xa], block) - bx0) * rows +
                              static_cast<std::size_t>((n > 1 ? floor_div(cell[ya], block) : 0) - by0)];
      if (w == kEmpty) w = steps ? static_cast<std::int64_t>(*steps) : kUnbounded;
      else if (w != kUnbounded) w = steps ? std::max<std::int64_t>(w, *steps) : kUnbounded;
    }
    for (std::size_t column = 0; column < columns; ++column)
      for (std::size_t row = 0; row < rows; ++row) {
        const std::int64_t w = worst[column * rows + row];
        if (w == kEmpty) continue;
        const long kx = bx0 + static_cast<long>(column), ky = by0 + static_cast<long>(row);
        const double cx = table.offset[xa] + (kx * block - 0.5) * table.step[xa];
        const double cy = n > 1 ? table.offset[ya] + (ky * block - 0.5) * table.step[ya] : -hy;
        const double wy = n > 1 ? block * table.step[ya] : 2 * hy;
        std::optional<std::uint32_t> steps;
        if (w != kUnbounded) steps = static_cast<std::uint32_t>(w);
        svg << "<rect x=\"" << px(cx) << "\" y=\"" << py(cy + wy) << "\" width=\"" << block * table.step[xa] * scale
            << "\" height=\"" << wy * y_scale << "\" fill=\"" << colour_of(steps) << "\"/>\n";
      }
  }
  auto outline = [&](const BoxD& box, const char* colour, const char* label) {
    const double by0 = n > 1 ? box.lower[ya] : y0, by1 = n > 1 ? box.upper[ya] : y1;
    svg << "<rect x=\"" << px(box.lower[xa]) << "\" y=\"" << py(by1) << "\" width=\"" << (box.upper[xa] - box.lower[xa]) * scale
        << "\" height=\"" << (by1 - by0) * y_scale << "\" fill=\"none\" stroke=\"" << colour
        << "\" stroke-width=\"2\"/>\n<text x=\"" << px(box.upper[xa]) - 4 << "\" y=\"" << py(by1) + 14
        << "\" text-anchor=\"end\" fill=\"" << colour << "\">" << label << "</text>\n";
  };
  // Appended, not "x" + ...: GCC 12 warns falsely (-Wrestrict) about the latter here.
  std::string x_label = "x", y_label;
  x_label.append(std::to_string(xa + 1));
  if (n > 1) y_label.append("x").append(std::to_string(ya + 1));
  svg << AxesSvg(frame, x_label, y_label, n > 1);
  outline(system.K, "#333333", "K");
  outline(system.J, "#1f77b4", "J");
  outline(system.H, "#2e7d32", "H");
  for (const Trajectory& t : trajectories) {
    if (t.states.empty()) continue;
    svg << "<polyline fill=\"none\" stroke=\"#000000\" stroke-opacity=\"0.7\" stroke-width=\"1.2\" points=\"";
    for (const auto& x : t.states) svg << px(x[xa]) << "," << py(n > 1 ? x[ya] : 0.0) << " ";
    svg << "\"/>\n<circle cx=\"" << px(t.states.front()[xa]) << "\" cy=\"" << py(n > 1 ? t.states.front()[ya] : 0.0)
        << "\" r=\"3\" fill=\"#000000\"/>\n";
  }
  svg << StepsColourBar(px(x1) + 40, margin, max_steps, colour_of);
  const double legend = py(y0) + below + 22;
  // For n >= 3 the plane is a slice: the cells of the other axes it shows, and their states.
  std::string fixed;
  for (std::size_t i = 0; i < n; ++i) {
    if (i == xa || i == ya) continue;
    std::ostringstream one;
    one << (fixed.empty() ? "; slice " : ", ") << "x" << i + 1 << " in cell " << slice[i] << " = ["
        << table.offset[i] + (static_cast<double>(slice[i]) - 0.5) * table.step[i] << ", "
        << table.offset[i] + (static_cast<double>(slice[i]) + 0.5) * table.step[i] << ")";
    fixed += one.str();
  }
  const bool runs = std::any_of(trajectories.begin(), trajectories.end(), [](const Trajectory& t) { return !t.states.empty(); });
  svg << "<text x=\"" << left << "\" y=\"" << legend << "\">x" << xa + 1 << " horizontal"
      << (n > 1 ? ", x" + std::to_string(ya + 1) + " vertical" : std::string()) << XmlEscape(fixed)
      << (runs ? "; black: closed-loop runs from their initial states (dots)" : "") << ".</text>\n<text x=\"" << left
      << "\" y=\"" << legend + 16 << "\">Colour: each cell's worst-case steps into H (bar on the right)"
      << "; grey: outside the basin.</text>\n</svg>\n";
  return svg.str();
}

}  // namespace qsc::runtime
