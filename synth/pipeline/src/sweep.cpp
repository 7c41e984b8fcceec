#include "qsc/synth/pipeline/sweep.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "qsc/runtime/reports/svg.hpp"
#include "qsc/synth/games/fixpoint.hpp"
#include "qsc/synth/memory/knowledge.hpp"
#include "qsc/synth/model/seconds_since.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"

namespace qsc::synth {
namespace {

Box Hypercube(const Rational& h, std::size_t n) { return Box{RationalVector(n, -h), RationalVector(n, h)}; }

bool Inside(const Box& inner, const Box& outer) {
  for (std::size_t i = 0; i < inner.lower.size(); ++i)
    if (inner.lower[i] < outer.lower[i] || inner.upper[i] > outer.upper[i]) return false;
  return true;
}

// Every cell meeting the box is a basin cell.
bool Covered(const Grid& grid, const CellSet& basin, const CellRange& cells) {
  CellIndex cell = cells.lower;
  for (;;) {
    if (!grid.Contains(cell) || !basin[grid.Id(cell)]) return false;
    std::size_t i = cell.size();
    while (i > 0 && cell[i - 1] == cells.upper[i - 1]) cell[i - 1] = cells.lower[i - 1], --i;
    if (i == 0) return true;
    ++cell[i - 1];
  }
}

}  // namespace

std::vector<Rational> ParseRange(const std::string& text) {
  const auto first = text.find(':');
  const auto second = first == std::string::npos ? std::string::npos : text.find(':', first + 1);
  if (second == std::string::npos) throw std::invalid_argument("expected FROM:TO:STEP, got \"" + text + "\"");
  const auto from = ParseRational(text.substr(0, first));
  const auto to = ParseRational(text.substr(first + 1, second - first - 1));
  const auto step = ParseRational(text.substr(second + 1));
  if (!from || !to || !step) throw std::invalid_argument("FROM, TO and STEP must be exact numbers in \"" + text + "\"");
  if (*step <= 0 || *from > *to) throw std::invalid_argument("need STEP > 0 and FROM <= TO in \"" + text + "\"");
  if ((*to - *from) / *step > 10000) throw std::invalid_argument("more than 10000 values in \"" + text + "\"");
  std::vector<Rational> values;
  for (Rational v = *from; v <= *to; v += *step) values.push_back(v);
  return values;
}

SweepResult Sweep(const Spec& spec, const std::vector<Rational>& h_values, std::vector<Rational> j_values,
                  const AbstractionOptions& options, const std::vector<unsigned>& memories, const SweepProgress& progress) {
  auto report = [&](const std::string& phase, std::size_t done) {
    if (progress) progress(phase, done, h_values.size());
  };
  const std::size_t n = spec.n();
  if (j_values.empty())
    for (Rational j = 0; Inside(Hypercube(j, n), spec.K); j += spec.step[0]) j_values.push_back(j);
  for (const Rational& h : h_values)
    if (h <= 0 || !Inside(Hypercube(h, n), spec.K))
      throw std::invalid_argument("H_h with h = " + ToString(h) + " is not a box inside K");
  for (const unsigned memory : memories)
    if (memory < 1 || memory > kMaxMemory)
      throw std::invalid_argument("memory " + std::to_string(memory) + " is not in 1.." + std::to_string(kMaxMemory));
  SweepResult result;
  result.j_values = j_values;
  result.theory = Analyze(spec);
  auto start = std::chrono::steady_clock::now();
  const Abstraction abstraction = BuildAbstraction(spec, options);  // once, for every H and J
  result.abstraction_seconds = SecondsSince(start);
  start = std::chrono::steady_clock::now();
  const Grid& grid = abstraction.grid();
  const CellRange j_cells = OuterCells(spec.J, spec.step, spec.offset);
  for (const Rational& h : h_values) {
    report("fixed points per H", result.rows.size());
    SweepRow row;
    row.h = h;
    const CellSet h_set = CellsOf(grid, InnerCells(Hypercube(h, n), spec.step, spec.offset));
    const FixpointResult fix = Solve(abstraction, h_set, Objective::kPracticalStability);
    for (std::uint32_t c = 0; c < grid.size(); ++c) {
      row.h_cells += h_set[c];
      row.invariant_cells += fix.invariant[c];
      row.basin_cells += fix.basin[c];
    }
    row.h_invariant = row.h_cells > 0 && row.invariant_cells == row.h_cells;
    for (const Rational& j : j_values)
      if (Inside(Hypercube(j, n), spec.K) &&
          Covered(grid, fix.basin, OuterCells(Hypercube(j, n), spec.step, spec.offset)))
        row.largest_j = row.largest_j ? std::max(*row.largest_j, j) : j;
    row.realizable = Covered(grid, fix.basin, j_cells);
    if (row.h_invariant && !result.smallest_invariant_h) result.smallest_invariant_h = h;
    if (row.realizable && !result.smallest_realizable_h) result.smallest_realizable_h = h;
    result.rows.push_back(row);
  }
  result.solve_seconds = SecondsSince(start);
  for (const unsigned memory : memories) {
    start = std::chrono::steady_clock::now();
    MemorySweep sweep;
    sweep.memory = memory;
    // The start nodes have the K cells' grid ids, so J is judged on the first grid.size() nodes.
    auto judge = [&](const Abstraction& graph, auto&& safe_in) {
      for (const Rational& h : h_values) {
        report("memory " + std::to_string(memory), sweep.realizable.size());
        sweep.realizable.push_back(Covered(grid, Solve(graph, safe_in(h), spec.objective).basin, j_cells));
      }
    };
    if (memory == 1) {
      sweep.nodes = grid.size();
      judge(abstraction, [&](const Rational& h) { return CellsOf(grid, InnerCells(Hypercube(h, n), spec.step, spec.offset)); });
    } else {
      const WindowAbstraction windows = BuildWindowAbstraction(spec, memory, kDenseNodeIndexBudget, options.memory_budget);
      sweep.nodes = windows.node_count();
      // A node is safe in H_h when every coordinate of its knowledge lies in [-h, h].
      std::vector<Rational> radius;
      for (std::uint32_t v = 0; v < windows.node_count(); ++v) {
        const Polyhedron knowledge = WindowKnowledge(spec, windows.WindowOf(v));
        Rational r = 0;
        for (std::size_t i = 0; i < n; ++i) {
          const CoordinateRange range = knowledge.Range(i);
          r = std::max<Rational>({r, -*range.lower, *range.upper});
        }
        radius.push_back(r);
      }
      judge(windows.graph, [&](const Rational& h) {
        CellSet safe(radius.size());
        for (std::size_t v = 0; v < radius.size(); ++v) safe[v] = radius[v] <= h;
        return safe;
      });
    }
    for (std::size_t k = 0; k < h_values.size() && !sweep.smallest_realizable_h; ++k)
      if (sweep.realizable[k]) sweep.smallest_realizable_h = h_values[k];
    sweep.seconds = SecondsSince(start);
    result.memories.push_back(std::move(sweep));
  }
  return result;
}

std::string SweepJson(const Spec& spec, const SweepResult& result) {
  using nlohmann::ordered_json;
  auto exact = [](const Rational& x) { return ordered_json{{"value", ToDouble(x)}, {"exact", ToString(x)}}; };
  ordered_json rows = ordered_json::array();
  for (const SweepRow& r : result.rows)
    rows.push_back({{"h", exact(r.h)},
                    {"H_cells", r.h_cells},
                    {"invariant_cells", r.invariant_cells},
                    {"H_controlled_invariant", r.h_invariant},
                    {"basin_cells", r.basin_cells},
                    {"realizable", r.realizable},
                    {"largest_J", r.largest_j ? exact(*r.largest_j) : ordered_json(nullptr)}});
  const Theory& t = result.theory;
  ordered_json j = {{"qsc_sweep", 1},
                    {"spec", spec.name},
                    {"rows", rows},
                    {"smallest_invariant_h",
                     result.smallest_invariant_h ? exact(*result.smallest_invariant_h) : ordered_json(nullptr)},
                    {"smallest_realizable_h",
                     result.smallest_realizable_h ? exact(*result.smallest_realizable_h) : ordered_json(nullptr)},
                    {"theory",
                     {{"h_star", t.h_star ? exact(*t.h_star) : ordered_json(nullptr)},
                      {"exact_state_min_half_width",
                       t.exact_state_min_half_width ? exact(*t.exact_state_min_half_width) : ordered_json(nullptr)},
                      {"j_max", t.j_max ? exact(*t.j_max) : ordered_json(nullptr)},
                      {"notes", t.notes}}},
                    {"timing", {{"abstraction_seconds", result.abstraction_seconds}, {"solve_seconds", result.solve_seconds}}}};
  if (!result.memories.empty()) {
    ordered_json memories = ordered_json::array();
    for (const MemorySweep& m : result.memories)
      memories.push_back({{"memory", m.memory},
                          {"nodes", m.nodes},
                          {"realizable", m.realizable},
                          {"smallest_realizable_h",
                           m.smallest_realizable_h ? exact(*m.smallest_realizable_h) : ordered_json(nullptr)},
                          {"seconds", m.seconds}});
    j["memory"] = memories;
  }
  return j.dump(2) + "\n";
}

std::string SweepSvg(const Spec& spec, const SweepResult& result) {
  runtime::PlotOptions options;
  options.title = "Sweep over H_h" + (spec.name.empty() ? std::string() : " — " + spec.name);
  options.x_label = "H half-width h";
  options.y_label = "half-width";
  runtime::PlotSeries largest_j{"engine: largest practically stabilizable J half-width", {}, "#1f77b4"};
  runtime::PlotSeries invariant{"engine: H_h controlled invariant (marker at y = h)", {}, "#2ca02c", false, true};
  for (const SweepRow& r : result.rows) {
    if (r.largest_j) largest_j.points.emplace_back(ToDouble(r.h), ToDouble(*r.largest_j));
    if (r.h_invariant) invariant.points.emplace_back(ToDouble(r.h), ToDouble(r.h));
  }
  if (!result.rows.empty()) options.x_range = {ToDouble(result.rows.front().h), ToDouble(result.rows.back().h)};
  if (result.theory.h_star) options.markers.push_back({"theory: h* = (μ + ΔS)/2", ToDouble(*result.theory.h_star)});
  if (result.smallest_invariant_h)
    options.markers.push_back({"engine: smallest invariant H_h", ToDouble(*result.smallest_invariant_h), true, "#2ca02c"});
  if (result.theory.j_max)
    options.markers.push_back({"theory: j_max = (N + ½)μ/S − Δ/2", ToDouble(*result.theory.j_max), false, "#9467bd"});
  // Per memory a vertical line at its smallest realizable h, from 0 up to a height that shrinks
  // with the memory's place in the list, so that lines at one h show every colour at their tops.
  std::vector<runtime::PlotSeries> series = {largest_j, invariant};
  const char* colours[] = {"#ff7f0e", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf", "#1f77b4", "#9467bd"};
  const std::size_t count = result.memories.size();
  for (std::size_t place = 0; place < count; ++place) {
    const MemorySweep& m = result.memories[place];
    runtime::PlotSeries line{"memory " + std::to_string(m.memory) + ": ", {}, colours[(m.memory - 1) % 8], true, false};
    if (m.smallest_realizable_h) {
      const double h = ToDouble(*m.smallest_realizable_h);
      line.label += "smallest h realizable with the spec's J, h = " + ToString(*m.smallest_realizable_h) + " (vertical line)";
      line.points = {{h, 0.0}, {h, ToDouble(result.rows.back().h) * (1 - static_cast<double>(place) / static_cast<double>(count + 1))}};
    } else {
      line.label += "not realizable for any h in the range";
    }
    series.push_back(std::move(line));
  }
  return runtime::LinePlot(options, series);
}

}  // namespace qsc::synth
