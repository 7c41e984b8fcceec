#include "guided_lp.hpp"

#include <algorithm>
#include <cmath>

namespace qsc::synth::meeting {
namespace {

constexpr double kTolerance = 1e-12;

// A dense simplex tableau of max z subject to T x = rhs, x >= 0, whose basis starts at the slacks.
class Tableau {
 public:
  Tableau(std::size_t rows, std::size_t columns)
      : rows_(rows), columns_(columns), t_(rows * columns, 0.0), rhs_(rows, 0.0), reduced_(columns, 0.0),
        basis_(rows) {}

  double& At(std::size_t i, std::size_t j) { return t_[i * columns_ + j]; }
  double& Rhs(std::size_t i) { return rhs_[i]; }
  double& Reduced(std::size_t j) { return reduced_[j]; }
  std::size_t& Basis(std::size_t i) { return basis_[i]; }
  double value() const { return value_; }

  // Bland's rule (smallest index enters, smallest basic index leaves among ties): no cycling.
  bool Solve(std::size_t max_pivots) {
    for (std::size_t pivots = 0; pivots < max_pivots; ++pivots) {
      std::size_t entering = columns_;
      for (std::size_t j = 0; j < columns_ && entering == columns_; ++j)
        if (reduced_[j] > kTolerance) entering = j;
      if (entering == columns_) return true;
      std::size_t leaving = rows_;
      double best = 0;
      for (std::size_t i = 0; i < rows_; ++i) {
        const double a = At(i, entering);
        if (a <= kTolerance) continue;
        const double ratio = std::max(rhs_[i], 0.0) / a;
        if (leaving == rows_ || ratio < best - kTolerance ||
            (ratio <= best + kTolerance && basis_[i] < basis_[leaving])) {
          leaving = i;
          best = ratio;
        }
      }
      if (leaving == rows_) return false;  // unbounded: the rows were not a bounded set
      Pivot(leaving, entering);
    }
    return false;
  }

 private:
  void Pivot(std::size_t p, std::size_t e) {
    const double scale = 1.0 / At(p, e);
    for (std::size_t j = 0; j < columns_; ++j) At(p, j) *= scale;
    rhs_[p] *= scale;
    At(p, e) = 1.0;
    for (std::size_t i = 0; i < rows_; ++i) {
      if (i == p) continue;
      const double f = At(i, e);
      if (f == 0) continue;
      for (std::size_t j = 0; j < columns_; ++j) At(i, j) -= f * At(p, j);
      rhs_[i] -= f * rhs_[p];
      At(i, e) = 0.0;
    }
    const double f = reduced_[e];
    for (std::size_t j = 0; j < columns_; ++j) reduced_[j] -= f * At(p, j);
    reduced_[e] = 0.0;
    value_ += f * rhs_[p];
    basis_[p] = e;
  }

