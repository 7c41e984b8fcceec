#pragma once
/// Exact convex polyhedra with strict and non-strict faces, as the knowledge of an output window
/// needs them: half-open cells intersected with affine images. Rows are a·x ≤ b or a·x < b over
/// exact rationals; variables are eliminated by Fourier–Motzkin (a combination is strict when
/// either row is), which is exact, and equalities by substitution.

#include <cstddef>
#include <optional>
#include <vector>

#include "qsc/synth/model/exact.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth {

struct LinearRow {
  RationalVector a;
  Rational b;
  bool strict = false;  // a·x < b, else a·x ≤ b
};

/// The exact range of one coordinate over a polyhedron: [lower, upper] with attainment flags,
/// a missing end being unbounded.
struct CoordinateRange {
  std::optional<Rational> lower, upper;
  bool lower_attained = false, upper_attained = false;
};

class Polyhedron {
 public:
  explicit Polyhedron(std::size_t dimension) : dimension_(dimension) {}

  /// The half-open cell of a grid: [o + (k − ½)Δ, o + (k + ½)Δ) per coordinate.
  static Polyhedron Cell(const Spec& spec, const std::vector<std::int64_t>& cell);

  std::size_t dimension() const { return dimension_; }
  const std::vector<LinearRow>& rows() const { return rows_; }
  /// Adds a·x ≤ b (< when strict); a row with a = 0 that fails makes the polyhedron empty.
  void Add(RationalVector a, Rational b, bool strict);
  void Intersect(const Polyhedron& other);

  bool Empty() const;
  /// The range of one coordinate over the (non-empty) polyhedron.
  CoordinateRange Range(std::size_t axis) const;
  /// {A x + b + w : x in this polyhedron, w in W} (W closed; none: w = 0).
  Polyhedron Image(const RationalMatrix& a, const RationalVector& b, const std::optional<Box>& w) const;
  /// The polyhedron moved by `shift`.
  Polyhedron Translated(const RationalVector& shift) const;
  /// Drops rows that the others imply (exact: each is tested against the rest).
  void RemoveRedundant();

 private:
  std::size_t dimension_;
  std::vector<LinearRow> rows_;
  bool infeasible_ = false;
};

}  // namespace qsc::synth
