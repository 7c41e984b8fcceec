#pragma once
// The certificate's LPs answered in floating point and the answer checked exactly. A small simplex
// finds the largest margin t by which a point x satisfies every row, max t subject to a_i·x + t <=
// b_i. Its answer is never trusted: a positive margin gives a point, checked against every row in
// interval arithmetic that encloses the exact rows; a negative one gives multipliers y >= 0, and
// y·b < min over the box of (y·A)·x, checked the same way, proves that no point of the box
// satisfies the closed rows (a Farkas certificate). Only what those checks confirm decides.

#include <cstddef>
#include <optional>
#include <vector>

#include "qsc/synth/model/interval.hpp"

namespace qsc::synth::meeting {

/// a·x <= b, or a·x < b when `strict`; a and b enclose the exact row.
struct IntervalRow {
  std::vector<Interval> a;
  Interval b;
  bool strict = false;
};

/// Whether some x satisfies every row, decided where the checks confirm it (else nullopt). `lower`
/// and `upper` enclose a box that every x satisfying the closed rows lies in (the box's own rows
/// must be among `rows`, so that the feasible set is bounded).
std::optional<bool> GuidedFeasible(const std::vector<IntervalRow>& rows, const std::vector<Interval>& lower,
                                   const std::vector<Interval>& upper);

}  // namespace qsc::synth::meeting
