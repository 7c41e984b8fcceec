#pragma once
/// The abstraction of memory L: its nodes are output windows (the last l <= L cells and the l − 1
/// inputs between them), reached from the one-cell start windows of the K cells through pairs
/// that cannot leave K. A window's knowledge (the states consistent with it) is an exact
/// polyhedron; its successors under u are the windows extended by (u, c') for every cell c' the
/// knowledge reaches, cut to their last L cells. Memory 1 is the memoryless abstraction.

#include <cstdint>
#include <vector>

#include "qsc/synth/abstraction.hpp"
#include "qsc/synth/fixpoint.hpp"
#include "qsc/synth/spec.hpp"

namespace qsc::synth {

/// A window flattened: c_1 (n indices), u_1, c_2, …, u_{l−1}, c_l.
using Window = std::vector<std::int64_t>;

struct WindowAbstraction {
  unsigned memory = 1;
  std::size_t n = 0;
  /// Per node, in the order found; the first K-cell-count nodes are the start windows, in the
  /// order of K's grid ids.
  std::vector<Window> windows;
  /// The node graph as an explicit abstraction over node ids (the fixed points run on it).
  Abstraction graph;
  CellSet safe;  // per node: its knowledge lies in the closed H box
  std::uint32_t start_nodes = 0;

  std::size_t cells(std::uint32_t node) const { return (windows[node].size() + 1) / (n + 1); }
  /// The current (last) cell of a node's window.
  std::vector<std::int64_t> CurrentCell(std::uint32_t node) const {
    return {windows[node].end() - static_cast<std::ptrdiff_t>(n), windows[node].end()};
  }
};

/// Builds the nodes reachable from the start windows, with exact successors, out flags and Safe.
WindowAbstraction BuildWindowAbstraction(const Spec& spec, unsigned memory);

}  // namespace qsc::synth
