#pragma once
/// One rank's part of the memory-L abstraction (window_abstraction.hpp): the nodes whose current
/// cell lies in its slab of K (owned) and the nodes their successors are (the halo), numbered
/// locally, with the exact successors, out flags and Safe of the owned nodes. Every node also has
/// its global id: its number in the single-process abstraction (breadth first from the start
/// nodes), and every owned node the window it was first reached by there.
///
/// Ranks find the nodes together, one breadth-first level at a time: each expands its own nodes
/// of the level (in global order) and sends every successor it does not own to its owner with
/// the window and the (parent, input, met cell) it was reached by; an owner keeps, of a new node's
/// discoveries, the first in single-process order; rank 0 numbers the level's new nodes in that
/// order; the owners answer every discovery with the node's global id.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "qsc/synth/abstraction/abstraction.hpp"
#include "qsc/synth/distributed/rank_abstraction.hpp"
#include "qsc/synth/games/fixpoint.hpp"
#include "qsc/synth/memory/window_abstraction.hpp"
#include "qsc/synth/model/progress.hpp"
#include "qsc/synth/model/spec.hpp"
#include "qsc/synth/ranks/rank_exchange.hpp"

namespace qsc::synth {

struct RankWindowAbstraction {
  static constexpr std::uint32_t kNoNode = static_cast<std::uint32_t>(-1);

  unsigned memory = 1;
  std::size_t n = 0;
  /// Per local node: its global id and the K grid id of its current cell.
  std::vector<std::uint32_t> global;
  std::vector<std::uint64_t> cell;
  CellSet owned, safe;
  /// The node graph over local ids (halo nodes: every pair out, no successors).
  Abstraction graph;
  /// The local id of every node another rank holds as halo, with that rank, sorted.
  std::vector<std::pair<std::uint32_t, unsigned>> holders;
  /// (global id, local id) of every node, sorted.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> local_of_global;
  /// Per local node its window class (local ids); per class its cells and its name on every rank.
  std::vector<std::uint32_t> window_class, class_length;
  std::vector<std::string> class_keys;
  /// Per node, where its window starts in window_words (owned nodes only: the halo's are not kept).
  std::vector<std::uint64_t> window_first;
  std::vector<std::int64_t> window_words;
  /// Over all ranks (on rank 0): the nodes, and the distinct window classes and patterns.
  std::uint64_t nodes = 0, window_classes = 0, patterns = 0;

  std::uint32_t node_count() const { return static_cast<std::uint32_t>(global.size()); }
  /// The window an owned node was first reached by (halo nodes have none).
  Window WindowOf(std::uint32_t local) const;
  /// The local id of a node by its global id, or kNoNode when this rank has none.
  std::uint32_t LocalOfGlobal(std::uint32_t global_id) const;
};

/// Every rank calls it together, with its part of the memoryless abstraction (whose cell
/// numbering it uses) and the same memory. A rank whose nodes and transitions exceed
/// `memory_budget` (WindowSynthesisBytes; 0: the default) makes every rank throw BudgetExceeded
/// at $.synthesis.memory, rank 0 with its reason.
RankWindowAbstraction BuildRankWindowAbstraction(const Spec& spec, unsigned memory, const RankAbstraction& cells,
                                                 RankExchange& exchange, std::uint64_t memory_budget = 0,
                                                 const StepProgress& progress = {});

}  // namespace qsc::synth
