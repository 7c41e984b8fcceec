#include "qsc/synth/outputs/report.hpp"

#include <algorithm>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "qsc/runtime/reports/report_page.hpp"
#include "qsc/runtime/reports/svg.hpp"
#include "qsc/runtime/simulation/closed_loop.hpp"
#include "qsc/synth/memory/knowledge.hpp"
#include "qsc/synth/memory/memory_controller.hpp"
#include "qsc/synth/pipeline/memory_summary.hpp"

namespace qsc::synth {

std::string Status(const SynthesisResult& result) { return result.realizable ? "realizable" : "unrealizable"; }

namespace {

std::string CellText(const CellIndex& cell) {
  std::string text = "[";
  for (std::size_t i = 0; i < cell.size(); ++i) text += (i ? ", " : "") + std::to_string(cell[i]);
  return text + "]";
}

// A number as a person reads it: at most `digits` significant digits.
std::string Decimal(const Rational& x, int digits = 6) {
  std::ostringstream text;
  text.precision(digits);
  text << ToDouble(x);
  return text.str();
}

// "0.5", or "≈ 2.4e-06" where four digits do not give the number exactly.
std::string Approximately(const Rational& x) {
  const std::string text = Decimal(x, 4);
  const std::optional<Rational> decimal = ParseRational(text);
  return decimal && *decimal == x ? text : "≈ " + text;
}

// The states of a cell of the emitted table's grid: [lower, upper) per axis, in decimals.
std::string CellBoxText(const runtime::TableHeader& header, const CellIndex& cell) {
  std::string text;
  for (std::size_t i = 0; i < cell.size(); ++i) {
    const Rational step = *ParseRational(header.step_exact[i]), offset = *ParseRational(header.offset_exact[i]);
    const Rational centre = offset + Rational(Integer(static_cast<long>(cell[i]))) * step;
    text += std::string(i ? " x " : "") + "[" + Decimal(centre - step / 2) + ", " + Decimal(centre + step / 2) + ")";
  }
  return text;
}

// What a user can change when J is not covered: an empty invariant set needs a larger H or a finer
// grid; a memoryless basin that misses J may grow with output words.
std::string UnrealizableHint(const SynthesisResult& result, const runtime::TableHeader& header) {
  if (result.method != Method::kMaximal) return {};
  const bool no_invariant = result.memory > 1 ? result.memory_summary.invariant_nodes == 0 : result.invariant_cells == 0;
  if (header.objective != "reach" && no_invariant)
    return result.memory == 1 ? "; no controlled-invariant set in H: enlarge H, refine the grid or try output words (--memory 2)"
                              : "; no controlled-invariant set in H: enlarge H or refine the grid";
  if (result.memory == 1) return "; output words may enlarge the basin: try --memory 2";
  return {};
}

}  // namespace

std::string Verdict(const SynthesisResult& result) {
  const SetCounts& sets = result.sets;
  const std::string controller = result.method == Method::kRounding ? "the rounding controller"
                                   : result.memory > 1 ? "the controller of memory " + std::to_string(result.memory)
                                                       : "the controller";
  const std::string basin = result.memory > 1
                                ? std::to_string(result.memory_summary.basin_nodes) + " nodes (start nodes of " +
                                      std::to_string(result.memory_summary.basin_start_cells) + " of " +
                                      std::to_string(sets.k_cells) + " K cells)"
                                : std::to_string(result.table.size()) + " of " + std::to_string(sets.k_cells) + " K cells";
  std::string text;
  if (result.table_covers_j) {
    text = Status(result) + ": " + controller + " on its basin of " + basin + " covers all " +
           std::to_string(sets.j_cells) + " J cells";
  } else {
    const std::string cells = std::to_string(sets.j_cells_outside_table) + " of " + std::to_string(sets.j_cells) + " J cells";
    const runtime::TableHeader& header = result.memory > 1 ? static_cast<const runtime::TableHeader&>(result.memory_table)
                                                           : static_cast<const runtime::TableHeader&>(result.table);
    const std::string first = sets.first_j_cell_outside_table
                                  ? " (first " + CellText(*sets.first_j_cell_outside_table) + ": states " +
                                        CellBoxText(header, *sets.first_j_cell_outside_table) + ")"
                                  : std::string();
    text = result.realizable ? "realizable (every J cell is in the maximal basin), but " + controller + " leaves " + cells +
                                   " without an entry" + first
                             : "unrealizable: " + cells + " have no entry" + first;
    if (sets.j_cells_outside_k > 0)
      text += ", " + std::to_string(sets.j_cells_outside_k) + " of them outside K's cells";
    if (!result.realizable) text += UnrealizableHint(result, header);
    text += "; " + controller + " on its basin of " +
            (result.memory > 1 ? basin : std::to_string(result.table.size()) + " cells");
  }
  const Certificate& c = result.certificate;
  const std::string is = result.table_covers_j ? "; it is" : " is";
  if (!result.certificate_checked)
    return text + is +
           " not certified (certificate not run)";
  if (c.undecided) return text + is + " not certified: the certificate " + c.failure;
  if (!c.ok) return text + ": certificate FAILED: " + c.failure;
  return text + (result.table_covers_j ? ", certified" : " is certified") +
         (c.max_steps ? " (every run in H after at most " + std::to_string(*c.max_steps) + (*c.max_steps == 1 ? " step)" : " steps)")
                      : std::string());
}

std::optional<std::string> JOutsideKNote(const Spec& spec) {
  const CellRange k = InnerCells(spec.K, spec.step, spec.offset), j = OuterCells(spec.J, spec.step, spec.offset);
  std::string axes, lower = "[", upper = "[";
  for (std::size_t i = 0; i < spec.n(); ++i) {
    const std::string separator = i ? ", " : "";  // not ", " + …: GCC 12 -Wrestrict false positive
    if (j.lower[i] < k.lower[i] || j.upper[i] > k.upper[i]) axes += (axes.empty() ? "" : ", ") + std::to_string(i);
    const Rational low = spec.offset[i] + (Rational(Integer(static_cast<long>(k.lower[i]))) - Rational(1, 2)) * spec.step[i];
    const Rational high = spec.offset[i] + (Rational(Integer(static_cast<long>(k.upper[i]))) + Rational(1, 2)) * spec.step[i];
    lower += separator + ToString(low);
    upper += separator + ToString(high);
  }
  if (axes.empty()) return std::nullopt;
  return "J's outer cells reach beyond K's cells on axis " + axes +
         " (a closed J box meets every half-open cell it touches, so J touching K's upper face meets the cell "
         "above it): no table can cover J. J fits K's cells when lower >= " + lower + "] and upper < " + upper +
         "] on every axis";
}

namespace {

using nlohmann::ordered_json;

ordered_json Exact(const Rational& x) { return ordered_json{{"value", ToDouble(x)}, {"exact", ToString(x)}}; }

ordered_json ExactVector(const RationalVector& v) {
  ordered_json values = ordered_json::array(), exact = ordered_json::array();
  for (const Rational& x : v) {
    values.push_back(ToDouble(x));
    exact.push_back(ToString(x));
  }
  return ordered_json{{"value", values}, {"exact", exact}};
}

template <class T>
ordered_json Optional(const std::optional<T>& x) {
  return x ? Exact(*x) : ordered_json(nullptr);
}

}  // namespace

std::string TheoryJson(const Theory& t) {
  ordered_json j;
  j["single_input"] = t.single_input;
  j["characteristic_polynomial_a"] = ExactVector(t.a);
  j["S"] = Exact(t.S);
  j["abs_det_A"] = Exact(t.abs_det);
  ordered_json eigen = ordered_json::array();
  for (const auto& e : t.eigenvalues) eigen.push_back({{"re", e.real()}, {"im", e.imag()}});
  j["eigenvalues"] = eigen;
  if (t.single_input) {
    j["controllable"] = t.controllable;
    j["canonical_coordinates"] = t.canonical_coordinates;
    if (t.controllable) {
      ordered_json T = ordered_json::array();
      for (const auto& row : t.T) T.push_back(ExactVector(row)["exact"]);
      j["T_exact"] = T;
      j["condition_T"] = t.condition_T;
      j["ill_conditioned"] = t.ill_conditioned;
      j["deadbeat_gain_k"] = ExactVector(t.k);
    }
    if (t.alphabet) {
      j["mu"] = Exact(t.alphabet->mu);
      j["N"] = t.alphabet->N().get_str();
    }
    j["epsilon"] = Optional(t.epsilon);
    j["box_bound"] = t.box_bound.empty() ? ordered_json(nullptr) : ExactVector(t.box_bound);
    j["exact_state_min_half_width"] = Optional(t.exact_state_min_half_width);
    j["h_star"] = Optional(t.h_star);
    j["j_range"] = t.j_min ? ordered_json{{"min", Exact(*t.j_min)}, {"max", Exact(*t.j_max)}} : ordered_json(nullptr);
  }
  j["notes"] = t.notes;
  return j.dump(2);
}

std::string ReportJson(const Spec& spec, const SynthesisResult& result) {
  const AbstractionSummary& a = result.abstraction_summary;
  const std::uint64_t invariant = result.invariant_cells;
  const BasinSummary& maximal = result.maximal_summary;
  ordered_json report;
  report["qsc_report"] = 1;
  report["spec"] = spec.name;
  report["status"] = Status(result);
  report["verdict"] = Verdict(result);
  report["objective"] = ObjectiveName(spec.objective);
  report["abstraction"] = {{"cells", a.cells},
                           {"inputs", a.inputs},
                           {"transitions", a.transitions},
                           {"out_pairs", a.out_pairs},
                           {"seconds", result.abstraction_seconds},
                           {"normals", a.normals},
                           {"arithmetic", ArithmeticName(a.arithmetic)},
                           // No floating-point filter: every decision is exact integer arithmetic.
                           {"exact_fallbacks", 0},
                           {"storage", a.patterned ? "patterns" : "explicit"},
                           {"storage_note", a.storage_note},
                           // (cell, input) pairs decided by the exact test itself; with patterns
                           // one per residue class and input, every other pair is a translate.
                           {"exact_tests", a.exact_tests},
                           {"threads", a.threads}};
  if (a.patterned)
    report["abstraction"]["patterns"] = {{"pattern_cells", a.pattern_cells}, {"lattice_index", a.lattice_index}};
  report["sets"] = {{"K_cells", result.sets.k_cells},
                    {"H_cells", result.sets.h_cells},
                    {"J_cells", result.sets.j_cells},
                    {"J_cells_outside_K", result.sets.j_cells_outside_k}};
  report["invariant"] = {{"cells", invariant}};
  report["basin"] = {{"cells", maximal.cells},
                     {"max_steps", maximal.max_steps},
                     {"unbounded_steps_cells", maximal.unbounded},
                     {"outer_iterations", result.fixpoint.outer_iterations}};
  report["practical_stability"] = {{"holds", result.realizable},
                                   {"J_cells_outside_basin", result.sets.j_cells_outside_basin}};
  report["memory"] = result.memory;
  if (result.memory > 1) {  // the sets are over nodes (window classes); the cell counts keep their meaning
    const MemorySummary& m = result.memory_summary;
    report["abstraction"]["cells"] = result.sets.k_cells;
    report["abstraction"]["nodes"] = m.nodes;
    report["abstraction"]["window_classes"] = m.window_classes;
    report["abstraction"]["class_patterns"] = m.patterns;
    if (m.filtered_patterns) report["abstraction"]["filtered_patterns"] = *m.filtered_patterns;
    report["sets"]["safe_nodes"] = m.safe_nodes;
    report["invariant"] = {{"nodes", m.invariant_nodes}, {"cells", m.invariant_cells}};
    report["basin"]["nodes"] = m.basin_nodes;
    report["basin"]["cells"] = m.basin_start_cells;
    report["basin"]["start_cells"] = m.basin_start_cells;
    report["basin"]["memoryless_cells"] = m.memoryless_basin_cells;
    report["basin"]["start_cells_memoryless_too"] = m.start_cells_memoryless_too;
    report["basin"]["start_cells_only_with_memory"] = m.start_cells_only_with_memory;
    report["basin"]["start_cells_only_memoryless"] = m.start_cells_only_memoryless;
  }
  ordered_json controller = {{"method", result.method == Method::kRounding ? "rounding" : "maximal"},
                             {"cells", result.memory > 1 ? result.memory_summary.basin_start_cells : result.table.size()},
                             {"covers_J", result.table_covers_j}};
  if (result.rounding) {
    const BasinSummary& r = result.rounding_summary;
    controller["max_steps"] = r.max_steps;
    controller["unbounded_steps_cells"] = r.unbounded;
    controller["basin_fraction_of_maximal"] = maximal.cells ? static_cast<double>(r.cells) / maximal.cells : 0.0;
  } else {
    controller["max_steps"] = maximal.max_steps;
    controller["unbounded_steps_cells"] = maximal.unbounded;
  }
  report["controller"] = controller;
  report["theory"] = ordered_json::parse(TheoryJson(result.theory));
  const Certificate& cert = result.certificate;
  ordered_json certificate = {{"checked", result.certificate_checked},
                              {"ok", result.certificate_checked ? ordered_json(cert.ok) : ordered_json(nullptr)},
                              {"decided", result.certificate_checked ? ordered_json(!cert.undecided) : ordered_json(nullptr)},
                              {"j_covered", cert.j_covered},
                              {"arithmetic", cert.arithmetic},
                              {"method", result.memory > 1
                                             ? "LPs over the lifted window variables per node, input and candidate cell: "
                                               "a floating-point answer checked exactly, else CGAL's QP solver (Gmpz); "
                                               "Boost.Graph strong_components"
                                             : "meeting condition per distinct translation offset: Fourier-Motzkin "
                                               "projection (exact rationals; 128-bit or GMP integers), else an LP "
                                               "(a floating-point answer checked exactly, else CGAL's QP solver, Gmpz); "
                                               "Boost.Graph strong_components"},
                              {"entries", cert.entries},
                              {"transitions", cert.transitions},
                              {"candidates", cert.candidates},
                              {"linear_programs", cert.linear_programs},
                              {"guided_programs", cert.guided_programs},
                              {"projected_decisions", cert.projected_decisions},
                              {"projection_rows", cert.projection_rows},
                              {"unbounded_entries", cert.unbounded_entries},
                              {"seconds", cert.seconds}};
  certificate["max_steps"] = cert.max_steps ? ordered_json(*cert.max_steps) : ordered_json(nullptr);
  certificate["failure"] = cert.failure.empty() ? ordered_json(nullptr) : ordered_json(cert.failure);
  report["certificate"] = certificate;
  report["timing"] = {{"abstraction_seconds", result.abstraction_seconds},
                      {"fixpoint_seconds", result.fixpoint_seconds},
                      {"controller_seconds", result.controller_seconds},
                      {"certificate_seconds", result.certify_seconds}};
  return report.dump(2) + "\n";
}

namespace {

// The start nodes of a memory table as a cell table (for the cell map only).
runtime::ControllerTable StartCells(const runtime::MemoryTable& memory) {
  runtime::ControllerTable table;
  static_cast<runtime::TableHeader&>(table) = memory;
  for (const runtime::MemoryNode& node : memory.nodes)
    if (node.inputs.empty()) table.Add(node.cells, node.input, node.steps);
  table.SortCells();
  return table;
}

// A box of the plane as an SVG rectangle in a frame (n = 1: the frame's full height), with an
// optional tooltip.
std::string BoxRect(const runtime::PlotFrame& frame, const Box& box, const std::string& style,
                    const std::string& title = "") {
  const double x0 = ToDouble(box.lower[0]), x1 = ToDouble(box.upper[0]);
  const double y0 = box.lower.size() > 1 ? ToDouble(box.lower[1]) : frame.y_lo;
  const double y1 = box.upper.size() > 1 ? ToDouble(box.upper[1]) : frame.y_hi;
  std::ostringstream svg;
  svg << "<rect x=\"" << frame.X(x0) << "\" y=\"" << frame.Y(y1) << "\" width=\"" << frame.X(x1) - frame.X(x0)
      << "\" height=\"" << frame.Y(y0) - frame.Y(y1) << "\" " << style;
  if (title.empty()) {
    svg << "/>";
  } else {
    svg << "><title>" << runtime::XmlEscape(title) << "</title></rect>";
  }
  return svg.str();
}

// A legend row at (x, y): a swatch in `style` and its text.
std::string LegendRow(double x, double y, const std::string& style, const std::string& text) {
  std::ostringstream svg;
  svg << "<rect x=\"" << x << "\" y=\"" << y - 10 << "\" width=\"22\" height=\"12\" " << style << "/><text x=\"" << x + 30
      << "\" y=\"" << y << "\">" << runtime::XmlEscape(text) << "</text>\n";
  return svg.str();
}

constexpr const char* kBothStyle = "fill=\"#7fc97f\"";
constexpr const char* kOnlyMemoryStyle = "fill=\"#ff7f0e\"";
constexpr const char* kOnlyMemorylessStyle = "fill=\"#b39ddb\"";
constexpr const char* kNeitherStyle = "fill=\"#e0e0e0\"";
constexpr const char* kMixedStyle = "fill=\"#f7d9b5\"";  // a block of cells of several categories

// K's cells as start nodes (one-cell windows): in the basin at memory L and at memory 1, at L
// only, at 1 only, in neither; K, H and J outlined. n = 1: one strip of cells.
std::string MemoryBasinSvg(const Spec& spec, const SynthesisResult& result) {
  const std::size_t n = spec.n();
  const MemorySummary& m = result.memory_summary;
  const Grid grid(InnerCells(spec.K, spec.step, spec.offset));
  const Box first = CellClosure(grid.range().lower, spec.step, spec.offset);
  const Box last = CellClosure(grid.range().upper, spec.step, spec.offset);
  runtime::PlotFrame frame;
  frame.x_lo = ToDouble(std::min(first.lower[0], spec.K.lower[0]));
  frame.x_hi = ToDouble(std::max(last.upper[0], spec.K.upper[0]));
  frame.y_lo = n > 1 ? ToDouble(std::min(first.lower[1], spec.K.lower[1])) : 0;
  frame.y_hi = n > 1 ? ToDouble(std::max(last.upper[1], spec.K.upper[1])) : 1;
  const double x_pad = 0.04 * (frame.x_hi - frame.x_lo), y_pad = n > 1 ? 0.04 * (frame.y_hi - frame.y_lo) : 0;
  frame.x_lo -= x_pad, frame.x_hi += x_pad, frame.y_lo -= y_pad, frame.y_hi += y_pad;
  frame.left = 80, frame.top = 40, frame.width = 480;
  frame.height = n > 1 ? std::clamp(480 * (frame.y_hi - frame.y_lo) / (frame.x_hi - frame.x_lo), 160.0, 480.0) : 60;
  const std::string memory = std::to_string(result.memory);
  std::ostringstream svg;
  const double legend = frame.top + frame.height + 64, height = legend + 6 * 18 + 4, width = 640;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height << "\" viewBox=\"0 0 "
      << width << " " << height << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"" << width
      << "\" height=\"" << height << "\" fill=\"white\"/>\n<text x=\"" << width / 2
      << "\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">Where memory " << memory
      << " wins: K's cells as start cells, basin at memory " << memory << " and at memory 1</text>\n"
      << runtime::AxesSvg(frame, "x1", n > 1 ? "x2" : "", n > 1);
  // Large grids are drawn in square blocks of cells (at most 200 per axis): a block takes its
  // cells' category when they share one, else the mixed style, and says its counts.
  const std::int64_t block = std::max<std::int64_t>(
      1, (std::max(grid.extent(0), n > 1 ? grid.extent(1) : std::int64_t{1}) + 199) / 200);
  const char* const styles[] = {kNeitherStyle, kOnlyMemorylessStyle, kOnlyMemoryStyle, kBothStyle};
  const char* const names[] = {"in neither", "only at memory 1", "only at memory " , "in both"};
  for (std::int64_t bx = 0; bx < grid.extent(0); bx += block)
    for (std::int64_t by = 0; by < (n > 1 ? grid.extent(1) : 1); by += block) {
      std::uint64_t count[4] = {0, 0, 0, 0};
      CellIndex lo = grid.range().lower, hi = lo;
      lo[0] += bx, hi[0] = std::min(grid.range().upper[0], lo[0] + block - 1);
      if (n > 1) lo[1] += by, hi[1] = std::min(grid.range().upper[1], lo[1] + block - 1);
      for (CellIndex c = lo;;) {
        const std::uint32_t id = grid.Id(c);
        ++count[(m.memory_basin[id] ? 2 : 0) + (m.memoryless_basin[id] ? 1 : 0)];
        std::size_t i = n;
        while (i > 0 && c[i - 1] == hi[i - 1]) c[i - 1] = lo[i - 1], --i;
        if (i == 0) break;
        ++c[i - 1];
      }
      const int kinds = (count[0] > 0) + (count[1] > 0) + (count[2] > 0) + (count[3] > 0);
      std::string style = kMixedStyle, title;
      for (int k = 0; k < 4; ++k) {
        if (count[k] == 0) continue;
        if (kinds == 1) style = styles[k];
        title += (title.empty() ? "" : ", ") + std::to_string(count[k]) + " " + names[k] + (k == 2 ? memory : "");
      }
      Box box = CellClosure(lo, spec.step, spec.offset);
      box.upper = CellClosure(hi, spec.step, spec.offset).upper;
      svg << BoxRect(frame, box, style + (block == 1 ? " stroke=\"white\" stroke-width=\"0.5\"" : ""),
                     (block == 1 ? "cell " + CellText(lo) : "cells " + CellText(lo) + " to " + CellText(hi)) + ": " + title)
          << "\n";
    }
  const std::pair<const Box*, const char*> outlines[] = {{&spec.K, "#333333"}, {&spec.H, "#2e7d32"}, {&spec.J, "#1f77b4"}};
  for (const auto& [box, colour] : outlines)
    svg << BoxRect(frame, *box, std::string("fill=\"none\" stroke=\"") + colour + "\" stroke-width=\"2\"" +
                                    (box == &spec.J ? " stroke-dasharray=\"6 3\"" : ""))
        << "\n";
  const double x = frame.left;
  svg << LegendRow(x, legend, kOnlyMemoryStyle,
                   "in the basin only at memory " + memory + " (" + std::to_string(m.start_cells_only_with_memory) + " cells)")
      << LegendRow(x, legend + 18, kBothStyle,
                   "in the basin at memory " + memory + " and at memory 1 (" + std::to_string(m.start_cells_memoryless_too) + " cells)")
      << LegendRow(x, legend + 36, kOnlyMemorylessStyle,
                   "in the basin only at memory 1 (" + std::to_string(m.start_cells_only_memoryless) + " cells)")
      << LegendRow(x, legend + 54, kNeitherStyle,
                   "in neither basin (" + std::to_string(result.sets.k_cells - m.start_cells_memoryless_too -
                                                         m.start_cells_only_with_memory - m.start_cells_only_memoryless) + " cells)")
      << LegendRow(x, legend + 72, "fill=\"none\" stroke=\"#1f77b4\" stroke-width=\"2\" stroke-dasharray=\"6 3\"",
                   "J (every cell meeting it must be in the basin)")
      << LegendRow(x, legend + 90, "fill=\"none\" stroke=\"#2e7d32\" stroke-width=\"2\"", "H (green), K (dark grey)")
      << "</svg>\n";
  return svg.str();
}

// A window as text: "cells [c_1] → [c_2]; input u_1" (inputs as their values).
std::string WindowText(const Spec& spec, const Window& window) {
  const std::size_t n = spec.n();
  std::string cells, inputs;
  for (std::size_t s = 0; s * (n + 1) < window.size(); ++s) {
    if (s > 0) {
      const RationalVector& u = spec.inputs[static_cast<std::size_t>(window[s * (n + 1) - 1])];
      std::string value;
      for (std::size_t j = 0; j < u.size(); ++j) value += (j ? ", " : "") + ToString(u[j]);
      inputs += (s > 1 ? ", " : "") + (u.size() > 1 ? "(" + value + ")" : value);
      cells += " → ";
    }
    cells += CellText(WindowCell(window, n, s));
  }
  const std::size_t steps = (window.size() + 1) / (n + 1) - 1;
  return "cells " + cells + (steps == 0 ? "" : steps == 1 ? "; input " : "; inputs ") + inputs;
}

struct KnowledgeNode {
  std::uint32_t node;  // in the machine table
  Window window;
  Rational fraction;  // of the current cell's area
  std::vector<RationalVector> vertices;
};

// Up to four controller nodes with windows of L cells whose knowledge is at most half their
// current cell, with distinct knowledge fractions spread from the smallest to the largest; of the
// nodes with one fraction the one whose current cell's centre is nearest the origin (then node
// order). The knowledge is the same shape for every node of a window class: the synthesis offers
// one node per class (MemorySummary::knowledge_nodes).
std::vector<KnowledgeNode> SmallKnowledgeNodes(const Spec& spec, const SynthesisResult& result) {
  const Rational cell_area = spec.step[0] * spec.step[1];
  struct Candidate {
    Rational distance;
    std::uint32_t node;
    KnowledgeNode knowledge;
  };
  std::vector<Candidate> candidates;
  for (std::uint32_t number : result.memory_summary.knowledge_nodes) {
    const runtime::MemoryNode& node = result.memory_table.nodes[number];
    Window window = WindowOfNode(node, spec.n());
    std::vector<RationalVector> vertices = PolygonVertices(WindowKnowledge(spec, window));
    const Rational fraction = PolygonArea(vertices) / cell_area;
    if (fraction > Rational(1, 2)) continue;
    const CellIndex current(node.cells.end() - static_cast<std::ptrdiff_t>(spec.n()), node.cells.end());
    candidates.push_back({SquaredCentreDistance(spec, current), number, {number, std::move(window), fraction, std::move(vertices)}});
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    if (a.knowledge.fraction != b.knowledge.fraction) return a.knowledge.fraction < b.knowledge.fraction;
    return a.distance != b.distance ? a.distance < b.distance : a.node < b.node;
  });
  std::vector<KnowledgeNode> distinct;  // the first node of each fraction
  for (Candidate& c : candidates)
    if (distinct.empty() || distinct.back().fraction != c.knowledge.fraction) distinct.push_back(std::move(c.knowledge));
  if (distinct.size() <= 4) return distinct;
  std::vector<KnowledgeNode> chosen;  // evenly spread from the smallest fraction to the largest
  for (std::size_t k = 0; k < 4; ++k) chosen.push_back(std::move(distinct[k * (distinct.size() - 1) / 3]));
  return chosen;
}

// One panel per node: its knowledge (exact vertices, drawn in double) over its current cell and
// the earlier cells of its window, on axes at one scale for x1 and x2.
std::string KnowledgeSvg(const Spec& spec, const SynthesisResult& result, const std::vector<KnowledgeNode>& nodes) {
  const double slot_w = 330, slot_h = 330, side = 210;
  const std::size_t columns = std::min<std::size_t>(2, nodes.size());
  const double width = std::max(slot_w * static_cast<double>(columns), 560.0);
  const double rows = static_cast<double>((nodes.size() + 1) / 2), legend = 40 + slot_h * rows + 10;
  const double height = legend + 3 * 18 + 4;
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height << "\" viewBox=\"0 0 "
      << width << " " << height << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"" << width
      << "\" height=\"" << height << "\" fill=\"white\"/>\n<text x=\"" << width / 2
      << "\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">Knowledge of " << nodes.size() << " controller nodes (windows of "
      << result.memory << " cells)</text>\n";
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    const Window& window = nodes[k].window;
    const std::size_t n = spec.n(), cells = (window.size() + 1) / (n + 1);
    std::vector<Box> boxes;
    for (std::size_t s = 0; s < cells; ++s)
      boxes.push_back(CellClosure(WindowCell(window, n, s), spec.step, spec.offset));
    Box all = boxes.front();
    for (const Box& b : boxes)
      for (std::size_t i = 0; i < 2; ++i) {
        all.lower[i] = std::min(all.lower[i], b.lower[i]);
        all.upper[i] = std::max(all.upper[i], b.upper[i]);
      }
    // One scale for both axes: the longer side fills `side` pixels, each side padded by 8 %.
    const double dx = ToDouble(all.upper[0] - all.lower[0]), dy = ToDouble(all.upper[1] - all.lower[1]);
    const double span = 1.16 * std::max(dx, dy), cx = ToDouble((all.lower[0] + all.upper[0]) / 2),
                 cy = ToDouble((all.lower[1] + all.upper[1]) / 2);
    const double slot_x = slot_w * static_cast<double>(k % 2), slot_y = 40 + slot_h * static_cast<double>(k / 2);
    runtime::PlotFrame frame{cx - span / 2, cx + span / 2, cy - span / 2, cy + span / 2, slot_x + 80, slot_y + 34, side, side};
    svg << "<text x=\"" << slot_x + 80 + side / 2 << "\" y=\"" << slot_y + 12 << "\" text-anchor=\"middle\">"
        << runtime::XmlEscape(WindowText(spec, window)) << "</text>\n<text x=\"" << slot_x + 80 + side / 2 << "\" y=\""
        << slot_y + 26 << "\" text-anchor=\"middle\">knowledge: " << Approximately(nodes[k].fraction)
        << " of the current cell's area<title>exactly " << ToString(nodes[k].fraction) << "</title></text>\n"
        << runtime::AxesSvg(frame, "x1", "x2");
    // Each distinct cell once, labelled with its places in the window (c1 the oldest).
    auto places = [&](const Box& box) {
      std::string text;
      for (std::size_t s = 0; s < cells; ++s)
        if (boxes[s].lower == box.lower) text += (text.empty() ? "c" : " = c") + std::to_string(s + 1);
      return text;
    };
    auto label = [&](const Box& box, double y, const std::string& text, const char* colour) {
      svg << "<text x=\"" << frame.X(ToDouble((box.lower[0] + box.upper[0]) / 2)) << "\" y=\"" << y
          << "\" text-anchor=\"middle\" fill=\"" << colour << "\">" << text << "</text>\n";
    };
    auto first_place = [&](std::size_t s) {
      std::size_t f = 0;
      while (boxes[f].lower != boxes[s].lower) ++f;
      return f;
    };
    for (std::size_t s = 0; s + 1 < cells; ++s) {
      if (boxes[s].lower == boxes.back().lower || first_place(s) != s) continue;
      svg << BoxRect(frame, boxes[s], "fill=\"#f4f4f4\" stroke=\"#888888\" stroke-dasharray=\"4 3\"") << "\n";
      label(boxes[s], frame.Y(ToDouble((boxes[s].lower[1] + boxes[s].upper[1]) / 2)) + 4, places(boxes[s]), "#666666");
    }
    svg << BoxRect(frame, boxes.back(), "fill=\"#fff3e0\" stroke=\"#222222\" stroke-width=\"2\"") << "\n<polygon points=\"";
    for (const RationalVector& v : nodes[k].vertices) svg << frame.X(ToDouble(v[0])) << "," << frame.Y(ToDouble(v[1])) << " ";
    svg << "\" fill=\"#ff7f0e\" fill-opacity=\"0.75\" stroke=\"#b35300\" stroke-width=\"1.5\"><title>node " << nodes[k].node
        << ": knowledge vertices";
    for (const RationalVector& v : nodes[k].vertices) svg << " (" << ToString(v[0]) << ", " << ToString(v[1]) << ")";
    svg << "</title></polygon>\n";
    // A knowledge under a pixel wide or high is drawn as a marker at its first vertex, so that it shows.
    double x_low = 1e300, x_high = -1e300, y_low = 1e300, y_high = -1e300;
    for (const RationalVector& v : nodes[k].vertices) {
      const double x = frame.X(ToDouble(v[0])), y = frame.Y(ToDouble(v[1]));
      x_low = std::min(x_low, x), x_high = std::max(x_high, x), y_low = std::min(y_low, y), y_high = std::max(y_high, y);
    }
    if (!nodes[k].vertices.empty() && (x_high - x_low < 1 || y_high - y_low < 1))
      svg << "<circle cx=\"" << (x_low + x_high) / 2 << "\" cy=\"" << (y_low + y_high) / 2
          << "\" r=\"4\" fill=\"none\" stroke=\"#b35300\" stroke-width=\"2\"><title>knowledge under a pixel across</title></circle>\n";
    label(boxes.back(), frame.Y(ToDouble(boxes.back().upper[1])) - 4, places(boxes.back()) + " (current)", "#222222");
  }
  svg << LegendRow(80, legend, "fill=\"#ff7f0e\" fill-opacity=\"0.75\" stroke=\"#b35300\"",
                   "knowledge: the states consistent with the window (closure; exact vertices)")
      << LegendRow(80, legend + 18, "fill=\"#fff3e0\" stroke=\"#222222\" stroke-width=\"2\"", "current cell (the last of the window)")
      << LegendRow(80, legend + 36, "fill=\"#f4f4f4\" stroke=\"#888888\" stroke-dasharray=\"4 3\"",
                   "earlier cells of the window, c1 oldest")
      << "</svg>\n";
  return svg.str();
}

// The figures of a memory-L controller: the map of where memory wins, the knowledge of a few nodes.
std::string MemoryFigures(const Spec& spec, const SynthesisResult& result) {
  const std::string memory = std::to_string(result.memory);
  if (spec.n() > 2)
    return "<p>The map of where memory " + memory + " wins and the knowledge polygons are drawn for 1-D and 2-D specs; "
           "the counts are basin.start_cells_* below.</p>\n";
  std::string html = "<figure>" + MemoryBasinSvg(spec, result) +
                     "<figcaption>Each cell of K as a start node (the one-cell window of a run's first observation): "
                     "orange where the memory-" + memory + " controller's basin holds it and the memoryless basin does "
                     "not, green where both do, purple where only the memoryless one does, grey where neither does. "
                     "The spec is realizable when every cell meeting J (dashed blue) is in the basin. On large grids the cells "
                     "are drawn in square blocks; a block holding cells of several kinds is light orange (its tooltip "
                     "gives the counts).</figcaption></figure>\n";
  if (spec.n() == 1) return html + "<p>Knowledge polygons are drawn for 2-D specs.</p>\n";
  const std::vector<KnowledgeNode> nodes = SmallKnowledgeNodes(spec, result);
  if (nodes.empty())
    return html + "<p>No controller node with a window of " + memory +
           " cells knows less than half of its current cell: no knowledge polygons to draw.</p>\n";
  return html + "<figure>" + KnowledgeSvg(spec, result, nodes) +
         "<figcaption>Controller nodes with windows of " + memory + " cells whose knowledge is at most half of their "
         "current cell, with distinct fractions of it spread from the smallest to the largest (of equal fractions "
         "the node nearest the origin; of the " + std::to_string(kKnowledgeClasses) + " window classes with nodes nearest the origin "
         "when there are more): the set of states the controller knows "
         "the system is in after observing the window's cells and applying its inputs, drawn exactly from the "
         "polyhedron's vertices, over the current cell and the earlier cells of the window. Titles: the window the node was first "
         "reached by (a node stands for every window with its current cell and offsets), oldest "
         "cell first (grid indices: cell k holds the states within half a step of offset + k·step), with the inputs applied between them.</figcaption></figure>\n";
}

}  // namespace

