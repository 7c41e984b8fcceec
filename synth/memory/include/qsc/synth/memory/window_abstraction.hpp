#pragma once
/// The abstraction of memory L: its nodes are output windows (the last l <= L cells and the l − 1
/// inputs between them), reached from the one-cell start windows of the K cells through pairs
/// that cannot leave K. A window's knowledge (the states consistent with it) is an exact
/// polyhedron; its successors under u are the windows extended by (u, c') for every cell c' the
/// knowledge reaches, cut to their last L cells. Memory 1 is the memoryless abstraction.
///
/// Windows are not enumerated one by one. In cell units z = (x − o)/Δ the system is
/// z+ = A'z + γ_u + ω; write δ_k = c_k − A'c_{k−1} − γ_{u_{k−1}} for each step of a window. The
/// knowledge relative to the current cell depends only on the offsets (δ_1, …, δ_{l−1}), and so
/// does every later window's, so windows with one current cell and one offset sequence (a
/// *window class*) are one node: they have the same knowledge, Safe flag, out flags and
/// successors (an exact bisimulation quotient; the fixed points and the controller are the same
/// as over the windows themselves). A node is (current cell, class). The successor structure is
/// computed once per class and residue of A'c modulo the grid, and translated to every node.

#include <cstdint>
#include <vector>

#include "qsc/synth/abstraction/abstraction.hpp"
#include "qsc/synth/games/fixpoint.hpp"
#include "qsc/synth/model/grid.hpp"
#include "qsc/synth/model/progress.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth {

/// A window flattened: c_1 (n indices), u_1, c_2, …, u_{l−1}, c_l.
using Window = std::vector<std::int64_t>;

struct WindowAbstraction {
  static constexpr std::uint32_t kNoParent = static_cast<std::uint32_t>(-1);

  unsigned memory = 1;
  std::size_t n = 0;
  Grid k_grid;
  /// Per node, in the order found (the start nodes first, in the order of K's grid ids): the K
  /// grid id of its current cell, its window class, and the node and input it was first reached
  /// from (kNoParent for start nodes).
  std::vector<std::uint32_t> cell, window_class, parent, parent_input;
  /// Per window class: the cells of its windows.
  std::vector<std::uint32_t> class_length;
  /// (class, residue) pairs whose successor structure was computed from a polyhedron.
  std::uint64_t patterns = 0;
  /// Of them, those decided in interval arithmetic, without exact polyhedra (the plane, memory <= 2).
  std::uint64_t filtered_patterns = 0;
  std::uint64_t ahead_patterns = 0;  // of them, from geometry computed ahead on a second thread
  /// The node graph as an explicit abstraction over node ids (the fixed points run on it).
  Abstraction graph;
  CellSet safe;  // per node: its knowledge lies in the closed H box
  std::uint32_t start_nodes = 0;

  std::uint32_t node_count() const { return static_cast<std::uint32_t>(cell.size()); }
  std::size_t class_count() const { return class_length.size(); }
  /// The cells of a node's windows.
  std::size_t cells(std::uint32_t node) const { return class_length[window_class[node]]; }
  /// The current (last) cell of a node's windows.
  CellIndex CurrentCell(std::uint32_t node) const { return k_grid.Index(cell[node]); }
  /// The window a node was first reached by (one of the windows it stands for).
  Window WindowOf(std::uint32_t node) const;
};

/// Node ids are kept in one dense row of K's cells per class while classes × cells stays within
/// this many entries, by open addressing beyond.
inline constexpr std::uint64_t kDenseNodeIndexBudget = std::uint64_t{1} << 27;

/// How the node search decides its geometric questions: kFiltered decides what it can in interval
/// arithmetic (the plane, windows of at most 2 cells) and the rest exactly; kExact always uses
/// exact polyhedra. Both give the same abstraction.
enum class WindowGeometry { kFiltered, kExact };

/// Builds the nodes reachable from the start windows, with exact successors, out flags and Safe.
/// Throws BudgetExceeded at $.synthesis.memory as soon as the nodes and transitions found so far make
/// the synthesis's estimate (WindowSynthesisBytes) exceed `memory_budget` (0: the default).
/// `progress` gets the step "nodes": nodes expanded of the nodes found so far. With `threads` other
/// than 1 (0: all cores), the planar geometry of the next nodes is computed on a second thread.
WindowAbstraction BuildWindowAbstraction(const Spec& spec, unsigned memory,
                                         std::uint64_t dense_index_budget = kDenseNodeIndexBudget,
                                         std::uint64_t memory_budget = 0, const StepProgress& progress = {},
                                         WindowGeometry geometry = WindowGeometry::kFiltered, unsigned threads = 0);

}  // namespace qsc::synth
