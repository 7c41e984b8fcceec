#pragma once
// Memory controller tables built from the independent reference (memory_reference.hpp), for tests
// of the runtime's memory tables: written from the reference's windows, successors and flags only,
// without the engine's memory synthesis.
//
// Per basin node an input whose successors all lie in the basin, the one that gets closest to the
// target (the invariant set; reach: the safe nodes) — the least worst-case rank, rank 0 the target
// —, so that every chosen successor outside the target has a smaller rank; steps by a plain
// longest-path recursion over the chosen successors (0 on the target), and `next` from them.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <stdexcept>
#include <utility>
#include <vector>

#include "memory_reference.hpp"
#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/synth/model/spec.hpp"
#include "qsc/synth/model/table_header.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"
#include "table_expectations.hpp"
#include "test_support.hpp"

namespace qsc::synth::testing {

/// The last cell of a flattened window (c_1, u_1, ..., c_l).
inline std::vector<std::int64_t> LastCell(const WindowKey& key, std::size_t n) {
  return std::vector<std::int64_t>(key.end() - static_cast<std::ptrdiff_t>(n), key.end());
}

/// memory_scalar with a reach objective: its target nodes need no input (-1).
inline Spec MemoryScalarReach() {
  return ParseSpec(R"({"qsc": 1, "name": "memory_scalar_reach", "system": {"A": [[2]], "B": [[1]]},
    "input": {"uniform": {"step": [0.5], "lower": [-3], "upper": [3]}}, "output": {"step": [1]},
    "sets": {"K": {"hypercube": 2.5}, "H": {"hypercube": 1}, "J": {"hypercube": 0.5}},
    "synthesis": {"memory": 2, "objective": "reach"}})");
}

/// A hand-made table on memory_scalar's grid: start nodes for cells -1, 0, 1, a two-cell window
/// (0, u 6, 1) and one node without a step bound.
inline runtime::MemoryTable HandMemoryTable() {
  runtime::MemoryTable table;
  static_cast<runtime::TableHeader&>(table) = TableHeaderOf(ReadSpec(std::string(QSC_SOURCE_DIR) + "/specs/memory_scalar.json"));
  table.memory = 2;
  table.nodes = {
      {{0}, {}, 6, 0, {{{-1}, 1}, {{0}, 0}, {{1}, 3}}},  // 0: start of cell 0
      {{-1}, {}, 8, 2, {{{0}, 0}}},                      // 1: start of cell -1
      {{1}, {}, 4, std::nullopt, {{{0}, 0}}},            // 2: start of cell 1
      {{0, 1}, {6}, -1, 1, {}},                          // 3: window (0, 6, 1)
  };
  if (!table.Index()) throw std::logic_error("hand table: two start nodes for one cell");
  return table;
}

/// A memory table from the reference at `memory`: the basin nodes, each with its chosen input.
inline runtime::MemoryTable ReferenceMemoryTable(const Spec& spec, unsigned memory) {
  const MemoryReference ref = ReferenceMemory(spec, memory);
  const std::size_t n = spec.n();
  const std::uint32_t inputs = static_cast<std::uint32_t>(spec.inputs.size());
  const bool reach = spec.objective == Objective::kReach;
  std::vector<WindowKey> keys;
  std::map<WindowKey, std::uint32_t> id;
  std::vector<bool> target;
  for (const auto& [key, facts] : ref.windows) {
    if (!facts.basin) continue;
    id.emplace(key, static_cast<std::uint32_t>(keys.size()));
    keys.push_back(key);
    target.push_back(reach ? facts.safe : facts.invariant);
  }
  const std::size_t count = keys.size();
  constexpr std::uint32_t kInf = std::numeric_limits<std::uint32_t>::max();
  auto successors = [&](std::uint32_t v, std::uint32_t u) -> const std::vector<WindowKey>* {
    const auto it = ref.successors.find({keys[v], u});
    return it == ref.successors.end() ? nullptr : &it->second;  // absent: an out pair
  };
  // Ranks: 0 on the target; else 1 + the least, over inputs, of the largest successor rank.
  std::vector<std::uint32_t> rank(count, kInf);
  std::vector<std::int32_t> choice(count, -1);
  for (std::size_t v = 0; v < count; ++v)
    if (target[v]) rank[v] = 0;
  // On the target: reach needs no input there; otherwise an input staying in the target.
  for (std::uint32_t v = 0; v < count; ++v) {
    if (!target[v] || reach) continue;
    for (std::uint32_t u = 0; u < inputs && choice[v] < 0; ++u) {
      const auto* succ = successors(v, u);
      if (succ == nullptr) continue;
      bool all = true;
      for (const WindowKey& t : *succ) all = all && id.count(t) && target[id.at(t)];
      if (all) choice[v] = static_cast<std::int32_t>(u);
    }
    if (choice[v] < 0) throw std::logic_error("builder: an invariant node without an input staying invariant");
  }
  for (bool changed = true; changed;) {
    changed = false;
    for (std::uint32_t v = 0; v < count; ++v) {
      if (target[v]) continue;
      for (std::uint32_t u = 0; u < inputs; ++u) {
        const auto* succ = successors(v, u);
        if (succ == nullptr) continue;
        std::uint32_t worst = 0;
        for (const WindowKey& t : *succ) worst = std::max(worst, id.count(t) ? rank[id.at(t)] : kInf);
        if (worst != kInf && worst + 1 < rank[v]) {
          rank[v] = worst + 1;
          choice[v] = static_cast<std::int32_t>(u);
          changed = true;
        }
      }
    }
  }
  for (std::size_t v = 0; v < count; ++v)
    if (rank[v] == kInf) throw std::logic_error("builder: a basin node that never reaches the target");
  // Steps: the longest path over the chosen successors down to the target.
  std::vector<std::optional<std::uint32_t>> steps(count);
  std::function<std::uint32_t(std::uint32_t)> longest = [&](std::uint32_t v) -> std::uint32_t {
    if (steps[v]) return *steps[v];
    std::uint32_t s = 0;
    if (!target[v])
      for (const WindowKey& t : *successors(v, static_cast<std::uint32_t>(choice[v]))) s = std::max(s, 1 + longest(id.at(t)));
    steps[v] = s;
    return s;
  };
  runtime::MemoryTable table;
  static_cast<runtime::TableHeader&>(table) = TableHeaderOf(spec);
  table.memory = memory;
  for (std::uint32_t v = 0; v < count; ++v) {
    runtime::MemoryNode node;
    const WindowKey& key = keys[v];
    for (std::size_t k = 0; k < key.size(); k += n + 1) {
      node.cells.insert(node.cells.end(), key.begin() + static_cast<std::ptrdiff_t>(k),
                        key.begin() + static_cast<std::ptrdiff_t>(k + n));
      if (k + n < key.size()) node.inputs.push_back(static_cast<std::int32_t>(key[k + n]));
    }
    node.input = choice[v];
    node.steps = longest(v);
    if (choice[v] >= 0) {
      for (const WindowKey& t : *successors(v, static_cast<std::uint32_t>(choice[v])))
        node.next.emplace_back(LastCell(t, n), id.at(t));
      std::sort(node.next.begin(), node.next.end());
    }
    table.nodes.push_back(std::move(node));
  }
  if (!table.Index()) throw std::logic_error("builder: two start nodes for one cell");
  return table;
}

}  // namespace qsc::synth::testing
