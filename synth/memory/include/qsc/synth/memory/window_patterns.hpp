#pragma once
// The window classes of a memory-L abstraction and their successor patterns, shared by the
// single-process builder (window_abstraction.cpp) and the ranks' (rank_window_abstraction.cpp):
// a class is the offset sequence (δ_1, …, δ_{l−1}) of its windows, and a pattern the successor
// structure of a (class, residue of A'c modulo the grid) pair, translated to every node by its
// floor(A'c). Class ids are local to one WindowPatterns; ClassKey names a class across processes.
// In the plane at memory 2 a pattern is first decided in interval arithmetic (planar_filter.hpp),
// and computed from exact polyhedra only where that cannot decide; a class keeps one window and
// computes its exact knowledge only when asked.

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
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
  void clear() { lower.clear(), upper.clear(), first.clear(), met.clear(), met_class.clear(); }
};

// A window extended by (input u, cell) and cut to its last `memory` cells.
Window ExtendedWindow(const Window& window, std::uint32_t u, const CellIndex& cell, unsigned memory);

class PlanarFilter;
struct PlanarSuccessors;

// A node's successors as the planar filter decides them, worked out ahead of its expansion (on
// another thread) from a copy of what they depend on: its class's window and its current cell.
struct AheadGeometry {
  Window window;
  std::array<std::int64_t, 2> shift{};  // current cell − the window's last cell
  bool decided = false;                 // else the exact path makes the pattern
  std::unique_ptr<PlanarSuccessors> successors;
  AheadGeometry();
  ~AheadGeometry();
  AheadGeometry(AheadGeometry&&) noexcept;
  AheadGeometry& operator=(AheadGeometry&&) noexcept;
};

class WindowPatterns {
 public:
  // Class 0 is the start class (one-cell windows).
  WindowPatterns(const Spec& spec, unsigned memory, WindowGeometry geometry = WindowGeometry::kFiltered);
  ~WindowPatterns();

  const CellRange& k() const { return k_; }
  const Grid& k_grid() const { return k_grid_; }
  std::size_t class_count() const { return classes_.size(); }
  std::size_t pattern_count() const { return patterns_.size(); }
  /// Of them, those kept for reuse (see PatternOf).
  std::size_t kept_pattern_count() const { return kept_patterns_; }
  /// Of the patterns, those decided in interval arithmetic without an exact polyhedron.
  std::size_t filtered_pattern_count() const { return filtered_patterns_; }
  /// Of them, those made from geometry computed ahead (ComputeAhead).
  std::size_t ahead_pattern_count() const { return ahead_patterns_; }
  /// About the bytes its classes (knowledge, offsets) and patterns hold: with generic data nearly
  /// every node has a class and a pattern of its own, so this grows with the nodes and counts
  /// against the memory budget beside the nodes and transitions.
  std::uint64_t bytes() const { return bytes_; }
  std::uint32_t class_length(std::uint32_t klass) const {
    return static_cast<std::uint32_t>(classes_[klass].offsets.size() + 1);
  }
  // A node of this class at cell c has its knowledge in the closed H box.
  bool Safe(std::uint32_t klass, const CellIndex& c);

