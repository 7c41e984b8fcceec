#pragma once
/// The closed-form theory for single-input systems: controllable canonical form,
/// hypercube bounds, the dead-beat gain and the explicit rounding controller.

#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "qsc/synth/model/spec.hpp"

namespace qsc::synth {

/// A single-input alphabet of the form μ·{lo, ..., hi} with lo <= 0 <= hi.
struct UniformAlphabet {
  Rational mu;
  Integer lo, hi;
  /// N with |u| <= (N + 1/2)μ covered symmetrically: min(−lo, hi).
  Integer N() const { return -lo < hi ? Integer(-lo) : hi; }
};

std::optional<UniformAlphabet> DetectUniformAlphabet(const Spec& spec);

struct Theory {
  bool single_input = false;
  bool controllable = false;
  /// det(zI − A) = zⁿ + a[n−1] zⁿ⁻¹ + … + a[0]; in canonical form z_n⁺ = −a·z + u.
  RationalVector a;
  Rational S;        // ‖a‖₁
  Rational abs_det;  // |det A| = |a[0]|
  std::vector<std::complex<double>> eigenvalues;
  /// x = T z maps canonical coordinates to the spec's; its 2-norm condition number.
  RationalMatrix T;
  double condition_T = 0;
  bool ill_conditioned = false;  // condition_T > 1e8
  bool canonical_coordinates = false;  // A is the companion matrix of a and b = e_n

  std::optional<UniformAlphabet> alphabet;
  /// Canonical-coordinate bounds (canonical spec, uniform alphabet, equal steps, zero offset).
  std::optional<Rational> exact_state_min_half_width;  // μ/2, or 0 when S <= 1
  std::optional<Rational> h_star;                      // (μ + ΔS)/2
  std::optional<Rational> j_min, j_max;                // h* <= j <= (N + 1/2)μ/S − Δ/2, when not empty

  /// x-coordinates: dead-beat gain (A − b kᵀ)ⁿ = 0 by Ackermann, ε = μ/2 + ½ Σ|k_i|Δ_i, and the
  /// box bound of {Σ_{i<n} A_clⁱ b s_i : |s_i| <= ε}.
  RationalVector k;
  std::optional<Rational> epsilon;
  RationalVector box_bound;

  std::vector<std::string> notes;  // why a figure is missing
};

Theory Analyze(const Spec& spec);

/// Why the rounding controller cannot be built for this spec, or nullopt when it can.
std::optional<std::string> RoundingUnavailable(const Theory& theory);

/// The rounding controller's input index per K cell: u = μ·round(−kᵀŷ/μ) (ŷ the cell centre,
/// round half up), saturated to the alphabet. Throws std::invalid_argument when unavailable.
std::vector<std::uint32_t> RoundingInputs(const Spec& spec, const Theory& theory, const Grid& k_grid);

}  // namespace qsc::synth
