#pragma once
/// The controller table: cell -> input index (and certified worst-case steps), as read and written
/// by both the engine and the runtime. Grid and alphabet keep their exact text beside the doubles.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace qsc::runtime {

struct TableEntry {
  std::vector<std::int64_t> cell;
  std::int32_t input = -1;            // index into the alphabet; -1: no input required
  std::optional<std::uint32_t> steps;  // empty: in H from some step on, without a bound
};

/// The bounding box of a table's cells, numbered row-major (last axis fastest).
struct CellBox {
  std::vector<std::int64_t> lower, upper;  // upper < lower on some axis when empty
  std::uint64_t cells = 0;
  std::uint64_t extent(std::size_t axis) const { return cells ? static_cast<std::uint64_t>(upper[axis] - lower[axis] + 1) : 0; }
  std::uint64_t Id(const std::vector<std::int64_t>& cell) const;
};

struct ControllerTable {
  std::string spec_name;
  std::string objective;
  std::vector<double> step, offset;
  std::vector<std::string> step_exact, offset_exact;  // rationals as text, e.g. "1/4"
  std::vector<std::vector<double>> inputs;
  std::vector<std::vector<std::string>> inputs_exact;
  std::vector<TableEntry> entries;  // sorted by cell (lexicographic), unique

  CellBox Bounds() const;

  /// The entry of a cell, or nullptr outside the table's domain.
  const TableEntry* Lookup(const std::vector<std::int64_t>& cell) const;
};

/// A table file that is malformed or inconsistent (message names the JSON path).
class TableError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A table file that cannot be read at all.
class TableUnreadable : public TableError {
 public:
  using TableError::TableError;
};

/// Parses controller.json text; sorts entries and rejects duplicates. Throws TableError.
ControllerTable ParseControllerJson(const std::string& text);
/// The controller.json text: one line per cell.
std::string ControllerJson(const ControllerTable& table);

}  // namespace qsc::runtime
