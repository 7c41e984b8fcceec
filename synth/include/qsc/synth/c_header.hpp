#pragma once
/// The generated, dependency-free C99 header `controller.h`: the grid, the alphabet, the table
/// (dense over the cells' bounding box), the exact quantizer `qsc_cell(x, cell)` over that box,
/// `qsc_lookup_cell(cell)` and `qsc_lookup(x)`.

#include <cstdint>
#include <string>

#include "qsc/runtime/table.hpp"

namespace qsc::synth {

/// Tables whose bounding box holds more cells than this are not inlined: the header then keeps
/// the grid, the alphabet and (while the box has at most this many faces) `qsc_cell`, and refers
/// to the `.qsct` file for the table.
inline constexpr std::uint64_t kMaxInlineCells = 4u << 20;

/// The text of `controller.h`; throws std::invalid_argument when the table lacks the exact grid
/// (`step_exact`, `offset_exact`).
std::string ControllerHeader(const runtime::ControllerTable& table, const std::string& qsct_file);

}  // namespace qsc::synth
