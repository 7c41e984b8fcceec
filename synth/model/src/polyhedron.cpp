#include "qsc/synth/model/polyhedron.hpp"

#include <stdexcept>
#include <utility>

namespace qsc::synth {
namespace {

// Rows scaled so that the first non-zero coefficient is ±1: a direction then has one
// representation, and of two rows with one direction only the tighter is kept.
class RowSet {
 public:
  explicit RowSet(std::vector<LinearRow>& rows, bool& infeasible) : rows_(rows), infeasible_(infeasible) {}

  void Add(LinearRow row) {
    std::size_t lead = 0;
    while (lead < row.a.size() && row.a[lead] == 0) ++lead;
    if (lead == row.a.size()) {  // 0 ≤ b or 0 < b
      if (row.b < 0 || (row.b == 0 && row.strict)) infeasible_ = true;
      return;
    }
    const Rational scale = abs(row.a[lead]);
    if (scale != 1) {
      for (Rational& x : row.a) x /= scale;
      row.b /= scale;
    }
    for (LinearRow& kept : rows_)
      if (kept.a == row.a) {
        if (row.b < kept.b || (row.b == kept.b && row.strict)) kept = std::move(row);
        return;
      }
    rows_.push_back(std::move(row));
  }

 private:
  std::vector<LinearRow>& rows_;
  bool& infeasible_;
};

// Fourier–Motzkin on variable j: every pair of a lower and an upper bound on it gives a row
// without it, strict when either is.
void Eliminate(std::vector<LinearRow>& rows, std::size_t j, bool& infeasible) {
  std::vector<LinearRow> lower, upper, kept;
  for (LinearRow& r : rows) (r.a[j] > 0 ? upper : r.a[j] < 0 ? lower : kept).push_back(std::move(r));
  rows.clear();
  RowSet out(rows, infeasible);
  for (LinearRow& r : kept) out.Add(std::move(r));
  for (const LinearRow& l : lower)
    for (const LinearRow& u : upper) {
      const Rational su = -l.a[j], sl = u.a[j];
      LinearRow r;
      r.a.resize(l.a.size());
      for (std::size_t i = 0; i < r.a.size(); ++i) r.a[i] = su * u.a[i] + sl * l.a[i];
      r.a[j] = 0;
      r.b = su * u.b + sl * l.b;
      r.strict = l.strict || u.strict;
      out.Add(std::move(r));
    }
}

// Whether rows (over their full dimension) have a solution: every variable eliminated.
bool Feasible(std::vector<LinearRow> rows, bool infeasible) {
  const std::size_t d = rows.empty() ? 0 : rows.front().a.size();
  for (std::size_t j = 0; j < d && !infeasible; ++j) Eliminate(rows, j, infeasible);
  return !infeasible;
}

}  // namespace

Polyhedron Polyhedron::Cell(const Spec& spec, const std::vector<std::int64_t>& cell) {
  const std::size_t n = spec.n();
  Polyhedron p(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Rational centre = spec.offset[i] + Rational(Integer(static_cast<long>(cell[i]))) * spec.step[i];
    RationalVector a(n, Rational(0));
    a[i] = -1;
    p.Add(a, -(centre - spec.step[i] / 2), false);  // x_i ≥ o + (k − ½)Δ
    a[i] = 1;
    p.Add(a, centre + spec.step[i] / 2, true);  // x_i < o + (k + ½)Δ
  }
  return p;
}

void Polyhedron::Add(RationalVector a, Rational b, bool strict) {
  RowSet(rows_, infeasible_).Add(LinearRow{std::move(a), std::move(b), strict});
}

void Polyhedron::Intersect(const Polyhedron& other) {
  infeasible_ = infeasible_ || other.infeasible_;
  RowSet set(rows_, infeasible_);
  for (const LinearRow& r : other.rows_) set.Add(r);
}

bool Polyhedron::Empty() const { return !Feasible(rows_, infeasible_); }

CoordinateRange Polyhedron::Range(std::size_t axis) const {
  std::vector<LinearRow> rows = rows_;
  bool infeasible = infeasible_;
  for (std::size_t j = 0; j < dimension_ && !infeasible; ++j)
    if (j != axis) Eliminate(rows, j, infeasible);
  if (infeasible) throw std::logic_error("Polyhedron::Range of an empty polyhedron");
  CoordinateRange range;
  for (const LinearRow& r : rows) {  // r.a[axis] = ±1 after scaling
    const Rational bound = r.b / r.a[axis];
    std::optional<Rational>& end = r.a[axis] > 0 ? range.upper : range.lower;
    bool& attained = r.a[axis] > 0 ? range.upper_attained : range.lower_attained;
    const bool tighter = !end || (r.a[axis] > 0 ? bound < *end : bound > *end);
    if (tighter) {
      end = bound;
      attained = !r.strict;
    } else if (bound == *end && r.strict) {
      attained = false;
    }
  }
  return range;
}

Polyhedron Polyhedron::Image(const RationalMatrix& a, const RationalVector& b, const std::optional<Box>& w) const {
  // Over (x, y), y = A x + b + w: x eliminated, by substitution through an equality where one
  // holds (no disturbance on that coordinate), else by Fourier–Motzkin.
  const std::size_t n = dimension_;
  std::vector<LinearRow> rows, equalities;  // equalities: a·v = b
  bool infeasible = infeasible_;
  RowSet set(rows, infeasible);
  for (const LinearRow& r : rows_) {
    LinearRow lifted{RationalVector(2 * n, Rational(0)), r.b, r.strict};
    for (std::size_t j = 0; j < n; ++j) lifted.a[j] = r.a[j];
    set.Add(std::move(lifted));
  }
  for (std::size_t i = 0; i < n; ++i) {
    LinearRow row{RationalVector(2 * n, Rational(0)), b[i], false};  // y_i − (A x)_i
    for (std::size_t j = 0; j < n; ++j) row.a[j] = -a[i][j];
    row.a[n + i] = 1;
    if (!w || w->lower[i] == w->upper[i]) {
      if (w) row.b += w->lower[i];
      equalities.push_back(std::move(row));
      continue;
    }
    LinearRow below = row;
    row.b += w->upper[i];
    set.Add(std::move(row));
    for (Rational& x : below.a) x = -x;
    below.b = -(below.b + w->lower[i]);
    set.Add(std::move(below));
  }
  for (std::size_t j = 0; j < n && !infeasible; ++j) {
    std::size_t pivot = 0;
    while (pivot < equalities.size() && equalities[pivot].a[j] == 0) ++pivot;
    if (pivot == equalities.size()) {
      Eliminate(rows, j, infeasible);
      continue;
    }
    // v_j = (b_e − Σ_{k≠j} a_e,k v_k) / a_e,j, substituted everywhere.
    const LinearRow e = std::move(equalities[pivot]);
    equalities.erase(equalities.begin() + static_cast<std::ptrdiff_t>(pivot));
    auto substitute = [&](LinearRow& r) {
      if (r.a[j] == 0) return;
      const Rational f = r.a[j] / e.a[j];
      for (std::size_t k = 0; k < r.a.size(); ++k) r.a[k] -= f * e.a[k];
      r.b -= f * e.b;
      r.a[j] = 0;
    };
    std::vector<LinearRow> previous = std::move(rows);
    rows.clear();
    for (LinearRow& r : previous) {
      substitute(r);
      set.Add(std::move(r));
    }
    for (LinearRow& q : equalities) substitute(q);
  }
  for (LinearRow& q : equalities) {  // equalities left over y (A singular): two rows each
    LinearRow opposite = q;
    for (Rational& x : opposite.a) x = -x;
    opposite.b = -opposite.b;
    set.Add(std::move(q));
    set.Add(std::move(opposite));
  }
  Polyhedron image(n);
  image.infeasible_ = infeasible;
  RowSet out(image.rows_, image.infeasible_);
  for (const LinearRow& r : rows) out.Add(LinearRow{RationalVector(r.a.begin() + static_cast<std::ptrdiff_t>(n), r.a.end()), r.b, r.strict});
  image.RemoveRedundant();
  return image;
}

Polyhedron Polyhedron::Translated(const RationalVector& shift) const {
  Polyhedron moved = *this;
  for (LinearRow& r : moved.rows_)
    for (std::size_t i = 0; i < dimension_; ++i) r.b += r.a[i] * shift[i];
  return moved;
}

void Polyhedron::RemoveRedundant() {
  if (infeasible_) {
    rows_.clear();
    return;
  }
  if (rows_.size() <= 2 * dimension_) return;  // a box's rows at most: not worth the tests
  for (std::size_t r = 0; r < rows_.size();) {
    // Redundant when the others and the row's negation have no common point.
    std::vector<LinearRow> test;
    bool infeasible = false;
    RowSet set(test, infeasible);
    for (std::size_t k = 0; k < rows_.size(); ++k)
      if (k != r) set.Add(rows_[k]);
    LinearRow negation = rows_[r];
    for (Rational& x : negation.a) x = -x;
    negation.b = -negation.b;
    negation.strict = !negation.strict;
    set.Add(std::move(negation));
    if (!Feasible(std::move(test), infeasible)) {
      rows_.erase(rows_.begin() + static_cast<std::ptrdiff_t>(r));
    } else {
      ++r;
    }
  }
}

}  // namespace qsc::synth
