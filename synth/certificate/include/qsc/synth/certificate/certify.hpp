#pragma once
/// The independent checker of a controller table. It shares no geometry with the abstraction:
/// which cells an image meets is decided per distinct translation offset by the meeting condition
/// projected with Fourier–Motzkin (exact rationals, evaluated in 128-bit or GMP integers, at any
/// size of denominator), or by linear programs (strict upper faces through a slack variable)
/// where the projection grows too large: each answered in floating point and the answer checked
/// exactly, CGAL's exact QP solver where that check fails; the closed loop is analysed with
/// Boost.Graph.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "qsc/runtime/tables/table.hpp"
#include "qsc/synth/model/progress.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth {

struct Certificate {
  /// The table is sound: closed in its domain inside K, every closed-loop cycle in H (for `reach`:
  /// no cycle avoids H), and every claimed `steps` equals the recomputed worst case.
  bool ok = false;
  /// Every J cell has an entry (with `ok`: the table solves the spec).
  bool j_covered = false;
  /// Neither certified nor refuted: the checker could not decide (`failure` says why).
  bool undecided = false;
  std::string failure;                       // the first failure, naming its cell; empty when ok
  std::optional<std::vector<std::int64_t>> failing_cell;
  std::uint64_t entries = 0;
  std::uint64_t transitions = 0;             // closed-loop successor cells found
  std::uint64_t candidates = 0;       // (entry, cell) pairs decided
  std::uint64_t linear_programs = 0;  // distinct LPs decided (answers are shared by translates)
  /// Of those, the LPs decided by checking a floating-point answer in exact arithmetic (a point
  /// satisfying every row, or a Farkas combination of rows); the others went to CGAL's exact solver.
  std::uint64_t guided_programs = 0;
  /// Distinct offsets decided by the projected meeting condition instead of an LP, and its rows
  /// (0 when the projection was not available and every offset went to an LP).
  std::uint64_t projected_decisions = 0, projection_rows = 0;
  std::uint64_t j_cells = 0, j_cells_uncovered = 0;
  std::string arithmetic;  // of the entries' translations: "int64", or "gmp" for large denominators
  std::optional<std::uint32_t> max_steps;    // over entries with a bound
  std::uint64_t unbounded_entries = 0;
  double seconds = 0;

  bool solves_spec() const { return ok && j_covered; }
};

/// `progress` gets the steps "successors" (entries decided of all entries), then "closed loop"
/// (its checks done of 4: J coverage, the graph, its components, cycles and steps).
Certificate Certify(const Spec& spec, const runtime::ControllerTable& table, const StepProgress& progress = {});

/// Whether some state of the half-open cell under input u (and some w in W) lands in the half-open
/// target cell, decided by one exact LP. Exposed for tests.
bool LpMeets(const Spec& spec, const std::vector<std::int64_t>& cell, std::size_t input,
             const std::vector<std::int64_t>& target);

/// The same question decided by the meeting condition projected with Fourier–Motzkin; nullopt
/// when the projection is not available for the spec. Exposed for tests.
std::optional<bool> ProjectedMeets(const Spec& spec, const std::vector<std::int64_t>& cell, std::size_t input,
                                   const std::vector<std::int64_t>& target);

}  // namespace qsc::synth
