#pragma once
/// The controller table: cell -> input index (and certified worst-case steps), as read and written
/// by both the engine and the runtime. Grid and alphabet keep their exact text beside the doubles.

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace qsc::runtime {

/// One entry as a value (construction, tests); the table stores entries as arrays.
struct TableEntry {
  std::vector<std::int64_t> cell;
  std::int32_t input = -1;            // index into the alphabet; -1: no input required
  std::optional<std::uint32_t> steps;  // empty: in H from some step on, without a bound
};

/// The bounding box of a table's cells, numbered row-major (last axis fastest).
struct CellBox {
  std::vector<std::int64_t> lower, upper;  // upper < lower on some axis when empty
  std::uint64_t cells = 0;                 // saturates at 2^64 - 1
  std::uint64_t extent(std::size_t axis) const { return cells ? static_cast<std::uint64_t>(upper[axis] - lower[axis] + 1) : 0; }
  std::uint64_t Id(std::span<const std::int64_t> cell) const;
  bool Contains(std::span<const std::int64_t> cell) const;
};

/// The bounding box of `cells`, n coordinates each (flattened).
CellBox BoundsOf(std::span<const std::int64_t> cells, std::size_t n);

/// What every controller table carries: the spec it was made for, the grid and the alphabet.
struct TableHeader {
  std::string spec_name;
  std::string objective;
  std::vector<double> step, offset;
  std::vector<std::string> step_exact, offset_exact;  // rationals as text, e.g. "1/4"
  std::vector<std::vector<double>> inputs;
  std::vector<std::vector<std::string>> inputs_exact;

  bool operator==(const TableHeader&) const = default;
};

/// The memoryless table: cell → input.
struct ControllerTable : TableHeader {

  static constexpr std::size_t kNotFound = static_cast<std::size_t>(-1);

  /// Entries are kept sorted by cell (lexicographic) and unique, as arrays: n coordinates, an
  /// input and a step bound each. The dimension is step.size().
  std::size_t size() const { return inputs_of_.size(); }
  bool empty() const { return inputs_of_.empty(); }
  std::span<const std::int64_t> cell(std::size_t i) const { return {cells_.data() + i * step.size(), step.size()}; }
  std::int32_t input(std::size_t i) const { return inputs_of_[i]; }
  std::optional<std::uint32_t> steps(std::size_t i) const {
    return steps_[i] == kNoBound ? std::nullopt : std::optional<std::uint32_t>(steps_[i]);
  }
  TableEntry entry(std::size_t i) const;
  void set_input(std::size_t i, std::int32_t input) { inputs_of_[i] = input; }
  void set_steps(std::size_t i, std::optional<std::uint32_t> steps) { steps_[i] = steps.value_or(kNoBound); }

  /// Appends an entry (std::invalid_argument on a wrong dimension or a step count of 2^32 − 1);
  /// SortCells() restores the order after appending out of order.
  void Add(std::span<const std::int64_t> cell, std::int32_t input, std::optional<std::uint32_t> steps);
  void Add(const TableEntry& entry) { Add(entry.cell, entry.input, entry.steps); }
  void Reserve(std::size_t entries);
  /// Sorts the entries by cell; false (nothing changed otherwise) when a cell occurs twice.
  bool SortCells();
  /// Keeps the entries i for which keep(i) holds, in order.
  template <class Keep>
  void KeepIf(Keep keep) {
    const std::size_t n = step.size();
    std::size_t to = 0;
    for (std::size_t i = 0; i < size(); ++i) {
      if (!keep(i)) continue;
      std::copy_n(cells_.begin() + static_cast<std::ptrdiff_t>(i * n), n, cells_.begin() + static_cast<std::ptrdiff_t>(to * n));
      inputs_of_[to] = inputs_of_[i];
      steps_[to] = steps_[i];
      ++to;
    }
    cells_.resize(to * n);
    inputs_of_.resize(to);
    steps_.resize(to);
  }

  CellBox Bounds() const;
  /// The index of the entry of a cell, or kNotFound outside the table's domain.
  std::size_t Find(std::span<const std::int64_t> cell) const;

 private:
  static constexpr std::uint32_t kNoBound = static_cast<std::uint32_t>(-1);
  std::vector<std::int64_t> cells_;
  std::vector<std::int32_t> inputs_of_;
  std::vector<std::uint32_t> steps_;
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

/// Checks that every exact text (`step_exact`, `offset_exact`, `inputs_exact`) is a rational
/// ("3", "-0.25", "1/4"; steps positive) and that every double beside it is its nearest double, so
/// that the runtime runs what the certificate checked. Throws TableError naming the entry.
void CheckExactFields(const TableHeader& table);

/// Parses controller.json text; sorts entries, rejects duplicates, checks the exact fields
/// (CheckExactFields). Throws TableError.
ControllerTable ParseControllerJson(const std::string& text);
/// The controller.json text: one line per cell.
std::string ControllerJson(const ControllerTable& table);
/// The same text handed to `write` in pieces of about a megabyte.
void WriteControllerJson(const ControllerTable& table, const std::function<void(std::string_view)>& write);

}  // namespace qsc::runtime
