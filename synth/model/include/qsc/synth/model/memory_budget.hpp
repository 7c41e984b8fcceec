#pragma once
/// The memory a synthesis may use, and the estimates checked against it before the large arrays
/// are allocated: a spec beyond the budget is refused (BudgetExceeded, exit 65) instead of exhausting
/// the machine.

#include <cstdint>
#include <string>
#include <string_view>

#include "qsc/synth/model/exact.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth {

/// A spec refused for its size: a SpecError (exit 65) naming the part of the spec that sets it.
class BudgetExceeded : public SpecError {
 public:
  using SpecError::SpecError;
};

/// 75 % of this machine's physical memory.
std::uint64_t DefaultMemoryBudget();

/// "8G", "1.5G", "512M", "64K", "1T" (powers of 1024) or a plain byte count; std::invalid_argument
/// for anything else, zero included.
std::uint64_t ParseByteCount(std::string_view text);

/// The peak of a memoryless synthesis with translated successor patterns (nothing stored per
/// transition): about a byte per (cell, input) pair and 24 bytes per cell for the sets, ranks,
/// controller and certificate (fitted to P1-P4, within 30 %), plus 12 MiB for the program itself
/// (8 to 9 MiB resident on the smallest specs).
Integer PatternedSynthesisBytes(std::uint64_t cells, std::uint64_t inputs);

/// With explicit successor lists: 4 bytes per transition and 9 per pair more.
Integer ExplicitSynthesisBytes(std::uint64_t cells, std::uint64_t inputs, const Integer& transitions);

/// A memory-L synthesis once its window abstraction has `nodes` nodes and `transitions`
/// transitions: about 200 bytes per node and 40 per transition over the abstraction, the fixed
/// points, the machine table and its certificate (P1 at memory 2: 3.4 GB estimated, 3.3 GB measured).
Integer WindowSynthesisBytes(std::uint64_t nodes, std::uint64_t transitions);

/// Throws BudgetExceeded at `path` when `estimate` exceeds `budget` (0: DefaultMemoryBudget()), saying
/// "`what` needs about X, more than the memory budget of Y ...".
void CheckMemoryBudget(const std::string& path, const Integer& estimate, std::uint64_t budget, const std::string& what);

}  // namespace qsc::synth