  // The pattern of a node (class, current cell c), with floor(A'c) in `floor_a`; computed when
  // new, from `window_of_node` (one of the node's windows) when it meets a new class cut to L cells,
  // and from `ahead` (Ahead's and ComputeAhead's of this node) when given. Valid until the next call.
  const WindowPattern& PatternOf(std::uint32_t klass, const CellIndex& c, std::vector<std::int64_t>& floor_a,
                                 const std::function<Window()>& window_of_node, const AheadGeometry* ahead = nullptr);
  // Whether nearly every node makes a pattern of its own (generic data, in the plane at memory
  // 2): then their planar geometry is worth computing ahead, on another thread.
  bool WorthComputingAhead() const;
  // What a node's geometry depends on, copied into `node` (the patterns may grow while it is
  // computed).
  void Ahead(std::uint32_t klass, const CellIndex& c, AheadGeometry& node) const;
  // The planar filter's answer for it; on any thread, beside any other call.
  void ComputeAhead(AheadGeometry& node) const;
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
    Window window;                       // one of its windows; its last cell is where knowledge is stated
    std::optional<Polyhedron> knowledge;  // computed when first needed
    // A node with current cell c is Safe when safe_lower <= c <= safe_upper on every axis (once
    // computed: empty before).
    std::vector<std::int64_t> safe_lower, safe_upper;
  };
  struct VectorHash {
    template <class T>
    std::size_t operator()(const std::vector<T>& v) const {
      std::size_t h = 0x9e3779b97f4a7c15ULL;
      for (T x : v) h = (h ^ static_cast<std::size_t>(x)) * 0x100000001b3ULL;
      return h ^ (h >> 29);
    }
  };

  std::uint32_t AddClass(Class wc);
  CellIndex ClassCell(std::uint32_t klass) const;
  // floor and residue (in [0, q)) of q·(A'c)_i / q, the image of cell c on axis i in cell units.
  void SplitImage(const CellIndex& c, std::size_t i, __int128& floor, __int128& residue) const;
  const Polyhedron& ExactKnowledge(std::uint32_t klass);
  void ComputeSafeBounds(std::uint32_t klass);
  // floor and residue of A'c per axis (SplitImage), worked out once for a node's transitions.
  struct ImageSplit {
    __int128 floor[kMaxDimension], residue[kMaxDimension];
  };
  ImageSplit SplitOf(const CellIndex& c) const;
  // The id of δ = to − A'from − β_u, from an exact integer key (see the constructor).
  std::uint32_t OffsetId(const CellIndex& from, std::uint32_t u, const CellIndex& to);
  std::uint32_t OffsetId(const ImageSplit& from, std::uint32_t u, const CellIndex& to);
  RationalVector OffsetValue(std::uint32_t id) const;
  // The class of these offsets; a new one gets window() and, when given, this exact knowledge.
  std::uint32_t ClassOf(const std::vector<std::uint32_t>& offsets, const std::function<Window()>& window, Polyhedron* knowledge);
  // Into `p` (its storage reused).
  void MakePattern(std::uint32_t klass, const CellIndex& c, const std::vector<std::int64_t>& floor_a,
                   const std::function<Window()>& window_of_node, const AheadGeometry* ahead, bool& filtered,
                   WindowPattern& p);
  bool MakeFilteredPattern(std::uint32_t klass, const CellIndex& c, const std::vector<std::int64_t>& floor_a,
                           const std::function<Window(std::uint32_t, const CellIndex&)>& extended,
                           const AheadGeometry* ahead, WindowPattern& p);

  const Spec& spec_;
  unsigned memory_;
  std::size_t n_;
  CellRange k_;
  Grid k_grid_;
  std::vector<RationalVector> input_shift_;  // B·u per input
  std::int64_t denominator_ = 1;
  std::vector<std::int64_t> scaled_a_;  // denominator · A', row-major
  // β_u = (A·o + B·u − o)/Δ = β_{group[u]} + (shift[u] + denominator·carry[u])/denominator.
  std::vector<RationalVector> beta_;
  std::vector<std::uint32_t> beta_group_;
  std::vector<std::int64_t> beta_shift_, beta_carry_;  // inputs × n
  std::unique_ptr<PlanarFilter> planar_;
  std::unique_ptr<PlanarSuccessors> planar_successors_;  // scratch of MakeFilteredPattern
  std::vector<Class> classes_;
  // Classes by their offset ids: of one offset (most classes at memory 2) in a row by id.
  std::unordered_map<std::vector<std::uint32_t>, std::uint32_t, VectorHash> class_of_;
  std::vector<std::uint32_t> class_of_offset_;
  // Offset keys (group, then ρ and t per axis) one after another, found by open addressing: with
  // generic data there is one per node and input and met cell, looked up ever again.
  std::vector<std::int64_t> offset_keys_;
  std::vector<std::uint32_t> offset_slots_;
  std::unordered_map<std::vector<std::int64_t>, std::uint32_t, VectorHash> pattern_of_;  // residue, class
  std::vector<WindowPattern> patterns_;  // empty (no `first`) where not kept
  WindowPattern unkept_;                 // the last pattern returned and not kept
  std::vector<std::uint32_t> offsets_scratch_;  // an extended window's offsets, before its class is known
  std::uint64_t pattern_hits_ = 0;
  std::size_t kept_patterns_ = 0;
  std::vector<std::vector<std::int64_t>> pattern_residue_;
  std::size_t filtered_patterns_ = 0, ahead_patterns_ = 0;
  std::uint64_t bytes_ = 0;
};

}  // namespace qsc::synth