std::string ReportHtml(const Spec& spec, const SynthesisResult& result) {
  const ordered_json r = ordered_json::parse(ReportJson(spec, result));
  const runtime::LinearSystem system = ToRuntimeSystem(spec);
  std::string body;
  const bool solved = result.table_covers_j && result.certificate_checked && result.certificate.ok;
  body += std::string("<p class=\"") + (solved ? "ok" : "bad") + "\">" + runtime::XmlEscape(Verdict(result)) + ".</p>\n";
  const Certificate& c = result.certificate;
  if (result.certificate_checked && c.ok)
    body += "<p>Certificate: the table was re-checked independently (" +
            (result.memory > 1 ? std::string()
                               : std::to_string(c.projected_decisions) + " offsets decided by the projected condition, ") +
            std::to_string(c.linear_programs) + " by LPs decided exactly, over " + std::to_string(c.candidates) +
            " candidate cells) and holds.</p>\n";
  if (const auto note = JOutsideKNote(spec)) body += "<p class=\"bad\">Note: " + runtime::XmlEscape(*note) + ".</p>\n";
  auto text = [](const ordered_json& j) { return j.is_string() ? j.get<std::string>() : j.dump(); };
  std::vector<std::pair<std::string, std::string>> rows;
  for (const char* block : {"abstraction", "sets", "invariant", "basin", "controller", "timing"})
    for (const auto& [key, value] : r[block].items()) rows.emplace_back(std::string(block) + "." + key, text(value));
  body += "<h2>Figures</h2>\n";
  // Closed-loop trajectories of the emitted table from the corners of J and a few more states. A
  // memory controller is drawn by its start cells (the input and steps of their start nodes).
  runtime::SimulationOptions options;
  options.trials = result.memory > 1 ? 0 : 12;
  const runtime::ControllerTable start_cells = result.memory > 1 ? StartCells(result.memory_table) : runtime::ControllerTable();
  const runtime::ControllerTable& drawn = result.memory > 1 ? start_cells : result.table;
  const runtime::SimulationResult simulation = runtime::Simulate(system, drawn, options);
  const std::size_t n = spec.n();
  for (std::size_t axis = 0; axis + 1 < std::max<std::size_t>(n, 2) && axis < 3; ++axis) {
    runtime::CellMapOptions map;
    map.x_axis = axis;
    map.y_axis = axis + 1;
    map.title = n <= 2 ? "Controller cells: invariant set and worst-case steps"
                       : "Slice through the origin: x" + std::to_string(axis + 1) + " and x" + std::to_string(axis + 2);
    if (n == 1) map.y_axis = 0;
    if (result.memory > 1) map.title = "Start cells of the memory-" + std::to_string(result.memory) + " controller: worst-case steps";
    body += "<figure>" + runtime::CellMapSvg(system, drawn, map, simulation.trajectories) + "</figure>\n";
  }
  if (result.memory > 1) body += MemoryFigures(spec, result);
  body += "<h2>Numbers (report.json)</h2>\n" + runtime::HtmlTable(rows);
  std::vector<std::pair<std::string, std::string>> theory;
  for (const auto& [key, value] : r["theory"].items())
    theory.emplace_back(key, value.is_object() && value.contains("exact") ? text(value["exact"]) : text(value));
  body += "<h2>Theory (closed form)</h2>\n" + runtime::HtmlTable(theory);
  return runtime::HtmlPage("qsc synthesis report: " + (spec.name.empty() ? std::string("(unnamed spec)") : spec.name),
                           body);
}

}  // namespace qsc::synth
