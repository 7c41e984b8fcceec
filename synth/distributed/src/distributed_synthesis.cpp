#include "qsc/synth/distributed/distributed_synthesis.hpp"

#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <optional>
#include <string>

#include "qsc/synth/distributed/distributed_fixpoint.hpp"
#include "qsc/synth/games/controller.hpp"
#include "qsc/synth/model/memory_budget.hpp"
#include "qsc/synth/model/seconds_since.hpp"
#include "qsc/synth/ranks/table_words.hpp"
#include "qsc/synth/theory/theory.hpp"
#include "rank_parts.hpp"

namespace qsc::synth {

RankAbstraction BuildPart(const Spec& spec, const SlabPartition& partition, const AbstractionOptions& options,
                          RankExchange& exchange) {
  std::optional<RankAbstraction> part;
  std::string refusal;
  try {
    part.emplace(spec, partition, exchange.rank(), options);
  } catch (const BudgetExceeded& e) {
    const std::string reason = std::string(e.what()).substr(e.json_path().size() + 2);  // after "PATH: "
    refusal = "rank " + std::to_string(exchange.rank()) + " of " + std::to_string(exchange.ranks()) +
              " (its slab of K and the halo): " + reason;
  }
  ThrowIfAnyRankRefuses(refusal, "$.sets.K", exchange);
  return std::move(*part);
}

std::uint64_t PeakResidentBytes() {
  struct rusage usage {};
  ::getrusage(RUSAGE_SELF, &usage);
  return static_cast<std::uint64_t>(usage.ru_maxrss) * 1024;
}

namespace {

// The abstraction's counts over this rank's owned cells, summed over the ranks: BuildAbstraction's
// over the extended cells, less the halo's (the thinner part). The exact tests are this rank's.
AbstractionSummary OwnedSummary(const Abstraction& local, const CellSet& is_owned, RankExchange& exchange) {
  AbstractionSummary summary = local.summary();
  std::vector<std::array<std::uint64_t, 2>> halo(local.threads(), {0, 0});
  ParallelBlocks(local.cell_count(), local.threads(), [&](unsigned t, std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t c = begin; c < end; ++c) {
      if (is_owned[c]) continue;
      const Abstraction::CellView view = local.cell(c);
      for (std::uint32_t u = 0; u < local.input_count(); ++u) {
        const std::uint32_t successors = view.successor_count(u);
        halo[t][0] += successors;
        halo[t][1] += successors == 0;
      }
    }
  });
  for (const auto& [t, o] : halo) summary.transitions -= t, summary.out_pairs -= o;
  summary.transitions = exchange.Sum(summary.transitions);
  summary.out_pairs = exchange.Sum(summary.out_pairs);
  return summary;
}

// Rank 0's table from the gathered (global id, PackedChoice) pairs, in global id order, that is
// in cell order (the slabs interleave unless K is split along its first axis).
runtime::ControllerTable TableOfEntries(const Spec& spec, const CellRange& k, std::vector<std::uint64_t> entries) {
  std::vector<std::pair<std::uint64_t, std::uint64_t>> order(entries.size() / 2);
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = {entries[2 * i], entries[2 * i + 1]};
  std::vector<std::uint64_t>().swap(entries);
  if (!std::is_sorted(order.begin(), order.end())) std::sort(order.begin(), order.end());
  runtime::ControllerTable table;
  static_cast<runtime::TableHeader&>(table) = TableHeaderOf(spec);
  table.Reserve(order.size());
  CellIndex cell(k.lower.size());
  for (const auto& [id, packed] : order) {
    CellOfGlobalId(k, id, cell);
    const std::uint32_t steps = PackedSteps(packed);
    table.Add(cell, PackedInput(packed), steps != kUnreached ? std::optional<std::uint32_t>(steps) : std::nullopt);
  }
  return table;
}

// The basin's summary from its table (every basin cell has an entry).
BasinSummary SummaryOf(const runtime::ControllerTable& table) {
  BasinSummary basin;
  basin.cells = table.size();
  for (std::size_t i = 0; i < table.size(); ++i) {
    const auto steps = table.steps(i);
    basin.unbounded += !steps;
    if (steps) basin.max_steps = std::max(basin.max_steps, *steps);
  }
  return basin;
}

}  // namespace

