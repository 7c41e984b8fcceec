#pragma once
/// The output grid: half-open cells `[o + (k - 1/2)Δ, o + (k + 1/2)Δ)`, index ranges of boxes, and
/// the linear numbering of the cells of K.

#include <cstdint>
#include <vector>

#include "qsc/synth/model/exact.hpp"

namespace qsc::synth {

/// A closed box {x : lower <= x <= upper}.
struct Box {
  RationalVector lower;
  RationalVector upper;
};

using CellIndex = std::vector<std::int64_t>;

/// The cells with lower[i] <= k[i] <= upper[i]; empty when some lower[i] > upper[i].
struct CellRange {
  CellIndex lower;
  CellIndex upper;

  bool empty() const;
  /// Number of cells as an exact integer (may be astronomically large).
  Integer Count() const;
  bool Contains(const CellIndex& cell) const;
};

/// Cells contained in the closed box (the inner representation of K and H).
/// Throws std::overflow_error when an index does not fit in 62 bits.
CellRange InnerCells(const Box& box, const RationalVector& step, const RationalVector& offset);
/// Cells that meet the closed box (the outer representation of J).
CellRange OuterCells(const Box& box, const RationalVector& step, const RationalVector& offset);

/// The closed box of cell `index` (its closure; the cell itself excludes the upper faces).
Box CellClosure(const CellIndex& index, const RationalVector& step, const RationalVector& offset);

/// Row-major numbering of the cells of a range, last coordinate fastest; at most 2^32 - 1 cells.
class Grid {
 public:
  Grid() = default;
  explicit Grid(CellRange range);

  std::size_t dimension() const { return range_.lower.size(); }
  std::uint32_t size() const { return size_; }
  const CellRange& range() const { return range_; }
  std::int64_t extent(std::size_t axis) const { return extent_[axis]; }

  bool Contains(const CellIndex& cell) const { return range_.Contains(cell); }
  /// Linear id of a cell inside the range.
  std::uint32_t Id(const CellIndex& cell) const;
  CellIndex Index(std::uint32_t id) const;

 private:
  CellRange range_;
  std::vector<std::int64_t> extent_;
  std::vector<std::uint64_t> stride_;
  std::uint32_t size_ = 0;
};

}  // namespace qsc::synth
