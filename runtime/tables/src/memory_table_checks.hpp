#pragma once
// What the memory table readers (controller.json, .qsct) check once every node is read.

#include <string>

#include "qsc/runtime/tables/memory_table.hpp"

namespace qsc::runtime {

/// Checks that no two nodes have one window (so one start node per cell), indexes the start
/// nodes and checks the exact fields (CheckExactFields). `where` names the nodes in the messages
/// ("$.nodes"). Throws TableError.
void CheckWindowsAndIndex(MemoryTable& table, const std::string& where);

}  // namespace qsc::runtime
