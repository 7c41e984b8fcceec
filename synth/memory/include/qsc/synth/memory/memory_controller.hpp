#pragma once
/// The controller of memory L as a table: one node per basin window with its input and steps,
/// and for each cell the closed loop can observe next, the node it leads to.

#include <cstdint>
#include <span>

#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/synth/games/controller.hpp"
#include "qsc/synth/games/fixpoint.hpp"
#include "qsc/synth/memory/window_abstraction.hpp"

namespace qsc::synth {

/// The basin nodes (numbered in node order) of a window abstraction whose node graph the fixed
/// points and the choice were computed on.
runtime::MemoryTable MakeMemoryTable(const Spec& spec, const WindowAbstraction& windows, const Abstraction& graph,
                                     const FixpointResult& fixpoint, const ControllerChoice& choice);

/// A table node's window: c_1, u_1, …, c_l; and the node's cells and inputs from one.
Window WindowOfNode(const runtime::MemoryNode& node, std::size_t n);
void SetNodeWindow(runtime::MemoryNode& node, std::span<const std::int64_t> window, std::size_t n);

}  // namespace qsc::synth
