#pragma once
// A table entry as words for the ranks' exchanges: its cell's row-major id in K, then its input
// and steps in one word.

#include <cstdint>

#include "qsc/synth/grid.hpp"

namespace qsc::synth {

// The cell of K with row-major id `id`, into `cell`.
inline void CellOfGlobalId(const CellRange& k, std::uint64_t id, CellIndex& cell) {
  for (std::size_t i = cell.size(); i-- > 0;) {
    const auto extent = static_cast<std::uint64_t>(k.upper[i] - k.lower[i] + 1);
    cell[i] = k.lower[i] + static_cast<std::int64_t>(id % extent);
    id /= extent;
  }
}

// The row-major id in K of one of its cells.
inline std::uint64_t GlobalIdOf(const CellRange& k, const std::int64_t* cell) {
  std::uint64_t id = 0;
  for (std::size_t i = 0; i < k.lower.size(); ++i)
    id = id * static_cast<std::uint64_t>(k.upper[i] - k.lower[i] + 1) + static_cast<std::uint64_t>(cell[i] - k.lower[i]);
  return id;
}

// Steps (the table's raw value: kNoBound for none) in the high half, the input in the low one.
inline std::uint64_t PackedChoice(std::int32_t input, std::uint32_t steps) {
  return std::uint64_t{steps} << 32 | static_cast<std::uint32_t>(input);
}
inline std::int32_t PackedInput(std::uint64_t packed) { return static_cast<std::int32_t>(packed & 0xFFFFFFFF); }
inline std::uint32_t PackedSteps(std::uint64_t packed) { return static_cast<std::uint32_t>(packed >> 32); }

}  // namespace qsc::synth
