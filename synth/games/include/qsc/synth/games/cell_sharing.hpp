#pragma once
// The fixed points of fixpoint.hpp with what their passes must tell other processes: nothing in
// one process; for a rank (distributed_fixpoint.cpp), the cells of its slab that a pass changed,
// sent to the ranks whose halo holds them, and sums that say when no rank changed anything.

#include <cstdint>
#include <functional>
#include <vector>

#include "qsc/synth/games/fixpoint.hpp"

namespace qsc::synth {

struct CellSharing {
  /// Per cell of the abstraction: decided here (a rank's own cell); nullptr: every cell, alone.
  const CellSet* owned = nullptr;
  /// Every process calls it together: sends owned cells a pass changed to the processes that hold
  /// them, returns the cells the others changed here.
  std::function<std::vector<std::uint32_t>(const std::vector<std::uint32_t>&)> share;
  /// Every process calls it together: the sum over all processes.
  std::function<std::uint64_t(std::uint64_t)> sum;

  bool alone() const { return owned == nullptr; }
  bool Owned(std::uint32_t cell) const { return owned == nullptr || (*owned)[cell] != 0; }
};

CellSet GreatestControlledInvariant(const Abstraction& abstraction, const CellSet& candidates, const CellSet& keep,
                                    const CellSharing& sharing);
std::vector<std::uint32_t> AttractorRanks(const Abstraction& abstraction, const CellSet& target,
                                          const CellSharing& sharing);
FixpointResult Solve(const Abstraction& abstraction, const CellSet& h, Objective objective,
                     const StepProgress& progress, const CellSharing& sharing);

}  // namespace qsc::synth
