#pragma once
/// The exact successor test. Every cell's image `A·cell ⊕ W` is one zonotope translated, so the
/// facet normals of `A·cell ⊕ W ⊕ cell` and their radii are computed once per problem; scaled by a
/// common denominator, each separating-axis comparison becomes an exact integer comparison.
/// Half-open cells are the limit of closed boxes shrunk by a symbolic ε → 0+: the ε-terms are the
/// same for every cell, so they reduce to a closed/open flag at each end of each normal's interval.

#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "qsc/synth/model/grid.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth {

/// Integer arithmetic the comparisons need, chosen from a bound on every intermediate value.
enum class Arithmetic { kInt64, kInt128, kGmp };

std::string_view ArithmeticName(Arithmetic arithmetic);

class ImageShape {
 public:
  /// `k_cells` bounds the source cells; `arithmetic` forces a wider kind than the bound needs (tests).
  ImageShape(const Spec& spec, const CellRange& k_cells,
             std::optional<Arithmetic> arithmetic = std::nullopt);
  ~ImageShape();
  ImageShape(ImageShape&&) noexcept;
  ImageShape& operator=(ImageShape&&) noexcept;

  /// Post(cell, input) inside K: appends K-grid ids (ascending) and returns true, or returns false
  /// when some state of the cell can reach a point outside the cells of K (the pair is *out*).
  bool Successors(const CellIndex& cell, std::size_t input, const Grid& k_grid,
                  std::vector<std::uint32_t>& successors) const;

  /// Successors() for every input of a cell in turn: appends successor ids to `targets` (none for
  /// an out pair), one count and one out flag per input.
  void CellSuccessors(const CellIndex& cell, const Grid& k_grid, std::vector<std::uint32_t>& targets,
                      std::vector<std::uint32_t>& counts, std::vector<std::uint8_t>& out) const;

  /// Whether some state of `cell` under `input` (and some w in W) lands in `target`; `target` must
  /// lie within one cell of the K cells (std::out_of_range otherwise: the bound on intermediate
  /// values only covers those).
  bool Meets(const CellIndex& cell, std::size_t input, const CellIndex& target) const;

  /// Every cell of the unbounded grid that the image of (cell, input) meets, as n coordinates per
  /// cell, row-major ascending. The range given at construction must contain `cell` and the whole
  /// image (std::logic_error otherwise).
  void LatticeSuccessors(const CellIndex& cell, std::size_t input, std::vector<std::int64_t>& cells) const;

  std::size_t normal_count() const;
  Arithmetic arithmetic() const;

  class Kernel;

 private:
  std::unique_ptr<Kernel> kernel_;
  CellRange k_cells_;
};

}  // namespace qsc::synth
