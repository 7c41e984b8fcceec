#pragma once
/// The independent checker of a memory-L controller table (runtime::MemoryTable: nodes over
/// output windows). It shares no geometry with the engine's window abstraction (Fourier–Motzkin
/// on knowledge polyhedra): which cells a node's image meets and whether its knowledge lies in H
/// are decided by exact linear programs over the lifted variables of the window (x_1..x_l,
/// w_1..w_l; CGAL's QP solver, strict faces through one slack), each candidate cell taken from
/// an interval hull of the knowledge propagated through the window. The closed loop over the
/// nodes is analysed with Boost.Graph exactly as the memoryless certificate analyses cells.
///
/// Sound means: every node's window is well formed (1..L cells of K, inputs in the alphabet,
/// no window twice); every node with an input cannot leave K, has a `next` entry exactly for the
/// cells it can meet, each pointing at the node of the window extended by (input, cell) and cut
/// to its last L cells; every closed-loop cycle lies in Safe nodes (knowledge in the closed H;
/// for `reach`: no cycle before a Safe node, and input −1 only at Safe nodes); and every claimed
/// `steps` equals the recomputed worst case. J is covered when every J cell (outer cells) has a
/// start node (its one-cell window).

#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/synth/certificate/certify.hpp"
#include "qsc/synth/model/progress.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth {

/// Certifies `table` for `spec` at memory `memory` (the table's own `memory` must be the same).
/// `entries` counts nodes, `transitions` the (node, met cell) pairs, `candidates` the candidate
/// cells decided, `linear_programs` the LPs solved; a failure names the first failing node by
/// its window (e.g. `node [0], 3, [1] with input 5 can leave K (reaches cell [3])`) and
/// `failing_cell` is that node's current (last) cell. `progress` gets the steps "nodes" (nodes
/// checked of all nodes), then "closed loop" (its checks done of 3: J coverage, the components,
/// cycles and steps). The nodes are checked on `threads` threads (0: all hardware threads); the
/// verdict and the failure named do not depend on them, the count of LPs does (each thread keeps
/// its own answers).
Certificate CertifyMemory(const Spec& spec, const runtime::MemoryTable& table, unsigned memory,
                          const StepProgress& progress = {}, unsigned threads = 0);

}  // namespace qsc::synth
