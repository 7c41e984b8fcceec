#pragma once
// Words for the ranks' exchanges: a table entry (its cell's row-major id in K, then its input
// and steps in one word), and texts.

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "qsc/synth/model/grid.hpp"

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

// A text as words: its length, then its characters eight to a word.
inline void PackText(const std::string& text, std::vector<std::uint64_t>& words) {
  words.push_back(text.size());
  for (std::size_t i = 0; i < text.size(); i += 8) {
    std::uint64_t word = 0;
    for (std::size_t j = i; j < std::min(text.size(), i + 8); ++j)
      word |= std::uint64_t{static_cast<unsigned char>(text[j])} << (8 * (j - i));
    words.push_back(word);
  }
}

// The text PackText wrote at words[at], with `at` moved past it.
inline std::string UnpackText(const std::vector<std::uint64_t>& words, std::size_t& at) {
  const std::size_t length = words[at++];
  std::string text(length, '\0');
  for (std::size_t j = 0; j < length; ++j) text[j] = static_cast<char>((words[at + j / 8] >> (8 * (j % 8))) & 0xFF);
  at += (length + 7) / 8;
  return text;
}

}  // namespace qsc::synth
