#include "qsc/synth/memory/memory_controller.hpp"

#include <algorithm>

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

}  // namespace qsc::synth
