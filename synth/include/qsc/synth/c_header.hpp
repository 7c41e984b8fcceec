#pragma once
/// The generated, dependency-free C99 header `controller.h`: grid constants, the alphabet, the
/// table (dense over the cells' bounding box) and `qsc_lookup(const double x[])`.

#include <cstdint>
#include <string>

#include "qsc/runtime/table.hpp"

namespace qsc::synth {

/// Tables whose bounding box holds more cells than this are not inlined: the header then keeps
/// the grid and the alphabet, and refers to the `.qsct` file for the table.
inline constexpr std::uint64_t kMaxInlineCells = 4u << 20;

std::string ControllerHeader(const runtime::ControllerTable& table, const std::string& qsct_file);

}  // namespace qsc::synth
