#include "qsc/synth/report.hpp"


#include <nlohmann/json.hpp>

#include "qsc/runtime/closed_loop.hpp"
#include "qsc/runtime/report_page.hpp"
#include "qsc/runtime/svg.hpp"

namespace qsc::synth {

std::string Status(const SynthesisResult& result) { return result.realizable ? "realizable" : "unrealizable"; }

namespace {

std::string CellText(const CellIndex& cell) {
  std::string text = "[";
  for (std::size_t i = 0; i < cell.size(); ++i) text += (i ? ", " : "") + std::to_string(cell[i]);
  return text + "]";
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
    const std::string missing = std::to_string(sets.j_cells_outside_table) + " of " + std::to_string(sets.j_cells) +
                                " J cells have no entry" +
                                (sets.first_j_cell_outside_table ? " (first " + CellText(*sets.first_j_cell_outside_table) + ")"
                                                                 : std::string());
    text = result.realizable ? "realizable (every J cell is in the maximal basin), but " + controller + " leaves " + missing
                             : "unrealizable: " + missing;
    if (sets.j_cells_outside_k > 0)
      text += ", " + std::to_string(sets.j_cells_outside_k) + " of them outside K's cells";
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
         (c.max_steps ? " (every run in H after at most " + std::to_string(*c.max_steps) + " steps)" : std::string());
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
    report["sets"]["safe_nodes"] = m.safe_nodes;
    report["invariant"] = {{"nodes", m.invariant_nodes}, {"cells", m.invariant_cells}};
    report["basin"]["nodes"] = m.basin_nodes;
    report["basin"]["cells"] = m.basin_start_cells;
    report["basin"]["start_cells"] = m.basin_start_cells;
    report["basin"]["memoryless_cells"] = m.memoryless_basin_cells;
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
                                             ? "exact LPs over the lifted window variables (CGAL QP solver, Gmpz) per "
                                               "node, input and candidate cell; Boost.Graph strong_components"
                                             : "meeting condition per distinct translation offset: Fourier-Motzkin "
                                               "projection (exact rationals; 128-bit or GMP integers), else exact LP "
                                               "(CGAL QP solver, Gmpz); Boost.Graph strong_components"},
                              {"entries", cert.entries},
                              {"transitions", cert.transitions},
                              {"candidates", cert.candidates},
                              {"linear_programs", cert.linear_programs},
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
            std::to_string(c.linear_programs) + " by exact LPs, over " + std::to_string(c.candidates) +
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
  body += "<h2>Numbers (report.json)</h2>\n" + runtime::HtmlTable(rows);
  std::vector<std::pair<std::string, std::string>> theory;
  for (const auto& [key, value] : r["theory"].items())
    theory.emplace_back(key, value.is_object() && value.contains("exact") ? text(value["exact"]) : text(value));
  body += "<h2>Theory (closed form)</h2>\n" + runtime::HtmlTable(theory);
  return runtime::HtmlPage("qsc synthesis report: " + (spec.name.empty() ? std::string("(unnamed spec)") : spec.name),
                           body);
}

}  // namespace qsc::synth
