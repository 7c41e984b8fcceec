#include "qsc/synth/pipeline/synthesis.hpp"

#include <algorithm>
#include <functional>
#include <set>
#include <chrono>
#include <stdexcept>
#include <type_traits>

#include "qsc/synth/certificate/certify_memory.hpp"
#include "qsc/synth/certificate/distributed_certify.hpp"
#include "qsc/synth/memory/memory_controller.hpp"
#include "qsc/synth/model/seconds_since.hpp"
#include "qsc/synth/pipeline/memory_summary.hpp"

namespace qsc::synth {
namespace {

}  // namespace

BasinSummary Summarize(const CellSet& basin, const ControllerChoice& choice) {
  BasinSummary s;
  for (std::size_t c = 0; c < basin.size(); ++c) {
    if (!basin[c]) continue;
    ++s.cells;
    if (choice.steps[c] == kUnreached) {
      ++s.unbounded;
    } else {
      s.max_steps = std::max(s.max_steps, choice.steps[c]);
    }
  }
  return s;
}

runtime::LinearSystem ToRuntimeSystem(const Spec& spec) {
  auto box = [](const Box& b) { return runtime::RationalBox{b.lower, b.upper}; };
  runtime::ExactSystem s{spec.A, spec.B, std::nullopt, spec.inputs, spec.step, spec.offset,
                         box(spec.K), box(spec.H), box(spec.J)};
  if (spec.disturbance) s.W = box(*spec.disturbance);
  return runtime::FromExact(spec.name, std::move(s));
}

CellSet CellsOf(const Grid& grid, const CellRange& range) {
  CellSet set(grid.size(), 0);
  for (std::uint32_t c = 0; c < grid.size(); ++c) set[c] = range.Contains(grid.Index(c));
  return set;
}

void CountJCells(const Spec& spec, const CellRange& k, const std::function<bool(const CellIndex&)>& in_basin,
                 const std::function<bool(const CellIndex&)>& in_table, SetCounts& sets) {
  const CellRange j = OuterCells(spec.J, spec.step, spec.offset);
  sets.j_cells = j.Count().get_ui();
  for (CellIndex cell = j.lower;;) {
    const bool in_k = k.Contains(cell);
    sets.j_cells_outside_k += !in_k;
    sets.j_cells_outside_basin += !in_k || !in_basin(cell);
    if (!in_k || !in_table(cell)) {
      ++sets.j_cells_outside_table;
      if (!sets.first_j_cell_outside_table) sets.first_j_cell_outside_table = cell;
    }
    std::size_t i = cell.size();
    while (i > 0 && cell[i - 1] == j.upper[i - 1]) cell[i - 1] = j.lower[i - 1], --i;
    if (i == 0) break;
    ++cell[i - 1];
  }
}

namespace {

// Membership of K cells in a set over `grid`.
std::function<bool(const CellIndex&)> MemberOf(const Grid& grid, const CellSet& set) {
  return [&grid, &set](const CellIndex& cell) { return set[grid.Id(cell)] != 0; };
}

// Memory L > 1: the same fixed points and choice over the nodes of the window abstraction; the
// J cells are judged by their start nodes.
SynthesisResult SynthesizeWithMemory(const Spec& spec, const SynthesisOptions& options, unsigned memory) {
  auto phase = [&](const char* name) {
    if (options.phase) options.phase(name);
  };
  if (options.method == Method::kRounding)
    throw std::invalid_argument("the rounding controller is memoryless (memory 1 only)");
  SynthesisResult result;
  result.threads = options.abstraction.threads;
  result.memory = memory;
  auto start = std::chrono::steady_clock::now();
  phase("abstraction");
  result.windows =
      BuildWindowAbstraction(spec, memory, kDenseNodeIndexBudget, options.abstraction.memory_budget, options.step_progress,
                             WindowGeometry::kFiltered, options.abstraction.threads);
  result.abstraction = std::move(result.windows.graph);
  result.abstraction_seconds = SecondsSince(start);
  result.abstraction_summary = result.abstraction.summary();

  start = std::chrono::steady_clock::now();
  phase("fixed points");
  result.h = result.windows.safe;
  result.fixpoint = Solve(result.abstraction, result.h, spec.objective, options.step_progress);
  result.fixpoint_seconds = SecondsSince(start);

  start = std::chrono::steady_clock::now();
  phase("controller");
  result.choice = ChooseController(result.abstraction, result.fixpoint, result.h, spec.objective, InputPreference(spec));
  result.memory_table = MakeMemoryTable(spec, result.windows, result.abstraction, result.fixpoint, result.choice);
  result.theory = Analyze(spec);
  result.controller_seconds = SecondsSince(start);

  const Grid k_grid(InnerCells(spec.K, spec.step, spec.offset));
  const CellRange h_cells = InnerCells(spec.H, spec.step, spec.offset);
  SetCounts& sets = result.sets;
  sets.k_cells = k_grid.size();
  for (std::uint32_t c = 0; c < k_grid.size(); ++c) sets.h_cells += h_cells.Contains(k_grid.Index(c));
  // Start nodes have their cells' grid ids.
  CountJCells(spec, k_grid.range(), MemberOf(k_grid, result.fixpoint.basin), MemberOf(k_grid, result.fixpoint.basin), sets);
  result.realizable = sets.j_cells_outside_basin == 0;
  result.table_covers_j = result.realizable;

  MemorySummary& m = result.memory_summary;
  const std::uint32_t nodes = result.windows.node_count();
  m.nodes = nodes;
  m.window_classes = result.windows.class_count();
  m.patterns = result.windows.patterns;
  m.filtered_patterns = result.windows.filtered_patterns;
  std::set<CellIndex> invariant_cells;
  for (std::uint32_t v = 0; v < nodes; ++v) {
    m.safe_nodes += result.h[v];
    m.basin_nodes += result.fixpoint.basin[v];
    if (result.fixpoint.invariant[v]) {
      ++m.invariant_nodes;
      invariant_cells.insert(result.windows.CurrentCell(v));
    }
  }
  m.invariant_cells = invariant_cells.size();
  result.invariant_cells = m.invariant_nodes;
  result.maximal_summary = Summarize(result.fixpoint.basin, result.choice);
  m.memory_basin.assign(result.fixpoint.basin.begin(), result.fixpoint.basin.begin() + result.windows.start_nodes);
  {  // the memoryless basin, for comparison
    const Abstraction cells = BuildAbstraction(spec, options.abstraction);
    m.memoryless_basin = Solve(cells, CellsOf(cells.grid(), h_cells), spec.objective).basin;
  }
  CountStartCells(m);
  {  // per window class of L cells, its basin node nearest the origin, numbered as in the table
    std::vector<std::pair<std::string, KnowledgeOffer>> offers;
    for (std::uint32_t v = 0, number = 0; v < nodes; ++v) {
      if (!result.fixpoint.basin[v]) continue;
      if (result.windows.cells(v) == memory)
        offers.push_back({std::to_string(result.windows.window_class[v]),
                          {SquaredCentreDistance(spec, result.windows.CurrentCell(v)), number}});
      ++number;
    }
    m.knowledge_nodes = KnowledgeNodes(offers);
  }
  if (options.certify) {
    phase("certificate");
    CertifyTable(spec, result);
  }
  return result;
}

}  // namespace

SynthesisResult Synthesize(const Spec& spec, const SynthesisOptions& options) {
  const unsigned memory = options.memory.value_or(spec.memory);
  if (memory > 1) return SynthesizeWithMemory(spec, options, memory);
  auto phase = [&](const char* name) {
    if (options.phase) options.phase(name);
  };
  SynthesisResult result;
  result.threads = options.abstraction.threads;
  auto start = std::chrono::steady_clock::now();
  phase("abstraction");
  result.abstraction = BuildAbstraction(spec, options.abstraction);
  result.abstraction_seconds = SecondsSince(start);
  result.abstraction_summary = result.abstraction.summary();
  const Grid grid = result.abstraction.grid();  // a copy: the abstraction may be released below

  start = std::chrono::steady_clock::now();
  phase("fixed points");
  result.h = CellsOf(grid, InnerCells(spec.H, spec.step, spec.offset));
  result.fixpoint = Solve(result.abstraction, result.h, spec.objective, options.step_progress);
  result.fixpoint_seconds = SecondsSince(start);

  start = std::chrono::steady_clock::now();
  phase("controller");
  result.choice = ChooseController(result.abstraction, result.fixpoint, result.h, spec.objective,
                                   InputPreference(spec));
  result.theory = Analyze(spec);
  result.method = options.method;
  if (options.method == Method::kRounding) {
    result.rounding = EvaluateFeedback(result.abstraction, result.h, spec.objective,
                                       RoundingInputs(spec, result.theory, grid));
    result.table = MakeTable(spec, result.abstraction, result.rounding->fixpoint, result.rounding->choice);
  } else {
    result.table = MakeTable(spec, result.abstraction, result.fixpoint, result.choice);
  }
  result.controller_seconds = SecondsSince(start);

  SetCounts& sets = result.sets;
  sets.k_cells = grid.size();
  for (std::uint8_t f : result.h) sets.h_cells += f;
  CountJCells(spec, grid.range(), MemberOf(grid, result.fixpoint.basin),
              MemberOf(grid, result.rounding ? result.rounding->fixpoint.basin : result.fixpoint.basin), sets);
  result.realizable = sets.j_cells_outside_basin == 0;
  result.table_covers_j = sets.j_cells_outside_table == 0;
  result.invariant_cells = static_cast<std::uint64_t>(std::count(result.fixpoint.invariant.begin(), result.fixpoint.invariant.end(), 1));
  result.maximal_summary = Summarize(result.fixpoint.basin, result.choice);
  if (result.rounding) result.rounding_summary = Summarize(result.rounding->fixpoint.basin, result.rounding->choice);
  if (!options.keep_engine_arrays) {
    auto release = [](auto& v) { v = std::decay_t<decltype(v)>(); };
    release(result.abstraction);
    release(result.fixpoint.rank);
    release(result.fixpoint.layer);
    release(result.choice.input);
    release(result.choice.steps);
    if (result.rounding) {
      release(result.rounding->fixpoint.rank);
      release(result.rounding->fixpoint.layer);
      release(result.rounding->choice.input);
      release(result.rounding->choice.steps);
    }
  }

  if (options.certify) {
    phase("certificate");
    CertifyTable(spec, result);
  }
  return result;
}

void CertifyTable(const Spec& spec, SynthesisResult& result, const StepProgress& progress, RankExchange* ranks) {
  const auto start = std::chrono::steady_clock::now();
  if (result.memory > 1)
    result.certificate = ranks ? DistributedCertifyMemory(spec, &result.memory_table, result.memory, *ranks, progress)
                               : CertifyMemory(spec, result.memory_table, result.memory, progress, result.threads);
  else
    result.certificate = ranks ? DistributedCertify(spec, &result.table, *ranks, progress) : Certify(spec, result.table, progress);
  result.certificate_checked = true;
  result.certify_seconds = SecondsSince(start);
}

}  // namespace qsc::synth
