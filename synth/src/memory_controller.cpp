#include "qsc/synth/memory_controller.hpp"

#include <algorithm>

#include "memory_summary.hpp"

namespace qsc::synth {

runtime::MemoryTable MakeMemoryTable(const Spec& spec, const WindowAbstraction& windows, const Abstraction& graph,
                                     const FixpointResult& fixpoint, const ControllerChoice& choice) {
  runtime::MemoryTable table;
  static_cast<runtime::TableHeader&>(table) = TableHeaderOf(spec);
  table.memory = windows.memory;
  const std::uint32_t nodes = windows.node_count();
  std::vector<std::uint32_t> renumber(nodes, runtime::MemoryTable::kNone);
  for (std::uint32_t v = 0, next = 0; v < nodes; ++v)
    if (fixpoint.basin[v]) renumber[v] = next++;
  const std::size_t n = windows.n;
  for (std::uint32_t v = 0; v < nodes; ++v) {
    if (!fixpoint.basin[v]) continue;
    runtime::MemoryNode node;
    SetNodeWindow(node, windows.WindowOf(v), n);
    node.input = choice.input[v];
    if (choice.steps[v] != kUnreached) node.steps = choice.steps[v];
    if (node.input >= 0)
      graph.cell(v).ForEachSuccessor(static_cast<std::uint32_t>(node.input), [&](std::uint32_t t) {
        node.next.emplace_back(windows.CurrentCell(t), renumber[t]);
      });
    std::sort(node.next.begin(), node.next.end());
    table.nodes.push_back(std::move(node));
  }
  table.Index();
  return table;
}

}  // namespace qsc::synth
