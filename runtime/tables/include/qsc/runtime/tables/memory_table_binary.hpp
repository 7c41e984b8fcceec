#pragma once
/// The memory table (finite-state machine) as a `.qsct` file, version 2, little-endian. It begins
/// as the table of cells does (table_binary.hpp), with the version telling the kinds apart:
///   "QSCT" | u32 version = 2 | u32 n | u32 m | u32 inputs | spec name | objective (u32 length + text)
///   per axis: step, offset as (u32 length + exact text) and f64
///   per input, per component: (u32 length + exact text) and f64
///   u32 memory L | u32 node count V
///   per node: u8 l (window cells, 1..L) | i32 input (-1: none required) | u32 steps (all ones: none)
///             | i64 cells[l·n] (oldest first) | u32 window inputs[l − 1]
///   u64 next_begin[V + 1]: node v's next entries are next_begin[v] .. next_begin[v + 1] − 1 (CSR)
///   per next entry, node by node, sorted by cell: i64 cell[n] | u32 node
///   u64 FNV-1a checksum of every byte before it

#include <string>
#include <string_view>

#include "qsc/runtime/tables/memory_table.hpp"

namespace qsc::runtime {

/// The `.qsct` bytes of a memory table.
std::string MemoryControllerBinary(const MemoryTable& table);

/// Parses a memory `.qsct` file, as carefully as ParseMemoryControllerJson (structure, ranges,
/// sorted distinct next cells, unique windows, exact fields). Throws TableError naming what is
/// wrong on a wrong magic, version, size or checksum (truncated or corrupted files) and on an
/// invalid table.
MemoryTable ParseMemoryControllerBinary(std::string_view bytes);

}  // namespace qsc::runtime
