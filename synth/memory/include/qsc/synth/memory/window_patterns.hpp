#pragma once
// The window classes of a memory-L abstraction and their successor patterns, shared by the
// single-process builder (window_abstraction.cpp) and the ranks' (rank_window_abstraction.cpp):
// a class is the offset sequence (δ_1, …, δ_{l−1}) of its windows, and a pattern the successor
// structure of a (class, residue of A'c modulo the grid) pair, translated to every node by its
// floor(A'c). Class ids are local to one WindowPatterns; ClassKey names a class across processes.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include "qsc/synth/memory/window_abstraction.hpp"
#include "qsc/synth/model/grid.hpp"
#include "qsc/synth/model/polyhedron.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth {

// Per input, the cell range of the image and its met cells (relative to floor(A'c) of the node)
// with the class of each extended window.
struct WindowPattern {
  std::vector<std::int64_t> lower, upper;  // inputs × n
  std::vector<std::uint32_t> first;        // inputs + 1 offsets into the met entries
  std::vector<std::int64_t> met;           // n per entry
  std::vector<std::uint32_t> met_class;
};

// A window extended by (input u, cell) and cut to its last `memory` cells.
Window ExtendedWindow(const Window& window, std::uint32_t u, const CellIndex& cell, unsigned memory);

class WindowPatterns {
 public:
  // Class 0 is the start class (one-cell windows).
  WindowPatterns(const Spec& spec, unsigned memory);

  const CellRange& k() const { return k_; }
  const Grid& k_grid() const { return k_grid_; }
  std::size_t class_count() const { return classes_.size(); }
  std::size_t pattern_count() const { return patterns_.size(); }
  /// About the bytes its classes (knowledge, offsets) and patterns hold: with generic data nearly
  /// every node has a class and a pattern of its own, so this grows with the nodes and counts
  /// against the memory budget beside the nodes and transitions.
  std::uint64_t bytes() const { return bytes_; }
  std::uint32_t class_length(std::uint32_t klass) const {
    return static_cast<std::uint32_t>(classes_[klass].offsets.size() + 1);
  }
  // A node of this class at cell c has its knowledge in the closed H box.
  bool Safe(std::uint32_t klass, const CellIndex& c) const;

  // The pattern of a node (class, current cell c), with floor(A'c) in `floor_a`; computed when
  // new, from `window_of_node` (one of the node's windows) when it meets a new class cut to L cells.
  const WindowPattern& PatternOf(std::uint32_t klass, const CellIndex& c, std::vector<std::int64_t>& floor_a,
                                 const std::function<Window()>& window_of_node);
  // Whether the image under input u leaves K (the pair is out).
  bool Leaves(const WindowPattern& p, const std::vector<std::int64_t>& floor_a, std::uint32_t u) const;
  // f(K grid id of the successor's current cell, its class) for every met cell under input u, in
  // the pattern's order.
  template <class F>
  void ForEachSuccessor(const WindowPattern& p, const std::vector<std::int64_t>& floor_a, std::uint32_t u, F&& f) const {
    for (std::uint32_t e = p.first[u]; e < p.first[u + 1]; ++e) {
      std::uint64_t id = 0;
      for (std::size_t i = 0; i < n_; ++i)
        id = id * static_cast<std::uint64_t>(k_grid_.extent(i)) +
             static_cast<std::uint64_t>(floor_a[i] + p.met[e * n_ + i] - k_.lower[i]);
      f(static_cast<std::uint32_t>(id), p.met_class[e]);
    }
  }

  // The class of a window (of at most L cells), added when new.
  std::uint32_t ClassOfWindow(const Window& window);
  // A class's offsets as exact text: the same on every process for the same class.
  std::string ClassKey(std::uint32_t klass) const;
  // The pattern keys: ClassKey and residue, one text per pattern.
  std::vector<std::string> PatternKeys() const;

 private:
  struct Class {
    std::vector<std::uint32_t> offsets;  // ids of δ_1 … δ_{l−1}
    CellIndex cell;                      // the current cell its knowledge is stated at
    Polyhedron knowledge{0};
    // A node with current cell c is Safe when safe_lower <= c <= safe_upper on every axis.
    std::vector<std::int64_t> safe_lower, safe_upper;
  };
  struct VectorHash {
    std::size_t operator()(const std::vector<std::int64_t>& v) const;
  };

  std::uint32_t AddClass(Class wc);
  std::uint32_t OffsetId(const RationalVector& delta);
  RationalVector Offset(const CellIndex& from, std::uint32_t u, const CellIndex& to) const;
  std::uint32_t ClassOf(std::vector<std::uint32_t> offsets, const CellIndex& cell, const std::function<Polyhedron()>& knowledge);
  WindowPattern MakePattern(std::uint32_t klass, const CellIndex& c, const std::vector<std::int64_t>& floor_a,
                            const std::function<Window()>& window_of_node);
  Polyhedron Knowledge(const Window& window) const;

  const Spec& spec_;
  unsigned memory_;
  std::size_t n_;
  CellRange k_;
  Grid k_grid_;
  std::vector<RationalVector> input_shift_;  // B·u per input
  std::int64_t denominator_ = 1;
  std::vector<std::int64_t> scaled_a_;  // denominator · A', row-major
  std::vector<Class> classes_;
  std::map<std::vector<std::uint32_t>, std::uint32_t> class_of_;
  std::map<RationalVector, std::uint32_t> offset_id_;
  std::vector<const RationalVector*> offset_of_id_;
  std::unordered_map<std::vector<std::int64_t>, std::uint32_t, VectorHash> pattern_of_;  // residue, class
  std::vector<WindowPattern> patterns_;
  std::vector<std::vector<std::int64_t>> pattern_residue_;
  std::uint64_t bytes_ = 0;
};

}  // namespace qsc::synth
