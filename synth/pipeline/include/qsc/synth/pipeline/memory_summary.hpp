#pragma once
// The parts of a memory-L synthesis's MemorySummary that the single process and the ranks
// compute alike from the start cells' basins and the machine table.

#include <cstdint>
#include <vector>

#include "qsc/synth/pipeline/synthesis.hpp"

namespace qsc::synth {

// The squared distance of a cell's centre from the origin (the knowledge figure's preference).
Rational SquaredCentreDistance(const Spec& spec, const CellIndex& cell);

// basin_start_cells, memoryless_basin_cells and the start_cells_* counts from memory_basin and
// memoryless_basin.
void CountStartCells(MemorySummary& m);

// knowledge_nodes from one offer per window class of L cells, (distance, table node) each: the
// nearest offer of each class, then the first in node order; of the kKnowledgeClasses classes with
// the nearest such offers when there are more (with generic data nearly every node is a class of
// its own, and the figure computes each candidate's exact knowledge); sorted.
inline constexpr std::size_t kKnowledgeClasses = 256;
struct KnowledgeOffer {
  Rational distance;
  std::uint32_t node;
  bool operator<(const KnowledgeOffer& o) const { return distance != o.distance ? distance < o.distance : node < o.node; }
};
std::vector<std::uint32_t> KnowledgeNodes(const std::vector<std::pair<std::string, KnowledgeOffer>>& offers);

}  // namespace qsc::synth
