#pragma once
// A memory table's windows as the certificate handles them: as keys and text, extended by a step,
// the interval hull of their knowledge and of its image, and the dynamics in cell units.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/synth/model/exact.hpp"
#include "qsc/synth/model/spec.hpp"
#include "table_checks.hpp"

namespace qsc::synth::certificate {

// A window as one key: c_1, u_1, c_2, ..., u_{l−1}, c_l.
using WindowKey = std::vector<std::int64_t>;

WindowKey KeyOf(std::span<const std::int64_t> cells, std::span<const std::int32_t> inputs, std::size_t n);
std::string WindowText(std::span<const std::int64_t> cells, std::span<const std::int32_t> inputs, std::size_t n);

// The window extended by (input, cell) and cut to its last `memory` cells.
struct Extension {
  std::vector<std::int64_t> cells;
  std::vector<std::int32_t> inputs;
};
Extension Extend(const runtime::MemoryNode& node, std::int32_t input, std::span<const std::int64_t> cell, std::size_t n,
                 unsigned memory);

// Closed intervals per axis, exact.
struct Hull {
  RationalVector lo, hi;
  bool empty = false;
};

Rational CellLower(const Spec& spec, std::size_t i, std::int64_t k);
Rational CellUpper(const Spec& spec, std::size_t i, std::int64_t k);
// The closed interval hull of A·X + B·u + W for the hull X.
Hull Image(const Spec& spec, const Hull& x, std::size_t input);
// An over-approximation of the knowledge's closure: the closed cells intersected with the
// interval images through the window. Empty only when the knowledge is.
Hull KnowledgeHull(const Spec& spec, const runtime::MemoryNode& node);
std::optional<std::int64_t> ToIndex(const Integer& k);

struct KeyHash {
  template <class Sequence>
  std::size_t operator()(const Sequence& v) const {
    std::size_t h = 0x9e3779b97f4a7c15ULL;
    for (const auto& x : v) h = (h ^ static_cast<std::size_t>(x)) * 0x100000001b3ULL;
    return h;
  }
};

// The dynamics in cell units z = (x − o)/Δ over one denominator q: q·(A'z + γ_u) = P z + g_u,
// with A' = D⁻¹AD and γ_u = D⁻¹(A o + B u − o). `exact`: every value formed from cells of K
// (P z + g_u and q z) fits 64 bits.
struct CellUnits {
  bool exact = false;
  std::size_t n = 0;
  std::int64_t q = 1;
  std::vector<std::int64_t> p, g;  // n × n, inputs × n

  CellUnits() = default;
  CellUnits(const Spec& spec, const CellRanges& ranges);
  // P·cell + g_u.
  std::vector<std::int64_t> Forced(std::span<const std::int64_t> cell, std::size_t input) const;
};

}  // namespace qsc::synth::certificate
