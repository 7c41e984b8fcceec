#pragma once
/// The controller of memory L as a finite-state machine over output windows: a node is a window
/// of the last l <= L cells and the l − 1 inputs between them; it applies one input, and the
/// cell observed next leads to the next node. The start nodes are the one-cell windows.

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "qsc/runtime/tables/table.hpp"

namespace qsc::runtime {

/// The longest output words a table (and a spec) may have.
inline constexpr unsigned kMaxMemory = 8;

struct MemoryNode {
  std::vector<std::int64_t> cells;   // l cells of n indices, oldest first; the last is the current cell
  std::vector<std::int32_t> inputs;  // the l − 1 alphabet indices between them
  std::int32_t input = -1;           // applied at this node; -1: none required (reach, inside H)
  std::optional<std::uint32_t> steps;
  /// The next node for each cell the closed loop can observe next, sorted by cell.
  std::vector<std::pair<std::vector<std::int64_t>, std::uint32_t>> next;
};

struct MemoryTable : TableHeader {
  static constexpr std::uint32_t kNone = static_cast<std::uint32_t>(-1);

  unsigned memory = 2;
  std::vector<MemoryNode> nodes;

  /// Rebuilds the start-node index after `nodes` changed; false when two start nodes share a cell.
  bool Index();
  /// The start node of a cell (its one-cell window), or kNone.
  std::uint32_t Start(std::span<const std::int64_t> cell) const;
  /// The node after `node` when `cell` is observed next, or kNone.
  std::uint32_t Next(std::uint32_t node, std::span<const std::int64_t> cell) const;

 private:
  std::map<std::vector<std::int64_t>, std::uint32_t> start_;
};

/// The memory of a controller.json text: its "memory" key, 1 when absent (memoryless tables).
/// Throws TableError on malformed JSON.
unsigned ControllerMemory(const std::string& text);
/// Parses a memory controller.json (structure, ranges, unique windows, exact fields); TableError.
MemoryTable ParseMemoryControllerJson(const std::string& text);
/// The controller.json text of a memory table: one line per node.
std::string MemoryControllerJson(const MemoryTable& table);
/// Reads a controller file of either kind: .qsct or controller.json, memoryless or memory
/// (TableUnreadable when it cannot be read, TableError when it is invalid).
std::variant<ControllerTable, MemoryTable> ReadAnyController(const std::filesystem::path& path);

}  // namespace qsc::runtime
