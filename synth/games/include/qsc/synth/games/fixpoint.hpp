#pragma once
/// The fixed points over an abstraction, each O(transitions) with counters and the abstraction's
/// predecessor queries: CPre, the maximal controlled-invariant set, attractor ranks, and the
/// practical-stability (reach-and-stay) basin `μY. νX. (H ∩ CPre(X)) ∪ CPre(Y)`.

#include <cstdint>
#include <limits>
#include <vector>

#include "qsc/synth/abstraction/abstraction.hpp"
#include "qsc/synth/model/progress.hpp"

namespace qsc::synth {

using CellSet = std::vector<std::uint8_t>;  // one 0/1 flag per K cell
inline constexpr std::uint32_t kUnreached = std::numeric_limits<std::uint32_t>::max();
/// Attractor levels of at least this many cells are split over the abstraction's threads.
inline constexpr std::size_t kParallelLevelCells = 4096;

/// CPre(X): cells with an input that is not out and whose successors all lie in X.
CellSet ControlledPredecessors(const Abstraction& abstraction, const CellSet& x);

/// Greatest X with keep ⊆ X ⊆ candidates such that every cell of X outside `keep` has an input
/// that is not out with all successors in X.
CellSet GreatestControlledInvariant(const Abstraction& abstraction, const CellSet& candidates, const CellSet& keep);

/// Attractor ranks: 0 on `target`, else 1 + min over inputs of the max successor rank
/// (kUnreached where the target cannot be forced).
std::vector<std::uint32_t> AttractorRanks(const Abstraction& abstraction, const CellSet& target);

struct FixpointResult {
  CellSet invariant;  // νX. H ∩ CPre(X)
  CellSet basin;      // per objective
  /// Worst-case steps to the target region under an optimal controller (kUnreached where only an
  /// unbounded guarantee exists, or outside the basin). Target: Inv, or H for `reach`.
  std::vector<std::uint32_t> rank;
  /// Outer iteration at which a basin cell without a finite rank joined (0 for ranked cells).
  std::vector<std::uint32_t> layer;
  std::uint32_t outer_iterations = 0;
};

/// The cells with a finite rank.
CellSet RankedCells(const std::vector<std::uint32_t>& rank);
/// Rank 0 on the cells of `set`, kUnreached elsewhere (the ranks of the invariance objective).
std::vector<std::uint32_t> ZeroRanksOn(const CellSet& set);

/// `progress` gets the passes "invariant", "attractor", "round 2", ...: cells "checked" of all
/// cells (twice each in a round), or cells "ranked" of all cells, where the attractor may end below.
FixpointResult Solve(const Abstraction& abstraction, const CellSet& h, Objective objective,
                     const StepProgress& progress = {});

}  // namespace qsc::synth
