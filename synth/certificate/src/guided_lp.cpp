#include "guided_lp.hpp"

#include <algorithm>
#include <cmath>

namespace qsc::synth::meeting {
namespace {

constexpr double kTolerance = 1e-12;

}  // namespace

// max t subject to a_i·x + t <= b_i over the normalised rows, as a dense tableau of
// max z subject to T y = rhs, y >= 0. Columns: x⁺ (k), x⁻ (k), t' (1), then one slack per row,
// with x = centre + x⁺ − x⁻ and t = t' − M, M chosen so that the start (x = centre, t = −M, the
// slacks basic) satisfies every row. Bland's rule (smallest index enters, smallest basic index
// leaves among ties): no cycling. False when it stalls.
bool GuidedLp::SolveMargin(std::size_t k, std::size_t m) {
  const std::size_t t_column = 2 * k;
  columns_ = 2 * k + 1 + m;
  tableau_.assign(m * columns_, 0.0);
  rhs_.assign(m, 0.0);
  reduced_.assign(columns_, 0.0);
  basis_.resize(m);
  double lift = 0;
  for (std::size_t i = 0; i < m; ++i) {
    double at_centre = 0;
    for (std::size_t j = 0; j < k; ++j) at_centre += a_[i * k + j] * centre_[j];
    rhs_[i] = b_[i] - at_centre;
    lift = std::max(lift, -rhs_[i]);
  }
  if (!std::isfinite(lift)) return false;
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < k; ++j) {
      At(i, j) = a_[i * k + j];
      At(i, k + j) = -a_[i * k + j];
    }
    At(i, t_column) = 1.0;
    At(i, t_column + 1 + i) = 1.0;
    rhs_[i] = std::max(rhs_[i] + lift, 0.0);
    basis_[i] = t_column + 1 + i;
  }
  reduced_[t_column] = 1.0;
  value_ = 0;
  const std::size_t max_pivots = 50 * (m + columns_);
  bool optimal = false;
  for (std::size_t pivots = 0; pivots < max_pivots && !optimal; ++pivots) {
    std::size_t entering = columns_;
    for (std::size_t j = 0; j < columns_ && entering == columns_; ++j)
      if (reduced_[j] > kTolerance) entering = j;
    if (entering == columns_) {
      optimal = true;
      break;
    }
    std::size_t leaving = m;
    double best = 0;
    for (std::size_t i = 0; i < m; ++i) {
      const double a = At(i, entering);
      if (a <= kTolerance) continue;
      const double ratio = std::max(rhs_[i], 0.0) / a;
      if (leaving == m || ratio < best - kTolerance || (ratio <= best + kTolerance && basis_[i] < basis_[leaving])) {
        leaving = i;
        best = ratio;
      }
    }
    if (leaving == m) return false;  // unbounded: the rows were not a bounded set
    Pivot(leaving, entering);
  }
  if (!optimal) return false;
  margin_ = value_ - lift;
  x_.assign(columns_, 0.0);
  for (std::size_t i = 0; i < m; ++i) x_[basis_[i]] = rhs_[i];
  point_.resize(k);
  for (std::size_t j = 0; j < k; ++j) point_[j] = centre_[j] + x_[j] - x_[k + j];
  // The optimal dual: y_i = −(reduced cost of slack i) >= 0.
  multipliers_.resize(m);
  double total = 0;
  for (std::size_t i = 0; i < m; ++i) total += multipliers_[i] = std::max(-reduced_[t_column + 1 + i], 0.0);
  if (!(total > 0) || !std::isfinite(margin_)) return false;
  for (double& y : multipliers_) y /= total;
  return true;
}

void GuidedLp::Pivot(std::size_t p, std::size_t e) {
  const std::size_t m = rhs_.size();
  const double scale = 1.0 / At(p, e);
  for (std::size_t j = 0; j < columns_; ++j) At(p, j) *= scale;
  rhs_[p] *= scale;
  At(p, e) = 1.0;
  for (std::size_t i = 0; i < m; ++i) {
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

std::optional<bool> GuidedLp::Feasible(const IntervalRows& rows, const std::vector<Interval>& lower,
                                       const std::vector<Interval>& upper) {
  const std::size_t k = rows.vars(), m = rows.size();
  a_.resize(m * k);
  b_.resize(m);
  norms_.resize(m);
  centre_.resize(k);
  for (std::size_t i = 0; i < m; ++i) {
    const Interval* a = rows.a(i);
    double norm = 0;
    for (std::size_t j = 0; j < k; ++j) norm = std::max(norm, std::fabs(0.5 * a[j].lo + 0.5 * a[j].hi));
    const double bound = 0.5 * rows.b(i).lo + 0.5 * rows.b(i).hi;
    if (!std::isfinite(norm) || !std::isfinite(bound) || !(norm > 0)) return std::nullopt;
    for (std::size_t j = 0; j < k; ++j) a_[i * k + j] = (0.5 * a[j].lo + 0.5 * a[j].hi) / norm;
    b_[i] = bound / norm;
    norms_[i] = norm;
  }
  for (std::size_t j = 0; j < k; ++j) centre_[j] = 0.5 * lower[j].lo + 0.5 * upper[j].hi;
  if (!SolveMargin(k, m)) return std::nullopt;
  if (margin_ > 0) {
    bool every = true;
    for (std::size_t i = 0; i < m && every; ++i) {
      const Interval* a = rows.a(i);
      Interval value = -rows.b(i);
      for (std::size_t j = 0; j < k; ++j) value = value + a[j] * Interval::Point(point_[j]);
      every = rows.strict(i) ? value.CertainlyNegative() : value.hi <= 0;
    }
    if (every) return true;
  }
  if (margin_ < 0) {
    const double largest = *std::max_element(multipliers_.begin(), multipliers_.end());
    std::vector<Interval>& combined = combined_;
    combined.assign(k, Interval::Point(0));
    Interval bound = Interval::Point(0);
    for (std::size_t i = 0; i < m; ++i) {
      if (!(multipliers_[i] > 1e-15 * largest)) continue;
      const Interval y = Interval::Point(multipliers_[i] / norms_[i]);
      const Interval* a = rows.a(i);
      for (std::size_t j = 0; j < k; ++j) combined[j] = combined[j] + y * a[j];
      bound = bound + y * rows.b(i);
    }
    Interval least = Interval::Point(0);
    for (std::size_t j = 0; j < k; ++j) least = least + Interval::Point((combined[j] * Interval{lower[j].lo, upper[j].hi}).lo);
    if (least.lo > bound.hi) return false;
  }
  return std::nullopt;
}

}  // namespace qsc::synth::meeting
