#pragma once
// The successor structure of a node of memory at most 2 in the plane, decided in interval
// arithmetic (interval.hpp) where the exact answer is certain, so that generic data (plants
// sampled in full precision, where nearly every window is a class of its own) need no exact
// polyhedra. Anything it cannot decide it reports, and the caller takes the exact path.
//
// The knowledge of a two-cell window (p, u, d) is X = cell(d) ∩ Z with the zonotope
// Z = A·cell(p) + B·u + W: its faces are the lines along each generator (A's columns times half
// a step, W's half widths), at the support values c·ν ± Σ|g·ν|. X is the cell box clipped by
// them. The image of X under v meets cell e when A·X meets the box cell(e) − B·v − W (a box,
// as W is one), decided by separating axes: A·X's edge normals and the coordinate axes.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "qsc/synth/model/interval.hpp"
#include "qsc/synth/memory/window_abstraction.hpp"
#include "qsc/synth/model/grid.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth {

using IntervalPoint = std::array<Interval, 2>;
// A vertex of a knowledge polygon, and the faces of its cell it lies on exactly (bit 2i: the lower
// face of axis i, bit 2i + 1: the upper): there the polygon's range is known exactly.
struct IntervalVertex {
  IntervalPoint at;
  std::uint8_t faces = 0;
};
// A convex polygon with non-empty interior, its vertices counter-clockwise.
using IntervalPolygon = std::vector<IntervalVertex>;

// Per input, the cell range of the image (absolute cell indices, n per input) and the met cells
// in the order the exact path lists them (the last axis fastest).
struct PlanarSuccessors {
  std::vector<std::int64_t> lower, upper;
  std::vector<std::uint32_t> first;
  std::vector<std::int64_t> met;
  void clear() { lower.clear(), upper.clear(), first.clear(), met.clear(); }
};

class PlanarFilter {
 public:
  // A filter when the spec is planar, A is certainly invertible and its numbers are moderate
  // (below 2^100, so that nothing overflows); none otherwise.
  static std::optional<PlanarFilter> For(const Spec& spec, const CellRange& k, const std::vector<RationalVector>& input_shift);

  // The knowledge of a window of one or two cells, moved by `shift` cells; none when a vertex is
  // too close to a clipping line to say on which side it lies.
  std::optional<IntervalPolygon> Knowledge(const Window& window, const std::array<std::int64_t, 2>& shift) const;
  // The Safe bounds of a knowledge stated at `cell` (see WindowPatterns::Class); false when a
  // bound is too close to a cell face.
  bool SafeBounds(const IntervalPolygon& x, const CellIndex& cell, std::vector<std::int64_t>& lower,
                  std::vector<std::int64_t>& upper) const;
  // The successors of a node with knowledge x under every input; false when one is undecided.
  bool Successors(const IntervalPolygon& x, PlanarSuccessors& out) const;

 private:
  PlanarFilter() = default;
  IntervalPoint CellLower(std::int64_t c0, std::int64_t c1) const;
  // floor((value − o)/Δ + ½) on an axis: the cell holding a coordinate strictly inside it.
  std::optional<std::int64_t> CellOf(std::size_t axis, Interval value) const;
  static void Clip(IntervalPolygon& polygon, const IntervalPoint& normal, Interval bound, bool& undecided);

  Interval a_[2][2];
  bool flips_ = false;  // det A < 0: A reverses the orientation
  Interval offset_[2], step_[2], w_lower_[2], w_upper_[2], h_lower_[2], h_upper_[2];
  // The Safe bounds of a knowledge that reaches its cell's lower (upper) face on an axis:
  // ceil((H.lower − o)/Δ + ½) and floor((H.upper − o)/Δ − ½), exact.
  std::int64_t face_safe_lower_[2], face_safe_upper_[2];
  bool disturbed_[2] = {false, false};
  std::vector<IntervalPoint> input_shift_;
  CellRange k_;
};

}  // namespace qsc::synth
