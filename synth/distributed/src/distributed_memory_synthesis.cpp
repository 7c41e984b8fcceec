// Memory L > 1 on the ranks: the nodes found together (rank_window_abstraction.hpp), the fixed
// points over them, each rank's choice for its own nodes; rank 0 gathers the basin nodes and
// builds the machine table, numbered as the single process numbers it.

#include <algorithm>
#include <chrono>
#include <optional>
#include <string>

#include "qsc/synth/distributed/distributed_fixpoint.hpp"
#include "qsc/synth/distributed/rank_window_abstraction.hpp"
#include "qsc/synth/games/controller.hpp"
#include "qsc/synth/memory/memory_controller.hpp"
#include "qsc/synth/model/seconds_since.hpp"
#include "qsc/synth/pipeline/memory_summary.hpp"
#include "qsc/synth/ranks/table_words.hpp"
#include "qsc/synth/theory/theory.hpp"
#include "rank_parts.hpp"

namespace qsc::synth {
namespace {

// Per owned basin node: global id, packed choice, window length and words, then the next nodes
// under its input as (global id, current cell's K id) pairs, their count first.
std::vector<std::uint64_t> BasinNodeWords(const RankWindowAbstraction& part, const FixpointResult& fixpoint,
                                          const ControllerChoice& choice) {
  std::vector<std::uint64_t> words;
  for (std::uint32_t v = 0; v < part.node_count(); ++v) {
    if (!part.owned[v] || !fixpoint.basin[v]) continue;
    const Window window = part.WindowOf(v);
    words.insert(words.end(), {part.global[v], PackedChoice(choice.input[v], choice.steps[v]), window.size()});
    words.insert(words.end(), window.begin(), window.end());
    const std::size_t count_at = words.size();
    words.push_back(0);
    if (choice.input[v] >= 0)
      part.graph.cell(v).ForEachSuccessor(static_cast<std::uint32_t>(choice.input[v]), [&](std::uint32_t t) {
        words.insert(words.end(), {part.global[t], part.cell[t]});
        ++words[count_at];
      });
  }
  return words;
}

// Rank 0's table from the gathered basin nodes: in global id order, next nodes renumbered among them.
// `globals` gets the table nodes' global ids.
runtime::MemoryTable TableOfNodes(const Spec& spec, unsigned memory, const CellRange& k, const std::vector<std::uint64_t>& words,
                                  std::vector<std::uint64_t>& globals) {
  struct At {
    std::uint64_t global, at;
  };
  std::vector<At> nodes;
  for (std::size_t at = 0; at < words.size();) {
    nodes.push_back({words[at], at});
    at += 3 + words[at + 2];
    at += 1 + 2 * words[at];
  }
  std::sort(nodes.begin(), nodes.end(), [](const At& a, const At& b) { return a.global < b.global; });
  auto number_of = [&](std::uint64_t global) {
    const auto it = std::lower_bound(nodes.begin(), nodes.end(), global, [](const At& a, std::uint64_t g) { return a.global < g; });
    return it != nodes.end() && it->global == global ? static_cast<std::uint32_t>(it - nodes.begin()) : runtime::MemoryTable::kNone;
  };
  runtime::MemoryTable table;
  static_cast<runtime::TableHeader&>(table) = TableHeaderOf(spec);
  table.memory = memory;
  const std::size_t n = spec.n();
  CellIndex cell(n);
  for (const At& node : nodes) {
    std::size_t at = node.at;
    runtime::MemoryNode m;
    m.input = PackedInput(words[at + 1]);
    if (const std::uint32_t steps = PackedSteps(words[at + 1]); steps != kUnreached) m.steps = steps;
    const std::size_t length = words[at + 2];
    at += 3;
    SetNodeWindow(m, {reinterpret_cast<const std::int64_t*>(words.data() + at), length}, n);
    at += length;
    const std::uint64_t next = words[at++];
    for (std::uint64_t e = 0; e < next; ++e, at += 2) {
      CellOfGlobalId(k, words[at + 1], cell);
      m.next.emplace_back(cell, number_of(words[at]));
    }
    std::sort(m.next.begin(), m.next.end());
    table.nodes.push_back(std::move(m));
  }
  table.Index();
  for (const At& node : nodes) globals.push_back(node.global);
  return table;
}

// Per window class of L cells, this rank's owned basin node nearest the origin (then the first):
// its global id and the class's key, for rank 0 to choose among the ranks' (KnowledgeNodes).
std::vector<std::uint64_t> KnowledgeOffers(const Spec& spec, const Grid& k_grid, const RankWindowAbstraction& part,
                                           const FixpointResult& fixpoint) {
  std::vector<std::optional<std::pair<Rational, std::uint32_t>>> nearest(part.class_length.size());
  for (std::uint32_t v = 0; v < part.node_count(); ++v) {
    const std::uint32_t klass = part.window_class[v];
    if (!part.owned[v] || !fixpoint.basin[v] || part.class_length[klass] != part.memory) continue;
    const Rational distance = SquaredCentreDistance(spec, k_grid.Index(static_cast<std::uint32_t>(part.cell[v])));
    const std::pair<Rational, std::uint32_t> offer{distance, part.global[v]};
    if (!nearest[klass] || offer < *nearest[klass]) nearest[klass] = offer;
  }
  std::vector<std::uint64_t> words;
  for (std::uint32_t klass = 0; klass < nearest.size(); ++klass)
    if (nearest[klass]) {
      words.push_back(nearest[klass]->second);
      PackText(part.class_keys[klass], words);
    }
  return words;
}

// The owned nodes' counts, summed over the ranks (but `owned_here`, this rank's).
struct NodeCounts {
  std::uint64_t owned_here = 0, safe = 0, invariant = 0, invariant_cells = 0, transitions = 0, out_pairs = 0;
};
NodeCounts SumNodeCounts(const RankWindowAbstraction& part, const FixpointResult& fixpoint, RankExchange& exchange) {
  NodeCounts c;
  std::vector<std::uint64_t> invariant_at;  // K ids of owned invariant nodes' cells
  for (std::uint32_t v = 0; v < part.node_count(); ++v) {
    if (!part.owned[v]) continue;
    ++c.owned_here;
    c.safe += part.safe[v];
    if (fixpoint.invariant[v]) ++c.invariant, invariant_at.push_back(part.cell[v]);
    const Abstraction::CellView view = part.graph.cell(v);
    for (std::uint32_t u = 0; u < part.graph.input_count(); ++u) {
      c.transitions += view.successor_count(u);
      c.out_pairs += view.out(u);
    }
  }
  std::sort(invariant_at.begin(), invariant_at.end());
  c.invariant_cells = static_cast<std::uint64_t>(std::unique(invariant_at.begin(), invariant_at.end()) - invariant_at.begin());
  c.safe = exchange.Sum(c.safe);
  c.invariant = exchange.Sum(c.invariant);
  c.invariant_cells = exchange.Sum(c.invariant_cells);  // a cell's nodes are all its owner's
  c.transitions = exchange.Sum(c.transitions);
  c.out_pairs = exchange.Sum(c.out_pairs);
  return c;
}

// The memoryless basin for the report's comparison, solved on the slabs: its cells' K ids on
// rank 0 (nothing on the others); `h_cells` gets H's cells in K.
std::vector<std::uint64_t> GatherMemorylessBasin(const Spec& spec, const RankAbstraction& cells, RankExchange& exchange,
                                                 std::uint64_t& h_cells) {
  const CellSet h = CellsOf(cells.local().grid(), InnerCells(spec.H, spec.step, spec.offset));
  const FixpointResult memoryless = DistributedSolve(cells, h, spec.objective, exchange);
  std::vector<std::uint64_t> basin;
  std::uint64_t owned_h = 0;
  cells.ForEachOwned([&](std::uint32_t c, std::uint64_t global) {
    owned_h += h[c];
    if (memoryless.basin[c]) basin.push_back(global);
  });
  h_cells = exchange.Sum(owned_h);
  return GatherOnRankZero(std::move(basin), exchange);
}

}  // namespace

SynthesisResult DistributedSynthesizeWithMemory(const Spec& spec, const SynthesisOptions& options, unsigned memory,
                                                RankExchange& exchange, std::vector<RankFigures>* ranks) {
  auto phase = [&](const char* name) {
    if (options.phase) options.phase(name);
  };
  if (options.method == Method::kRounding)
    throw std::invalid_argument("the rounding controller is memoryless (memory 1 only)");
  const bool root = exchange.rank() == 0;
  SynthesisResult result;
  result.memory = memory;
  const CellRange k = InnerCells(spec.K, spec.step, spec.offset);
  const SlabPartition partition = PartitionFor(spec, k, exchange.ranks());

  auto start = std::chrono::steady_clock::now();
  phase("abstraction");
  const RankAbstraction cells = BuildPart(spec, partition, options.abstraction, exchange);
  const RankWindowAbstraction part =
      BuildRankWindowAbstraction(spec, memory, cells, exchange, options.abstraction.memory_budget, options.step_progress);
  result.abstraction_seconds = SecondsSince(start);

  start = std::chrono::steady_clock::now();
  phase("fixed points");
  ExchangeCounts exchanged;
  const FixpointResult fixpoint = DistributedSolve(part, spec.objective, exchange, options.step_progress, &exchanged);
  result.fixpoint.outer_iterations = fixpoint.outer_iterations;
  result.fixpoint_seconds = SecondsSince(start);

  start = std::chrono::steady_clock::now();
  phase("controller");
  const ControllerChoice choice = ChooseController(part.graph, fixpoint, part.safe, spec.objective, InputPreference(spec));
  std::vector<std::uint64_t> table_words = GatherOnRankZero(BasinNodeWords(part, fixpoint, choice), exchange);
  const Grid k_grid(k);
  std::vector<std::uint64_t> offers = GatherOnRankZero(KnowledgeOffers(spec, k_grid, part, fixpoint), exchange);
  MemorySummary& m = result.memory_summary;
  const NodeCounts counts = SumNodeCounts(part, fixpoint, exchange);
  m.safe_nodes = counts.safe;
  m.invariant_nodes = counts.invariant;
  m.invariant_cells = counts.invariant_cells;
  std::uint64_t h_cells = 0;
  std::vector<std::uint64_t> memoryless_basin = GatherMemorylessBasin(spec, cells, exchange, h_cells);
  const std::vector<std::uint64_t> figures = GatherOnRankZero(
      {counts.owned_here, part.node_count(), exchanged.exchanges, exchanged.cells_sent, exchanged.cells_received, PeakResidentBytes()},
      exchange);
  if (!root) return SynthesisResult{};
  if (ranks)
    for (std::size_t r = 0; r + 6 <= figures.size(); r += 6)
      ranks->push_back({figures[r], figures[r + 1], {figures[r + 2], figures[r + 3], figures[r + 4]}, figures[r + 5]});

  std::vector<std::uint64_t> globals;
  result.memory_table = TableOfNodes(spec, memory, k, table_words, globals);
  std::vector<std::uint64_t>().swap(table_words);
  m.nodes = part.nodes;
  m.window_classes = part.window_classes;
  m.patterns = part.patterns;
  m.basin_nodes = result.memory_table.nodes.size();
  m.memory_basin.assign(k_grid.size(), 0);
  BasinSummary& maximal = result.maximal_summary;
  for (const runtime::MemoryNode& node : result.memory_table.nodes) {
    if (node.inputs.empty()) m.memory_basin[k_grid.Id(node.cells)] = 1;
    maximal.unbounded += !node.steps;
    if (node.steps) maximal.max_steps = std::max(maximal.max_steps, *node.steps);
  }
  maximal.cells = m.basin_nodes;
  m.memoryless_basin.assign(k_grid.size(), 0);
  for (std::uint64_t id : memoryless_basin) m.memoryless_basin[id] = 1;
  CountStartCells(m);
  std::vector<std::pair<std::string, KnowledgeOffer>> knowledge;
  for (std::size_t at = 0; at < offers.size();) {
    const std::uint64_t global = offers[at++];
    const auto number = static_cast<std::uint32_t>(std::lower_bound(globals.begin(), globals.end(), global) - globals.begin());
    const runtime::MemoryNode& node = result.memory_table.nodes[number];
    const CellIndex current(node.cells.end() - static_cast<std::ptrdiff_t>(spec.n()), node.cells.end());
    knowledge.push_back({UnpackText(offers, at), {SquaredCentreDistance(spec, current), number}});
  }
  m.knowledge_nodes = KnowledgeNodes(knowledge);
  result.invariant_cells = m.invariant_nodes;

  AbstractionSummary& summary = result.abstraction_summary;
  summary = part.graph.summary();
  summary.cells = m.nodes;
  summary.transitions = counts.transitions;
  summary.out_pairs = counts.out_pairs;
  summary.exact_tests = m.nodes * spec.inputs.size();  // an explicit graph: every pair is its own
  SetCounts& sets = result.sets;
  sets.k_cells = k_grid.size();
  sets.h_cells = h_cells;
  const auto in_basin = [&](const CellIndex& cell) { return m.memory_basin[k_grid.Id(cell)] != 0; };
  CountJCells(spec, k, in_basin, in_basin, sets);
  result.realizable = sets.j_cells_outside_basin == 0;
  result.table_covers_j = result.realizable;
  result.theory = Analyze(spec);
  result.controller_seconds = SecondsSince(start);
  return result;
}

}  // namespace qsc::synth
