#pragma once
// What both certificates (memoryless, certify.cpp; memory L, certify_memory.cpp) share besides
// the closed-loop analysis: their failure type, cell text, the cell ranges of K, H and J taken
// from the boxes directly, and the check that a table is for the spec (grid, alphabet, exact texts).

#include <cstdint>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "qsc/runtime/tables/table.hpp"
#include "qsc/synth/certificate/certify.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth::certificate {

inline std::string CellText(std::span<const std::int64_t> cell) {
  std::ostringstream out;
  out << "[";
  for (std::size_t i = 0; i < cell.size(); ++i) out << (i ? ", " : "") << cell[i];
  out << "]";
  return out.str();
}

inline std::vector<std::int64_t> Copy(std::span<const std::int64_t> cell) { return {cell.begin(), cell.end()}; }

// Why a check did not pass: refuted (a named cell where known), or not decided at all.
struct Failure {
  std::string what;
  std::optional<std::vector<std::int64_t>> cell;
  bool undecided = false;
};
using Check = std::optional<Failure>;

inline Failure Undecided(std::string why) { return Failure{"could not decide: " + std::move(why), std::nullopt, true}; }

// K and H by their inner cells, J by its outer cells, as index ranges from the boxes directly.
struct CellRanges {
  std::vector<std::int64_t> k_lo, k_hi, h_lo, h_hi, j_lo, j_hi;

  explicit CellRanges(const Spec& spec) {
    for (std::size_t i = 0; i < spec.n(); ++i) {
      auto grid = [&](const Rational& x) -> Rational { return (x - spec.offset[i]) / spec.step[i]; };
      k_lo.push_back(Ceil(grid(spec.K.lower[i]) + Rational(1, 2)).get_si());
      k_hi.push_back(Floor(grid(spec.K.upper[i]) - Rational(1, 2)).get_si());
      h_lo.push_back(Ceil(grid(spec.H.lower[i]) + Rational(1, 2)).get_si());
      h_hi.push_back(Floor(grid(spec.H.upper[i]) - Rational(1, 2)).get_si());
      j_lo.push_back(Floor(grid(spec.J.lower[i]) - Rational(1, 2)).get_si() + 1);
      j_hi.push_back(Floor(grid(spec.J.upper[i]) + Rational(1, 2)).get_si());
    }
  }
};

inline bool InRange(const std::int64_t* cell, const std::vector<std::int64_t>& lo, const std::vector<std::int64_t>& hi) {
  for (std::size_t i = 0; i < lo.size(); ++i)
    if (cell[i] < lo[i] || cell[i] > hi[i]) return false;
  return true;
}

inline bool SameText(const std::vector<std::string>& text, const RationalVector& values) {
  if (text.size() != values.size()) return false;
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::optional<Rational> parsed = ParseRational(text[i]);
    if (!parsed || *parsed != values[i]) return false;
  }
  return true;
}

// The table is for this spec: its grid is the output quantizer, its alphabet the spec's, in order.
inline Check CheckTableMatchesSpec(const Spec& spec, const runtime::TableHeader& table) {
  if (table.step.size() != spec.n()) return Failure{"the table's cells have the wrong dimension", std::nullopt};
  if (!SameText(table.step_exact, spec.step) || !SameText(table.offset_exact, spec.offset))
    return Failure{"the table's grid (step/offset) differs from the spec's output quantizer", std::nullopt};
  if (table.inputs_exact.size() != spec.inputs.size())
    return Failure{"the table's alphabet has " + std::to_string(table.inputs_exact.size()) + " inputs, the spec's " +
                       std::to_string(spec.inputs.size()),
                   std::nullopt};
  for (std::size_t u = 0; u < spec.inputs.size(); ++u)
    if (!SameText(table.inputs_exact[u], spec.inputs[u]))
      return Failure{"input " + std::to_string(u) + " of the table differs from the spec's alphabet", std::nullopt};
  try {
    runtime::CheckExactFields(table);  // the doubles the runtime runs are the exact values, rounded
  } catch (const runtime::TableError& e) {
    return Failure{e.what(), std::nullopt};
  }
  return std::nullopt;
}

// Every cell inside K first: then the lookup's bounding box has at most K's cells.
inline Check CheckCellsInK(const runtime::ControllerTable& table, const CellRanges& ranges) {
  for (std::size_t e = 0; e < table.size(); ++e)
    if (!InRange(table.cell(e).data(), ranges.k_lo, ranges.k_hi))
      return Failure{"cell " + CellText(table.cell(e)) + " is not a cell of K", Copy(table.cell(e))};
  return std::nullopt;
}

// The verdict from the checks: refuted (or undecided) by `failed`, else sound, and solving the
// spec unless `first_uncovered` names a J cell without `an_entry` ("entry", "start node").
inline void Conclude(Certificate& result, const Check& failed,
                     const std::optional<std::vector<std::int64_t>>& first_uncovered,
                     const std::string& an_entry = "entry") {
  result.ok = !failed;
  if (failed) {
    result.undecided = failed->undecided;
    result.failure = failed->what;
    result.failing_cell = failed->cell;
    return;
  }
  result.j_covered = !first_uncovered;
  if (first_uncovered) {
    result.failure = "J cell " + CellText(*first_uncovered) + " has no " + an_entry;
    result.failing_cell = *first_uncovered;
  }
}

}  // namespace qsc::synth::certificate
