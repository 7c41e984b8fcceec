#pragma once
// The certificate's own geometry: which cells the image of a cell meets, decided per distinct
// translation offset, sharing nothing with the abstraction's separating-axis test.
//
// In grid units the image of cell k under input u is Ã·(k + ξ) + b_u + w/Δ, ξ ∈ [−1/2, 1/2)ⁿ.
// With D the common denominator of Ã and every b_u, z = D(Ã·k + b_u) is an integer vector and
// z = D·q + ρ (0 ≤ ρ < D) splits it into a cell q and a residue ρ: the targets met are q + δ for
// a list of δ that depends on ρ alone. The list is decided once per residue, by the meeting
// condition projected with Fourier–Motzkin (exact, strict faces kept), evaluated in 128-bit
// integers while the data allow it and in GMP integers beyond; by exact LPs where the
// projection grows too large. Nothing here depends on the size of D.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "qsc/synth/model/exact.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth::meeting {

/// Whether the half-open target cell at offset d = A·centre(cell) + B·u − centre(target) meets the
/// image of the half-open source cell (and W): one exact LP (strict faces by a slack). Every LP
/// here is first answered in floating point and the answer checked exactly (a point satisfying
/// every row, or a combination of rows excluding the variables' box); CGAL's exact solver decides
/// where that check fails. `guided` (if given) counts the LPs the check decided.
bool LpMeetsAtOffset(const Spec& spec, const RationalVector& d, std::uint64_t* guided = nullptr);

/// A window of the memory-L semantics: l cells (n indices each, flattened, oldest first) and the
/// l − 1 alphabet indices between them. Its knowledge is the set of x_l with x_1..x_{l−1} and
/// w_1..w_{l−1} in W such that x_s lies in the half-open cell c_s and x_{s+1} = A x_s + B u_s + w_s.
/// The centre of cell k on an axis: offset + k·Δ.
Rational Centre(const Spec& spec, std::size_t axis, std::int64_t k);
/// A·centre(cell) + B·u.
RationalVector ImageCentre(const Spec& spec, std::span<const std::int64_t> cell, std::size_t input);

struct WindowLp {
  std::span<const std::int64_t> cells;
  std::span<const std::int32_t> inputs;
};

/// Whether some state of the window's knowledge, under `input` and some w in W, lands in the
/// half-open target cell: one exact LP over (ξ_1, w_1..w_l, s), ξ_t the state relative to its
/// cell's centre (the later ones substituted through the dynamics), strict faces through the
/// slack s (0 <= s <= 1, maximised).
bool LpWindowMeets(const Spec& spec, const WindowLp& window, std::size_t input, std::span<const std::int64_t> target,
                   std::uint64_t* guided = nullptr);

/// Whether some state of the window's knowledge has x_l,axis > bound (`above`) or < bound: one
/// exact LP as above. The knowledge's closure lies in the closed box [lower, upper] iff neither
/// x_l,i > upper_i nor x_l,i < lower_i is feasible on any axis.
bool LpWindowBeyond(const Spec& spec, const WindowLp& window, std::size_t axis, const Rational& bound, bool above,
                    std::uint64_t* guided = nullptr);

/// The meeting condition projected onto the offset g (grid units: the image centre minus the
/// target centre) as integer rows c·g ≤ b (or <) over g = numerator / D.
class ProjectedCondition {
 public:
  static constexpr std::size_t kMaxRows = 4096;

  ProjectedCondition(const Spec& spec, const RationalMatrix& grid_a, const Integer& denominator);

  /// False when Fourier–Motzkin exceeded kMaxRows (then only LPs decide).
  bool available() const { return available_; }
  std::size_t rows() const { return rows_.size(); }
  /// Whether the rows also fit a 128-bit evaluation for numerators below `numerator_bound`.
  bool FitsInt128(const Integer& numerator_bound) const;

  bool Meets(const std::vector<__int128>& numerator) const;  // needs FitsInt128
  bool Meets(const IntegerVector& numerator) const;

 private:
  struct Row {
    RationalVector a;  // over (ξ, g)
    Rational b;
    bool strict = false;
  };
  struct IntegerRow {
    IntegerVector c;
    Integer b;
    bool strict = false;
  };
  struct Int128Row {
    std::vector<__int128> c;
    __int128 b = 0;
    bool strict = false;
  };
  std::vector<Row> Eliminate(const std::vector<Row>& rows, std::size_t x);

  std::size_t n_;
  bool available_ = true, never_ = false;
  std::vector<IntegerRow> rows_;
  std::vector<Int128Row> rows_128_;
  Integer largest_coefficient_ = 0;
};

/// How many target candidates were decided, and how.
struct DecisionCounts {
  std::size_t projected = 0, programs = 0;
  std::uint64_t guided = 0;  // of the programs, those decided by the exact check of a floating-point answer
};

/// The translation structure of a spec (Ã, b_u, D) and the per-residue decisions.
class Translation {
 public:
  explicit Translation(const Spec& spec);

  std::size_t n() const { return n_; }
  const Integer& denominator() const { return denominator_; }
  /// D·Ã and D·b_u as exact integers.
  const Integer& ScaledA(std::size_t i, std::size_t j) const { return scaled_a_[i * n_ + j]; }
  const Integer& ScaledB(std::size_t u, std::size_t i) const { return scaled_b_[u * n_ + i]; }
  std::size_t projection_rows() const { return projection_.available() ? projection_.rows() : 0; }
  bool projection_available() const { return projection_.available(); }

  /// Appends the met offsets δ for residue ρ (0 ≤ ρ_i < D), n per cell, in lexicographic order.
  void Decide(const IntegerVector& rho, std::vector<std::int64_t>& met, DecisionCounts& counts) const;

 private:
  static RationalMatrix GridA(const Spec& spec);
  static RationalMatrix GridB(const Spec& spec);  // one row per input
  static Integer Denominator(const RationalMatrix& grid_a, const RationalMatrix& grid_b);

  const Spec& spec_;
  std::size_t n_;
  RationalMatrix grid_a_, grid_b_;
  Integer denominator_;
  IntegerVector scaled_a_, scaled_b_;
  RationalVector hull_centre_, hull_radius_;  // of Ã·ξ + w/Δ, per axis
  ProjectedCondition projection_;
  bool int128_ = false;  // projection evaluated in 128-bit integers
};

}  // namespace qsc::synth::meeting
