#include "qsc/synth/model/grid.hpp"

#include <limits>
#include <stdexcept>

namespace qsc::synth {
namespace {

// Far beyond any grid that fits in memory, and small enough that extents and products of indices
// with 2^20-sized coefficients stay far from int64 overflow.
std::int64_t ToIndex(const Integer& value) {
  constexpr long kLimit = 1L << 40;
  if (!value.fits_slong_p() || value.get_si() > kLimit || value.get_si() < -kLimit)
    throw std::overflow_error("cell index " + value.get_str() + " out of range");
  return value.get_si();
}

}  // namespace

bool CellRange::empty() const {
  for (std::size_t i = 0; i < lower.size(); ++i)
    if (lower[i] > upper[i]) return true;
  return false;
}

Integer CellRange::Count() const {
  if (empty()) return 0;
  Integer count = 1;
  for (std::size_t i = 0; i < lower.size(); ++i) count *= Integer(upper[i]) - Integer(lower[i]) + 1;
  return count;
}

bool CellRange::Contains(const CellIndex& cell) const {
  for (std::size_t i = 0; i < lower.size(); ++i)
    if (cell[i] < lower[i] || cell[i] > upper[i]) return false;
  return true;
}

// Cell k spans [o + (k - 1/2)Δ, o + (k + 1/2)Δ) per axis.
// Inside [L, U]:  o + (k - 1/2)Δ >= L and o + (k + 1/2)Δ <= U.
CellRange InnerCells(const Box& box, const RationalVector& step, const RationalVector& offset) {
  CellRange range;
  for (std::size_t i = 0; i < step.size(); ++i) {
    const Rational half(1, 2);
    range.lower.push_back(ToIndex(Ceil((box.lower[i] - offset[i]) / step[i] + half)));
    range.upper.push_back(ToIndex(Floor((box.upper[i] - offset[i]) / step[i] - half)));
  }
  return range;
}

// Meets [L, U]:  o + (k - 1/2)Δ <= U and o + (k + 1/2)Δ > L.
CellRange OuterCells(const Box& box, const RationalVector& step, const RationalVector& offset) {
  CellRange range;
  for (std::size_t i = 0; i < step.size(); ++i) {
    const Rational half(1, 2);
    range.lower.push_back(ToIndex(Floor((box.lower[i] - offset[i]) / step[i] - half) + 1));
    range.upper.push_back(ToIndex(Floor((box.upper[i] - offset[i]) / step[i] + half)));
  }
  return range;
}

Box CellClosure(const CellIndex& index, const RationalVector& step, const RationalVector& offset) {
  Box box;
  for (std::size_t i = 0; i < step.size(); ++i) {
    const Rational centre = offset[i] + Rational(Integer(static_cast<long>(index[i]))) * step[i];
    box.lower.push_back(centre - step[i] / 2);
    box.upper.push_back(centre + step[i] / 2);
  }
  return box;
}

Grid::Grid(CellRange range) : range_(std::move(range)) {
  const Integer count = range_.Count();
  if (count > std::numeric_limits<std::uint32_t>::max() - 1)
    throw std::length_error("grid of " + count.get_str() + " cells exceeds 32-bit cell ids");
  size_ = static_cast<std::uint32_t>(count.get_ui());
  const std::size_t n = range_.lower.size();
  extent_.resize(n);
  stride_.resize(n);
  std::uint64_t stride = 1;
  for (std::size_t i = n; i-- > 0;) {
    extent_[i] = size_ == 0 ? 0 : range_.upper[i] - range_.lower[i] + 1;
    stride_[i] = stride;
    stride *= static_cast<std::uint64_t>(extent_[i]);
  }
}

std::uint32_t Grid::Id(const CellIndex& cell) const {
  std::uint64_t id = 0;
  for (std::size_t i = 0; i < cell.size(); ++i)
    id += static_cast<std::uint64_t>(cell[i] - range_.lower[i]) * stride_[i];
  return static_cast<std::uint32_t>(id);
}

CellIndex Grid::Index(std::uint32_t id) const {
  CellIndex cell(dimension());
  for (std::size_t i = 0; i < cell.size(); ++i) {
    cell[i] = range_.lower[i] + static_cast<std::int64_t>(id / stride_[i]);
    id = static_cast<std::uint32_t>(id % stride_[i]);
  }
  return cell;
}

}  // namespace qsc::synth