  std::size_t rows_, columns_;
  std::vector<double> t_, rhs_, reduced_;
  std::vector<std::size_t> basis_;
  double value_ = 0;
};

struct MarginSolution {
  double margin = 0;                // the optimal t
  std::vector<double> point;        // an optimal x
  std::vector<double> multipliers;  // one per row, >= 0, summing to 1: the optimal dual
};

// max t subject to a_i·x + t <= b_i (rows row-major, `variables` coefficients each, scaled to
// comparable sizes, bounding x); the simplex starts at `centre`. Nullopt when it stalls.
// Columns: v⁺ (k), v⁻ (k), t' (1), then one slack per row, with v = centre + v⁺ − v⁻ and
// t = t' − M, M chosen so that the start (v = centre, t = −M) satisfies every row.
std::optional<MarginSolution> SolveMarginProgram(std::size_t variables, const std::vector<double>& rows,
                                                 const std::vector<double>& bounds, const std::vector<double>& centre) {
  const std::size_t k = variables, m = bounds.size(), t_column = 2 * k, columns = 2 * k + 1 + m;
  std::vector<double> slack(m);
  double lift = 0;
  for (std::size_t i = 0; i < m; ++i) {
    double at_centre = 0;
    for (std::size_t j = 0; j < k; ++j) at_centre += rows[i * k + j] * centre[j];
    slack[i] = bounds[i] - at_centre;
    lift = std::max(lift, -slack[i]);
  }
  if (!std::isfinite(lift)) return std::nullopt;
  Tableau tableau(m, columns);
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < k; ++j) {
      tableau.At(i, j) = rows[i * k + j];
      tableau.At(i, k + j) = -rows[i * k + j];
    }
    tableau.At(i, t_column) = 1.0;
    tableau.At(i, t_column + 1 + i) = 1.0;
    tableau.Rhs(i) = std::max(slack[i] + lift, 0.0);
    tableau.Basis(i) = t_column + 1 + i;
  }
  tableau.Reduced(t_column) = 1.0;
  if (!tableau.Solve(50 * (m + columns))) return std::nullopt;
  MarginSolution solution;
  solution.margin = tableau.value() - lift;
  std::vector<double> x(columns, 0.0);
  for (std::size_t i = 0; i < m; ++i) x[tableau.Basis(i)] = tableau.Rhs(i);
  solution.point.resize(k);
  for (std::size_t j = 0; j < k; ++j) solution.point[j] = centre[j] + x[j] - x[k + j];
  double total = 0;
  for (std::size_t i = 0; i < m; ++i) {
    solution.multipliers.push_back(std::max(-tableau.Reduced(t_column + 1 + i), 0.0));
    total += solution.multipliers.back();
  }
  if (!(total > 0) || !std::isfinite(solution.margin)) return std::nullopt;
  for (double& y : solution.multipliers) y /= total;
  return solution;
}

}  // namespace

std::optional<bool> GuidedFeasible(const std::vector<IntervalRow>& rows, const std::vector<Interval>& lower,
                                   const std::vector<Interval>& upper) {
  const std::size_t k = lower.size();
  std::vector<double> a, b, norms, centre(k);
  for (const IntervalRow& row : rows) {
    double norm = 0;
    for (const Interval& x : row.a) norm = std::max(norm, std::fabs(0.5 * x.lo + 0.5 * x.hi));
    const double bound = 0.5 * row.b.lo + 0.5 * row.b.hi;
    if (!std::isfinite(norm) || !std::isfinite(bound) || !(norm > 0)) return std::nullopt;
    for (const Interval& x : row.a) a.push_back((0.5 * x.lo + 0.5 * x.hi) / norm);
    b.push_back(bound / norm);
    norms.push_back(norm);
  }
  for (std::size_t j = 0; j < k; ++j) centre[j] = 0.5 * lower[j].lo + 0.5 * upper[j].hi;
  const std::optional<MarginSolution> guide = SolveMarginProgram(k, a, b, centre);
  if (!guide) return std::nullopt;
  if (guide->margin > 0) {
    bool every = true;
    for (std::size_t i = 0; i < rows.size() && every; ++i) {
      Interval value = -rows[i].b;
      for (std::size_t j = 0; j < k; ++j) value = value + rows[i].a[j] * Interval::Point(guide->point[j]);
      every = rows[i].strict ? value.CertainlyNegative() : value.hi <= 0;
    }
    if (every) return true;
  }
  if (guide->margin < 0) {
    const double largest = *std::max_element(guide->multipliers.begin(), guide->multipliers.end());
    std::vector<Interval> combined(k, Interval::Point(0));
    Interval bound = Interval::Point(0);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (!(guide->multipliers[i] > 1e-15 * largest)) continue;
      const Interval y = Interval::Point(guide->multipliers[i] / norms[i]);
      for (std::size_t j = 0; j < k; ++j) combined[j] = combined[j] + y * rows[i].a[j];
      bound = bound + y * rows[i].b;
    }
    Interval least = Interval::Point(0);
    for (std::size_t j = 0; j < k; ++j) least = least + Interval::Point((combined[j] * Interval{lower[j].lo, upper[j].hi}).lo);
    if (least.lo > bound.hi) return false;
  }
  return std::nullopt;
}

}  // namespace qsc::synth::meeting
