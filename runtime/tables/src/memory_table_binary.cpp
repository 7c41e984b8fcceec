#include "qsc/runtime/tables/memory_table_binary.hpp"

#include <algorithm>
#include <cstdint>
#include <vector>

#include "memory_table_checks.hpp"
#include "qsct_format.hpp"

namespace qsc::runtime {

std::string MemoryControllerBinary(const MemoryTable& table) {
  const std::size_t n = table.step.size();
  qsct::Writer w = qsct::BeginFile(qsct::kMemoryVersion, table);
  w.Put<std::uint32_t>(table.memory);
  w.Put<std::uint32_t>(static_cast<std::uint32_t>(table.nodes.size()));
  for (const MemoryNode& node : table.nodes) {
    w.Put<std::uint8_t>(static_cast<std::uint8_t>(node.cells.size() / n));
    w.Put<std::int32_t>(node.input);
    w.Put<std::uint32_t>(node.steps.value_or(MemoryTable::kNone));
    for (std::int64_t k : node.cells) w.Put<std::int64_t>(k);
    for (std::int32_t u : node.inputs) w.Put<std::uint32_t>(static_cast<std::uint32_t>(u));
  }
  std::uint64_t begin = 0;
  w.Put<std::uint64_t>(begin);
  for (const MemoryNode& node : table.nodes) w.Put<std::uint64_t>(begin += node.next.size());
  for (const MemoryNode& node : table.nodes)
    for (const auto& [cell, next] : node.next) {
      for (std::int64_t k : cell) w.Put<std::int64_t>(k);
      w.Put<std::uint32_t>(next);
    }
  return qsct::EndFile(w);
}

MemoryTable ParseMemoryControllerBinary(std::string_view bytes) {
  MemoryTable t;
  qsct::Reader r = qsct::BeginRead(bytes, qsct::kMemoryVersion, t);
  const std::size_t n = t.step.size();
  const std::uint64_t inputs = t.inputs.size();
  const std::uint32_t memory = r.Get<std::uint32_t>("memory");
  if (memory < 1 || memory > kMaxMemory)
    throw TableError("qsct: memory " + std::to_string(memory) + ", expected 1 to " + std::to_string(kMaxMemory));
  t.memory = memory;
  const std::uint64_t count = r.Get<std::uint32_t>("node count");
  // Every node takes at least 9 + 8n bytes and its next_begin 8: refuse a count the file cannot
  // hold before allocating for it.
  if (r.remaining() < count * (17 + 8 * n) + 8)
    throw TableError("qsct: truncated (fewer bytes than " + std::to_string(count) + " nodes need)");
  auto fail = [](std::uint64_t v, const std::string& what) {
    throw TableError("qsct: node " + std::to_string(v) + ": " + what);
  };
  t.nodes.resize(count);
  for (std::uint64_t v = 0; v < count; ++v) {
    MemoryNode& node = t.nodes[v];
    const unsigned cells = r.Get<std::uint8_t>("window length");
    if (cells < 1 || cells > memory)
      fail(v, "a window of " + std::to_string(cells) + " cells, expected 1 to " + std::to_string(memory));
    node.input = r.Get<std::int32_t>("input");
    if (node.input < -1 || node.input >= static_cast<std::int64_t>(inputs)) fail(v, "input index out of range");
    if (const std::uint32_t steps = r.Get<std::uint32_t>("steps"); steps != MemoryTable::kNone) node.steps = steps;
    node.cells.resize(cells * n);
    for (std::int64_t& k : node.cells) k = r.Get<std::int64_t>("window cells");
    for (unsigned k = 1; k < cells; ++k) {
      const std::uint32_t u = r.Get<std::uint32_t>("window inputs");
      if (u >= inputs) fail(v, "window input index out of range");
      node.inputs.push_back(static_cast<std::int32_t>(u));
    }
  }
  std::vector<std::uint64_t> begin(count + 1);
  for (std::uint64_t& b : begin) b = r.Get<std::uint64_t>("next_begin");
  if (begin[0] != 0 || !std::is_sorted(begin.begin(), begin.end()))
    throw TableError("qsct: next_begin does not ascend from 0");
  const std::uint64_t entry_bytes = 8 * n + 4;
  if (begin[count] > r.remaining() / entry_bytes || r.remaining() != begin[count] * entry_bytes)
    throw TableError("qsct: wrong size for " + std::to_string(begin[count]) + " next entries");
  for (std::uint64_t v = 0; v < count; ++v) {
    auto& next = t.nodes[v].next;
    next.reserve(begin[v + 1] - begin[v]);
    for (std::uint64_t e = begin[v]; e < begin[v + 1]; ++e) {
      std::vector<std::int64_t> cell(n);
      for (std::int64_t& k : cell) k = r.Get<std::int64_t>("next cell");
      const std::uint32_t to = r.Get<std::uint32_t>("next node");
      if (to >= count) fail(v, "next node " + std::to_string(to) + " out of range");
      if (!next.empty() && !(next.back().first < cell)) fail(v, "next cells must be sorted and distinct");
      next.emplace_back(std::move(cell), to);
    }
  }
  CheckWindowsAndIndex(t, "qsct: nodes");
  return t;
}

}  // namespace qsc::runtime