SynthesisResult DistributedSynthesize(const Spec& spec, const SynthesisOptions& options, RankExchange& exchange,
                                      std::vector<RankFigures>* ranks) {
  if (const unsigned memory = options.memory.value_or(spec.memory); memory > 1)
    return DistributedSynthesizeWithMemory(spec, options, memory, exchange, ranks);
  auto phase = [&](const char* name) {
    if (options.phase) options.phase(name);
  };
  const bool root = exchange.rank() == 0;
  SynthesisResult result;
  const CellRange k = InnerCells(spec.K, spec.step, spec.offset);
  const SlabPartition partition = PartitionFor(spec, k, exchange.ranks());

  auto start = std::chrono::steady_clock::now();
  phase("abstraction");
  const RankAbstraction part = BuildPart(spec, partition, options.abstraction, exchange);
  const Abstraction& local = part.local();
  result.abstraction_seconds = SecondsSince(start);

  start = std::chrono::steady_clock::now();
  phase("fixed points");
  const CellSet h = CellsOf(local.grid(), InnerCells(spec.H, spec.step, spec.offset));
  ExchangeCounts exchanged;
  const FixpointResult fixpoint = DistributedSolve(part, h, spec.objective, exchange, options.step_progress, &exchanged);
  result.fixpoint.outer_iterations = fixpoint.outer_iterations;
  result.fixpoint_seconds = SecondsSince(start);

  start = std::chrono::steady_clock::now();
  phase("controller");
  // Successors in the halo carry their owners' ranks, layers and sets: the choice of an owned
  // cell is the single-process one.
  const ControllerChoice choice = ChooseController(local, fixpoint, h, spec.objective, InputPreference(spec));
  // With --method rounding the table is the rounding feedback's, on its own basin (inside the
  // maximal one), solved on the ranks like the maximal game.
  std::optional<FixedFeedback> rounding;
  if (options.method == Method::kRounding) {
    const std::vector<std::uint32_t> inputs = RoundingInputs(spec, Analyze(spec), local.grid());
    const RankAbstraction loop = part.WithLocal(FeedbackLoop(local, inputs));
    rounding.emplace();
    rounding->fixpoint = DistributedSolve(loop, h, spec.objective, exchange);
    rounding->choice = FeedbackChoice(loop.local(), rounding->fixpoint, h, spec.objective, inputs);
  }
  const FixpointResult& tabled = rounding ? rounding->fixpoint : fixpoint;
  const ControllerChoice& tabled_choice = rounding ? rounding->choice : choice;
  std::vector<std::uint64_t> entries;  // (global id, PackedChoice) per owned cell of the table
  std::vector<std::uint64_t> maximal_only_j;  // owned J cells in the maximal basin, not in the table
  const CellRange j = OuterCells(spec.J, spec.step, spec.offset);
  BasinSummary maximal;
  std::uint64_t owned = 0, h_cells = 0, invariant = 0;
  CellSet is_owned(local.cell_count(), 0);
  part.ForEachOwned([&](std::uint32_t c, std::uint64_t global) {
    is_owned[c] = 1;
    ++owned;
    h_cells += h[c];
    invariant += fixpoint.invariant[c];
    if (fixpoint.basin[c]) {
      ++maximal.cells;
      maximal.unbounded += choice.steps[c] == kUnreached;
      if (choice.steps[c] != kUnreached) maximal.max_steps = std::max(maximal.max_steps, choice.steps[c]);
      if (!tabled.basin[c] && j.Contains(local.grid().Index(c))) maximal_only_j.push_back(global);
    }
    if (tabled.basin[c]) entries.insert(entries.end(), {global, PackedChoice(tabled_choice.input[c], tabled_choice.steps[c])});
  });
  maximal.cells = exchange.Sum(maximal.cells);
  maximal.unbounded = exchange.Sum(maximal.unbounded);
  std::vector<std::uint64_t> outside_table = GatherOnRankZero(std::move(maximal_only_j), exchange);
  SetCounts& sets = result.sets;
  sets.h_cells = exchange.Sum(h_cells);
  result.invariant_cells = exchange.Sum(invariant);
  result.abstraction_summary = OwnedSummary(local, is_owned, exchange);
  const std::uint64_t owned_pairs = exchange.Sum(owned * local.input_count());
  std::vector<std::uint64_t> table = GatherOnRankZero(std::move(entries), exchange);
  const std::vector<std::uint64_t> figures =
      GatherOnRankZero({owned, local.cell_count(), exchanged.exchanges, exchanged.cells_sent, exchanged.cells_received,
                        PeakResidentBytes(), result.abstraction_summary.exact_tests, maximal.max_steps},
                       exchange);
  if (!root) return SynthesisResult{};
  constexpr std::size_t kFigures = 8;
  // Each rank computes the patterns of the residues its cells meet: the largest count stands for
  // the single process's (equal on the shipped specs); explicit pairs are counted where owned.
  std::uint64_t most_patterns = 0;
  for (std::size_t r = 0; r + kFigures <= figures.size(); r += kFigures) {
    most_patterns = std::max(most_patterns, figures[r + 6]);
    maximal.max_steps = std::max(maximal.max_steps, static_cast<std::uint32_t>(figures[r + 7]));
  }
  result.abstraction_summary.exact_tests = result.abstraction_summary.patterned ? most_patterns : owned_pairs;

  if (ranks)
    for (std::size_t r = 0; r + kFigures <= figures.size(); r += kFigures)
      ranks->push_back({figures[r], figures[r + 1], {figures[r + 2], figures[r + 3], figures[r + 4]}, figures[r + 5]});
  sets.k_cells = k.Count().get_ui();
  result.abstraction_summary.cells = sets.k_cells;
  result.table = TableOfEntries(spec, k, std::move(table));
  result.maximal_summary = maximal;
  if (rounding) {
    result.rounding.emplace();  // its arrays stay empty, as the maximal game's
    result.rounding_summary = SummaryOf(result.table);
  }
  // The table's domain is its basin; the maximal basin adds the J cells gathered.
  std::sort(outside_table.begin(), outside_table.end());
  const auto in_table = [&](const CellIndex& cell) { return result.table.Find(cell) != runtime::ControllerTable::kNotFound; };
  const auto in_basin = [&](const CellIndex& cell) {
    return in_table(cell) || std::binary_search(outside_table.begin(), outside_table.end(), GlobalIdOf(k, cell.data()));
  };
  CountJCells(spec, k, in_basin, in_table, sets);
  result.realizable = sets.j_cells_outside_basin == 0;
  result.table_covers_j = sets.j_cells_outside_table == 0;
  result.theory = Analyze(spec);
  result.method = options.method;
  result.controller_seconds = SecondsSince(start);
  return result;
}

}  // namespace qsc::synth
