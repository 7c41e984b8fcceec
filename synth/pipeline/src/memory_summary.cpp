#include "qsc/synth/pipeline/memory_summary.hpp"

#include <algorithm>
#include <map>

namespace qsc::synth {

Rational SquaredCentreDistance(const Spec& spec, const CellIndex& cell) {
  Rational distance = 0;
  for (std::size_t i = 0; i < cell.size(); ++i) {
    const Rational centre = spec.offset[i] + Rational(Integer(static_cast<long>(cell[i]))) * spec.step[i];
    distance += centre * centre;
  }
  return distance;
}

void CountStartCells(MemorySummary& m) {
  for (std::size_t c = 0; c < m.memory_basin.size(); ++c) {
    const bool with_memory = m.memory_basin[c], memoryless_too = m.memoryless_basin[c];
    m.basin_start_cells += with_memory;
    m.memoryless_basin_cells += memoryless_too;
    m.start_cells_memoryless_too += with_memory && memoryless_too;
    m.start_cells_only_with_memory += with_memory && !memoryless_too;
    m.start_cells_only_memoryless += !with_memory && memoryless_too;
  }
}

std::vector<std::uint32_t> KnowledgeNodes(const std::vector<std::pair<std::string, KnowledgeOffer>>& offers) {
  std::map<std::string, KnowledgeOffer> best;
  for (const auto& [klass, offer] : offers) {
    const auto [it, fresh] = best.try_emplace(klass, offer);
    if (!fresh && offer < it->second) it->second = offer;
  }
  std::vector<KnowledgeOffer> nearest;
  for (const auto& [klass, offer] : best) nearest.push_back(offer);
  if (nearest.size() > kKnowledgeClasses) {
    std::nth_element(nearest.begin(), nearest.begin() + kKnowledgeClasses, nearest.end());
    nearest.resize(kKnowledgeClasses);
  }
  std::vector<std::uint32_t> nodes;
  for (const KnowledgeOffer& offer : nearest) nodes.push_back(offer.node);
  std::sort(nodes.begin(), nodes.end());
  return nodes;
}

}  // namespace qsc::synth
