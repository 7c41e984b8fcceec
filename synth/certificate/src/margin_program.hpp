#pragma once
// A floating-point guide for the certificate's exact LPs: the largest margin t by which a point v
// satisfies every row a_i·v <= b_i, max t subject to a_i·v + t <= b_i. Its answer is never
// trusted: a positive margin gives a point to check exactly, a negative one the multipliers of a
// combination of rows to check exactly (a Farkas certificate); only what those checks confirm
// decides an LP.

#include <cstddef>
#include <optional>
#include <vector>

namespace qsc::synth::meeting {

struct MarginSolution {
  double margin = 0;             // the optimal t
  std::vector<double> point;     // an optimal v
  std::vector<double> multipliers;  // one per row, >= 0, summing to 1: the optimal dual
};

/// The rows are row-major (`variables` coefficients each) and should be scaled to comparable
/// sizes; the feasible set must be bounded (box rows among the rows). `centre` is any point, the
/// simplex starts there. Nullopt when the simplex stalls or meets numerical trouble.
std::optional<MarginSolution> SolveMarginProgram(std::size_t variables, const std::vector<double>& rows,
                                                 const std::vector<double>& bounds, const std::vector<double>& centre);

}  // namespace qsc::synth::meeting
