#include "memory_summary.hpp"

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

Window WindowOfNode(const runtime::MemoryNode& node, std::size_t n) {
  Window window;
  for (std::size_t s = 0; s * n < node.cells.size(); ++s) {
    if (s > 0) window.push_back(node.inputs[s - 1]);
    window.insert(window.end(), node.cells.begin() + static_cast<std::ptrdiff_t>(s * n),
                  node.cells.begin() + static_cast<std::ptrdiff_t>((s + 1) * n));
  }
  return window;
}

void SetNodeWindow(runtime::MemoryNode& node, std::span<const std::int64_t> window, std::size_t n) {
  for (std::size_t k = 0; k < window.size(); ++k) {
    if (k % (n + 1) == n) {
      node.inputs.push_back(static_cast<std::int32_t>(window[k]));
    } else {
      node.cells.push_back(window[k]);
    }
  }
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
  std::vector<std::uint32_t> nodes;
  for (const auto& [klass, offer] : best) nodes.push_back(offer.node);
  std::sort(nodes.begin(), nodes.end());
  return nodes;
}

}  // namespace qsc::synth
