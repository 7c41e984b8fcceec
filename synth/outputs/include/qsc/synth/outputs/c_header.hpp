#pragma once
/// The generated, dependency-free C99 header `controller.h`: the grid, the alphabet, the table
/// (dense over the cells' bounding box), the exact quantizer `qsc_cell(x, cell)` over that box,
/// `qsc_lookup_cell(cell)` and `qsc_lookup(x)`; for a memory table the finite-state machine
/// (`qsc_state`, `qsc_reset`, `qsc_step`) instead of the lookups.

#include <cstdint>
#include <string>

#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/runtime/tables/table.hpp"

namespace qsc::synth {

/// Tables whose bounding box holds more cells than this are not inlined: the header then keeps
/// the grid, the alphabet and (while the box has at most this many faces) `qsc_cell`, and refers
/// to the `.qsct` file for the table. A memory table is inlined while its nodes and next entries
/// together are at most this many.
inline constexpr std::uint64_t kMaxInlineCells = 4u << 20;

/// The text of `controller.h`; throws std::invalid_argument when the table lacks the exact grid
/// (`step_exact`, `offset_exact`).
std::string ControllerHeader(const runtime::ControllerTable& table, const std::string& qsct_file);

/// The text of `controller.h` for a memory table: grid, alphabet, `qsc_cell` over the box of the
/// cells it observes, and the machine `qsc_step(&state, cell)` (see the header's comment); throws
/// std::invalid_argument as ControllerHeader does.
std::string MemoryControllerHeader(const runtime::MemoryTable& table, const std::string& qsct_file);

}  // namespace qsc::synth
