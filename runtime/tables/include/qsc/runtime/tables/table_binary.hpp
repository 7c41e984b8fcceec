#pragma once
/// The compact binary controller table `.qsct` (version 1; version 2 is the memory table,
/// memory_table_binary.hpp), little-endian:
///   "QSCT" | u32 version = 1 | u32 n | u32 m | u32 inputs | spec name | objective (u32 length + text)
///   per axis: step, offset as (u32 length + exact text) and f64
///   per input, per component: (u32 length + exact text) and f64
///   i64 lower[n] | i64 upper[n]            bounding box of the table's cells
///   u8 layout (0 dense, 1 sparse) | u8 width (2 or 4 bytes per value)
///   dense:  per box cell, row-major: input value, steps value
///   sparse: u64 count, then per entry u64 linear box id, input value, steps value
///   input value: index, kNoInput (all ones − 1) or kAbsent (all ones); steps: all ones = none
///   u64 FNV-1a checksum of every byte before it

#include <string>
#include <string_view>

#include "qsc/runtime/tables/table.hpp"

namespace qsc::runtime {

std::string ControllerBinary(const ControllerTable& table);

/// Throws TableError on a wrong magic, version, size, or checksum (truncated or corrupted files), and
/// on exact fields the doubles beside them do not round (CheckExactFields).
ControllerTable ParseControllerBinary(std::string_view bytes);

/// Reads controller.json or .qsct (by content). Throws TableUnreadable or TableError.
ControllerTable ReadController(const std::filesystem::path& path);

}  // namespace qsc::runtime
