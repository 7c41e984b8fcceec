#pragma once
// The certificate's LPs answered in floating point and the answer checked exactly. A small simplex
// finds the largest margin t by which a point x satisfies every row, max t subject to a_i·x + t <=
// b_i. Its answer is never trusted: a positive margin gives a point, checked against every row in
// interval arithmetic that encloses the exact rows; a negative one gives multipliers y >= 0, and
// y·b < min over the box of (y·A)·x, checked the same way, proves that no point of the box
// satisfies the closed rows (a Farkas certificate). Only what those checks confirm decides.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "qsc/synth/model/interval.hpp"

namespace qsc::synth::meeting {

/// Rows a·x <= b, or a·x < b where strict, over `vars` variables; a and b enclose the exact rows.
class IntervalRows {
 public:
  explicit IntervalRows(std::size_t vars = 0) : vars_(vars) {}

  std::size_t vars() const { return vars_; }
  std::size_t size() const { return b_.size(); }
  /// A new row of zero coefficients; returns them to be filled in.
  Interval* Add(const Interval& bound, bool strict) {
    a_.resize(a_.size() + vars_, Interval::Point(0));
    b_.push_back(bound);
    strict_.push_back(strict ? 1 : 0);
    return a_.data() + a_.size() - vars_;
  }
  /// Keeps the first `rows` rows.
  void Truncate(std::size_t rows) {
    a_.resize(rows * vars_);
    b_.resize(rows);
    strict_.resize(rows);
  }
  const Interval* a(std::size_t row) const { return a_.data() + row * vars_; }
  const Interval& b(std::size_t row) const { return b_[row]; }
  bool strict(std::size_t row) const { return strict_[row] != 0; }

 private:
  std::size_t vars_;
  std::vector<Interval> a_, b_;
  std::vector<std::uint8_t> strict_;
};

/// Decides whether some x satisfies every row, where the checks confirm it (else nullopt).
/// `lower` and `upper` enclose a box that every x satisfying the closed rows lies in (the box's
/// own rows must be among the rows, so that the feasible set is bounded). Keeps its buffers
/// from one question to the next.
class GuidedLp {
 public:
  std::optional<bool> Feasible(const IntervalRows& rows, const std::vector<Interval>& lower,
                               const std::vector<Interval>& upper);

 private:
  bool SolveMargin(std::size_t vars, std::size_t rows);
  void Pivot(std::size_t p, std::size_t e);
  double& At(std::size_t i, std::size_t j) { return tableau_[i * columns_ + j]; }

  std::vector<double> a_, b_, norms_, centre_;  // the rows at their midpoints, normalised
  std::size_t columns_ = 0;
  std::vector<double> tableau_, rhs_, reduced_;
  std::vector<std::size_t> basis_;
  double value_ = 0, margin_ = 0;
  std::vector<double> x_, point_, multipliers_;
  std::vector<Interval> combined_;
};

}  // namespace qsc::synth::meeting
