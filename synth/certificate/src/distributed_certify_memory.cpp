// The memory certificate over the ranks, as DistributedCertify is the memoryless one's: rank 0
// checks the table's shape (every window well formed and unique) and J's coverage and deals the
// nodes out by the slab of their current cell, each with the nodes its next entries point at;
// every rank checks its own nodes (their images, next entries and Safe flags: the exact LPs) and
// each one's claim against its next nodes' claims; rank 0 then analyses the nodes claiming no
// bound. The argument of distributed_certify.cpp holds with nodes for cells and the Safe nodes
// for H.

#include <algorithm>
#include <chrono>
#include <unordered_map>

#include "memory_node_checks.hpp"
#include "qsc/synth/certificate/distributed_certify.hpp"
#include "qsc/synth/model/seconds_since.hpp"
#include "qsc/synth/model/table_header.hpp"
#include "rank_checks.hpp"

namespace qsc::synth {
namespace {

using namespace certificate;
using runtime::MemoryNode;
using runtime::MemoryTable;

std::uint32_t RawSteps(const MemoryNode& node) { return node.steps.value_or(kNoBound); }

// A node as words: its number in the table, whether the receiver checks it, its input and raw
// steps, its window, and (for a checked node) its next entries with their nodes' numbers.
void AppendNode(const MemoryNode& node, std::uint64_t number, bool checked, std::vector<std::uint64_t>& words) {
  words.insert(words.end(), {number, checked, static_cast<std::uint64_t>(static_cast<std::int64_t>(node.input)),
                             RawSteps(node), node.cells.size()});
  for (std::int64_t x : node.cells) words.push_back(static_cast<std::uint64_t>(x));
  words.push_back(node.inputs.size());
  for (std::int32_t u : node.inputs) words.push_back(static_cast<std::uint64_t>(static_cast<std::int64_t>(u)));
  words.push_back(checked ? node.next.size() : 0);
  if (checked)
    for (const auto& [cell, target] : node.next) {
      for (std::int64_t x : cell) words.push_back(static_cast<std::uint64_t>(x));
      words.push_back(target);
    }
}

// This rank's part of the table: its own nodes first (in table order), then the other nodes
// their next entries point at, the next entries renumbered into the part; `numbers` gets every
// part node's number in the table.
MemoryTable PartOf(const Spec& spec, unsigned memory, const std::vector<std::uint64_t>& words, std::uint32_t& checked,
                   std::vector<std::uint64_t>& numbers) {
  const std::size_t n = spec.n();
  std::vector<MemoryNode> own, others;
  std::vector<std::uint64_t> own_numbers, other_numbers;
  for (std::size_t at = 0; at < words.size();) {
    const std::uint64_t number = words[at];
    const bool is_own = words[at + 1] != 0;
    MemoryNode node;
    node.input = static_cast<std::int32_t>(static_cast<std::int64_t>(words[at + 2]));
    if (words[at + 3] != kNoBound) node.steps = static_cast<std::uint32_t>(words[at + 3]);
    at += 4;
    for (std::uint64_t k = words[at++]; k > 0; --k) node.cells.push_back(static_cast<std::int64_t>(words[at++]));
    for (std::uint64_t k = words[at++]; k > 0; --k)
      node.inputs.push_back(static_cast<std::int32_t>(static_cast<std::int64_t>(words[at++])));
    for (std::uint64_t k = words[at++]; k > 0; --k) {
      std::vector<std::int64_t> cell(n);
      for (std::size_t i = 0; i < n; ++i) cell[i] = static_cast<std::int64_t>(words[at++]);
      node.next.emplace_back(std::move(cell), static_cast<std::uint32_t>(words[at++]));
    }
    (is_own ? own : others).push_back(std::move(node));
    (is_own ? own_numbers : other_numbers).push_back(number);
  }
  MemoryTable part;
  static_cast<runtime::TableHeader&>(part) = TableHeaderOf(spec);
  part.memory = memory;
  checked = static_cast<std::uint32_t>(own.size());
  numbers = std::move(own_numbers);
  numbers.insert(numbers.end(), other_numbers.begin(), other_numbers.end());
  part.nodes = std::move(own);
  part.nodes.insert(part.nodes.end(), std::make_move_iterator(others.begin()), std::make_move_iterator(others.end()));
  std::unordered_map<std::uint64_t, std::uint32_t> local;
  for (std::uint32_t v = 0; v < numbers.size(); ++v) local.emplace(numbers[v], v);
  for (MemoryNode& node : part.nodes)
    for (auto& [cell, target] : node.next) target = local.at(target);
  return part;
}

// Rank 0: every next entry has a cell of n coordinates and points at a node of the table (the
// words dealt out rely on both; the parts hold only those nodes).
Check CheckTargetsExist(const MemoryTable& table, const MemoryNodeChecks& whole, std::size_t n) {
  for (std::uint32_t v = 0; v < table.nodes.size(); ++v)
    for (const auto& [cell, target] : table.nodes[v].next)
      if (cell.size() != n)
        return Failure{"node " + whole.Name(v) + " has a next entry whose cell has the wrong dimension", whole.Current(v)};
      else if (target >= table.nodes.size())
        return Failure{"node " + whole.Name(v) + " with input " + std::to_string(table.nodes[v].input) +
                           ": the next entry for cell " + CellText(cell) + " points at node #" + std::to_string(target) +
                           ", which does not exist",
                       whole.Current(v)};
  return std::nullopt;
}

// Rank 0 deals every node to the owner of its current cell, with the nodes it points at.
std::vector<std::uint64_t> DealNodes(const MemoryTable* table, const Ownership& owners, std::size_t n, RankExchange& exchange) {
  std::vector<std::vector<std::uint64_t>> dealt(exchange.ranks());
  if (table) {
    auto owner_of = [&](const MemoryNode& node) { return owners.Owner(node.cells.data() + node.cells.size() - n); };
    std::vector<std::vector<std::uint32_t>> pointed_at(exchange.ranks());  // nodes of other slabs
    for (std::uint32_t v = 0; v < table->nodes.size(); ++v) {
      const MemoryNode& node = table->nodes[v];
      const unsigned owner = owner_of(node);
      AppendNode(node, v, true, dealt[owner]);
      for (const auto& [cell, target] : node.next)
        if (owner_of(table->nodes[target]) != owner) pointed_at[owner].push_back(target);
    }
    for (unsigned owner = 0; owner < exchange.ranks(); ++owner) {  // once each
      std::vector<std::uint32_t>& targets = pointed_at[owner];
      std::sort(targets.begin(), targets.end());
      targets.erase(std::unique(targets.begin(), targets.end()), targets.end());
      for (std::uint32_t target : targets) AppendNode(table->nodes[target], target, false, dealt[owner]);
    }
  }
  std::vector<std::uint64_t> mine = exchange.rank() == 0 ? std::move(dealt[0]) : std::vector<std::uint64_t>();
  std::vector<std::uint64_t> received = exchange.Exchange(dealt);
  if (exchange.rank() != 0) mine = std::move(received);
  return mine;
}

}  // namespace

Certificate DistributedCertifyMemory(const Spec& spec, const MemoryTable* table, unsigned memory, RankExchange& exchange,
                                     const StepProgress& progress) {
  const auto start = std::chrono::steady_clock::now();
  const bool root = exchange.rank() == 0;
  const std::size_t n = spec.n();
  Certificate result;
  result.arithmetic = "gmp";
  auto finish = [&](const Failure& failure) {
    if (!root) return Certificate{};
    Conclude(result, failure, std::nullopt, "start node");
    result.seconds = SecondsSince(start);
    return result;
  };
  // Rank 0's view of the whole table (its shape, J's coverage, the names of its nodes).
  Certificate whole_counts;
  std::optional<MemoryNodeChecks> whole;
  Check shape;
  if (root) {
    result.entries = table->nodes.size();
    whole.emplace(spec, *table, memory, StepProgress{}, whole_counts);
    shape = whole->Shape();
    if (!shape) shape = CheckTargetsExist(*table, *whole, n);
  }
  if (Check failed = Agree(shape, exchange)) return finish(*failed);

  const CellRanges ranges(spec);
  const Ownership owners(ranges, exchange.ranks());
  std::uint32_t checked = 0;
  std::vector<std::uint64_t> numbers;
  const MemoryTable part = PartOf(spec, memory, DealNodes(root ? table : nullptr, owners, n, exchange), checked, numbers);
  MemoryNodeChecks checks(spec, part, memory, root ? progress : StepProgress{}, result);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  Check own = checks.Shape();  // the part's windows are the table's: this indexes them
  if (!own) own = checks.Nodes(checked, edges);
  if (Check failed = Agree(own, exchange)) return finish(*failed);

  // Each node's claim against its next nodes' (edges, in node order: none for a Safe reach node).
  const bool reach = spec.objective == Objective::kReach;
  const ClaimSubject subject{"node", "the Safe nodes"};
  std::vector<std::uint64_t> unbounded_part;
  std::optional<std::uint32_t> most;
  Check contradicted;
  std::size_t at = 0;
  for (std::uint32_t v = 0; v < checked && !contradicted; ++v) {
    const std::uint32_t claim = RawSteps(part.nodes[v]);
    if (claim != kNoBound) most = std::max(most.value_or(0), claim);
    SuccessorClaims successors;
    for (; at < edges.size() && edges[at].first == v; ++at) {
      const std::uint32_t t = edges[at].second;
      successors.Add(RawSteps(part.nodes[t]), numbers[t], [&] { return "node " + checks.Name(t); });
    }
    const bool safe = checks.safe()[v] != 0;
    if (const auto why = ClaimContradiction(claim, safe, reach, successors, subject)) {
      contradicted = Failure{"node " + checks.Name(v) + " claims steps " + ClaimText(claim) + *why, checks.Current(v)};
    } else if (claim == kNoBound) {
      ++result.unbounded_entries;
      unbounded_part.insert(unbounded_part.end(), {numbers[v], safe, successors.largest == 0, successors.null_ids.size()});
      unbounded_part.insert(unbounded_part.end(), successors.null_ids.begin(), successors.null_ids.end());
    }
  }
  if (Check failed = Agree(contradicted, exchange)) return finish(*failed);

  result.transitions = exchange.Sum(result.transitions);
  result.candidates = exchange.Sum(result.candidates);
  result.linear_programs = exchange.Sum(result.linear_programs);
  result.guided_programs = exchange.Sum(result.guided_programs);
  result.projected_decisions = exchange.Sum(result.projected_decisions);
  result.unbounded_entries = exchange.Sum(result.unbounded_entries);
  std::vector<std::uint64_t> figures = GatherOnRankZero({most.has_value(), most.value_or(0)}, exchange);
  unbounded_part = GatherOnRankZero(std::move(unbounded_part), exchange);
  if (!root) return Certificate{};
  for (std::size_t r = 0; r + 1 < figures.size(); r += 2)
    if (figures[r]) result.max_steps = std::max(result.max_steps.value_or(0), static_cast<std::uint32_t>(figures[r + 1]));
  whole->CountJCoverage();
  result.j_cells = whole_counts.j_cells;
  result.j_cells_uncovered = whole_counts.j_cells_uncovered;
  if (Check failed = CheckUnboundedPart(
          unbounded_part, [&](std::uint64_t v) { return "node " + whole->Name(static_cast<std::uint32_t>(v)); },
          [&](std::uint64_t v) { return whole->Current(static_cast<std::uint32_t>(v)); }, "the Safe nodes"))
    return finish(*failed);
  Conclude(result, std::nullopt, whole->first_uncovered(), "start node");
  result.seconds = SecondsSince(start);
  return result;
}

}  // namespace qsc::synth
