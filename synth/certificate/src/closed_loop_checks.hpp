#pragma once
// The closed-loop analysis both certificates share, over a generic graph of vertices (the
// memoryless table's cells, or the memory table's nodes): Boost.Graph strong components, the
// cycle check, and the recomputed worst-case steps compared with every claim.

#include <boost/graph/compressed_sparse_row_graph.hpp>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "qsc/synth/certificate/certify.hpp"
#include "table_checks.hpp"

namespace qsc::synth::certificate {

using Graph = boost::compressed_sparse_row_graph<boost::directedS, boost::no_property, boost::no_property,
                                                 boost::no_property, std::uint32_t, std::uint32_t>;

/// What the analysis needs to know of a vertex to report on it: its name ("cell [0]", "node
/// [0], 3, [1]"), the cell a failure names, and the steps the table claims for it.
struct LoopSubject {
  std::function<std::string(std::uint32_t)> name;
  std::function<std::vector<std::int64_t>(std::uint32_t)> cell;
  std::function<std::optional<std::uint32_t>(std::uint32_t)> claim;
  std::string region;  // the region F lives in: "H", "the Safe nodes"
};

// The strong components of the closed loop, numbered in reverse topological order, with the
// vertices grouped by component.
struct Condensation {
  std::vector<std::uint32_t> component, order, first;
  std::vector<std::uint8_t> self_loop;
  std::uint32_t components = 0;
  std::uint32_t size(std::uint32_t c) const { return first[c + 1] - first[c]; }
  bool on_cycle(std::uint32_t e) const { return size(component[e]) > 1 || self_loop[e]; }
};

Check Condense(const Graph& graph, std::uint32_t count, Condensation& out);

/// For practical stability / invariance every closed-loop cycle lies in the region; for reach
/// there is none before the region is reached.
Check CheckCycles(std::uint32_t count, const Condensation& loop, const std::vector<std::uint8_t>& in_region, bool reach,
                  const LoopSubject& subject);

/// Worst-case steps: the longest closed-loop path into the region F the loop never leaves again
/// (the region itself for reach; else its largest successor-closed subset), compared with every
/// claim; sets max_steps and unbounded_entries.
Check CheckSteps(std::uint32_t count, const Graph& graph, const Condensation& loop,
                 const std::vector<std::uint8_t>& in_region, bool reach, const LoopSubject& subject,
                 Certificate& result);

}  // namespace qsc::synth::certificate
