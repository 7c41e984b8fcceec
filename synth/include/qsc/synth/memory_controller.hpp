#pragma once
/// The controller of memory L as a table: one node per basin window with its input and steps,
/// and for each cell the closed loop can observe next, the node it leads to.

#include "qsc/runtime/memory_table.hpp"
#include "qsc/synth/controller.hpp"
#include "qsc/synth/fixpoint.hpp"
#include "qsc/synth/window_abstraction.hpp"

namespace qsc::synth {

/// The basin nodes (numbered in node order) of a window abstraction whose node graph the fixed
/// points and the choice were computed on.
runtime::MemoryTable MakeMemoryTable(const Spec& spec, const WindowAbstraction& windows, const Abstraction& graph,
                                     const FixpointResult& fixpoint, const ControllerChoice& choice);

}  // namespace qsc::synth
