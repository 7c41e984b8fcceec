#include "meeting_condition.hpp"

#define CGAL_QP_NO_ASSERTIONS
#include <CGAL/Gmpz.h>
#include <CGAL/QP_functions.h>
#include <CGAL/QP_models.h>

#include <algorithm>
#include <map>
#include <optional>

#include "guided_lp.hpp"

namespace qsc::synth::meeting {
namespace {

using Program = CGAL::Quadratic_program<CGAL::Gmpz>;
using Solution = CGAL::Quadratic_program_solution<CGAL::Gmpz>;

// Rows a·v <= b over the variables v = (x, w, s), s last, scaled to integers one row at a time.
class LinearSystem {
 public:
  explicit LinearSystem(std::size_t variables) : variables_(variables) {}

  void Add(std::vector<Rational> a, Rational b) {
    a.push_back(b);
    const Integer scale = CommonDenominator(a);
    IntegerVector row;
    for (const Rational& x : a) row.emplace_back(x * scale);
    rows_.push_back(std::move(row));
  }

  // max s subject to the rows; true when the optimum is positive. Decided by a floating-point
  // guide whose answer is checked exactly (GuidedAnswer), else by CGAL's exact solver.
  bool PositiveSlackFeasible(std::uint64_t* guided) const {
    if (const std::optional<bool> answer = GuidedAnswer()) {
      if (guided) ++*guided;
      return *answer;
    }
    Program lp(CGAL::SMALLER, false, 0, false, 0);
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      for (std::size_t j = 0; j < variables_; ++j)
        if (rows_[i][j] != 0) lp.set_a(static_cast<int>(j), static_cast<int>(i), CGAL::Gmpz(rows_[i][j].get_mpz_t()));
      lp.set_b(static_cast<int>(i), CGAL::Gmpz(rows_[i][variables_].get_mpz_t()));
    }
    lp.set_c(static_cast<int>(variables_ - 1), -1);
    const Solution solution = CGAL::solve_linear_program(lp, CGAL::Gmpz());
    if (solution.is_infeasible()) return false;
    return CGAL::sign(solution.objective_value_numerator()) * CGAL::sign(solution.objective_value_denominator()) < 0;
  }

 private:
  // Write a row as a·x + c·s <= b (x the variables before s). With c >= 0 wherever a != 0, some
  // point with s > 0 satisfies every row exactly when some x satisfies a·x <= b, strictly where
  // c > 0 (then a small s > 0 completes it), provided the rows without x allow a small s > 0.
  // That question goes to GuidedLp, with the box from the rows of one x each.
  std::optional<bool> GuidedAnswer() const {
    const std::size_t k = variables_ - 1;
    std::vector<std::optional<Rational>> lo(k), hi(k);
    IntervalRows rows(k);
    for (const IntegerVector& r : rows_) {
      std::size_t nonzero = 0, last = 0;
      for (std::size_t j = 0; j < k; ++j)
        if (r[j] != 0) ++nonzero, last = j;
      const int c = sgn(r[k]), b = sgn(r[k + 1]);
      if (nonzero == 0) {
        if ((c > 0 && b <= 0) || (c == 0 && b < 0)) return false;  // no s > 0
        if (c < 0 && b < 0) return std::nullopt;  // s bounded away from 0
        continue;
      }
      if (c < 0) return std::nullopt;
      Interval* a = rows.Add(Interval::Enclose(Rational(r[k + 1])), c > 0);
      for (std::size_t j = 0; j < k; ++j) a[j] = Interval::Enclose(Rational(r[j]));
      if (nonzero == 1) {
        const Rational bound = Rational(r[k + 1]) / Rational(r[last]);
        std::optional<Rational>& side = r[last] > 0 ? hi[last] : lo[last];
        if (!side || (r[last] > 0 ? bound < *side : bound > *side)) side = bound;
      }
    }
    std::vector<Interval> lower, upper;
    for (std::size_t j = 0; j < k; ++j) {
      if (!lo[j] || !hi[j]) return std::nullopt;
      if (*lo[j] > *hi[j]) return false;
      lower.push_back(Interval::Enclose(*lo[j]));
      upper.push_back(Interval::Enclose(*hi[j]));
    }
    return GuidedLp().Feasible(rows, lower, upper);
  }

  std::size_t variables_;
  std::vector<IntegerVector> rows_;  // a then b
};

}  // namespace

// The meeting test depends on cell, input and target only through the offset
// d = A·centre(cell) + B·u − centre(target): with ξ = x − centre(cell) in [−Δ/2, Δ/2),
// y − centre(target) = A·ξ + d + w must lie in [−Δ/2, Δ/2). One LP over (ξ, w, s).
bool LpMeetsAtOffset(const Spec& spec, const RationalVector& d, std::uint64_t* guided) {
  const std::size_t n = spec.n();
  const bool has_w = spec.disturbance.has_value();
  const std::size_t x0 = 0, w0 = n, s = has_w ? 2 * n : n, vars = s + 1;
  LinearSystem system(vars);
  auto unit = [&](std::size_t j, Rational value) {
    std::vector<Rational> a(vars, Rational(0));
    a[j] = value;
    return a;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Rational half = spec.step[i] / 2;
    system.Add(unit(x0 + i, -1), half);  // ξ_i >= −Δ_i/2
    auto strict = unit(x0 + i, 1);
    strict[s] = 1;
    system.Add(strict, half);  // ξ_i + s <= Δ_i/2
    if (has_w) {
      system.Add(unit(w0 + i, -1), -spec.disturbance->lower[i]);
      system.Add(unit(w0 + i, 1), spec.disturbance->upper[i]);
    }
    // η_i = (A ξ)_i + w_i + d_i with η_i >= −Δ_i/2 and η_i + s <= Δ_i/2.
    std::vector<Rational> eta(vars, Rational(0));
    for (std::size_t j = 0; j < n; ++j) eta[x0 + j] = spec.A[i][j];
    if (has_w) eta[w0 + i] = 1;
    std::vector<Rational> minus_eta = eta;
    for (Rational& a : minus_eta) a = -a;
    system.Add(minus_eta, half + d[i]);
    eta[s] = 1;
    system.Add(eta, half - d[i]);
  }
  system.Add(unit(s, 1), 1);  // bounded objective
  return system.PositiveSlackFeasible(guided);
}

Rational Centre(const Spec& spec, std::size_t axis, std::int64_t k) {
  return spec.offset[axis] + Rational(Integer(static_cast<long>(k))) * spec.step[axis];
}

RationalVector ImageCentre(const Spec& spec, std::span<const std::int64_t> cell, std::size_t input) {
  const std::size_t n = spec.n();
  RationalVector d(n, Rational(0));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) d[i] += spec.A[i][j] * Centre(spec, j, cell[j]);
    for (std::size_t j = 0; j < spec.m(); ++j) d[i] += spec.B[i][j] * spec.inputs[input][j];
  }
  return d;
}

namespace {

// The lifted system of a window's knowledge over the variables ξ_1 (x_1 − centre(c_1)), then
// w_1..w_{l−1} and, with `next_w`, w_l (only with a disturbance), then s. The dynamics
// ξ_{t+1} = A ξ_t + w_t + (A centre(c_t) + B u_t − centre(c_{t+1})) are substituted, so every
// later ξ_t is an affine expression of those variables and the LP has n (+ n per disturbance
// step) + 1 of them. Rows: every ξ_t in [−Δ/2, Δ/2) (strict upper face through s), every w_t in W.
struct Affine {
  std::vector<Rational> a;  // coefficients over the variables
  Rational c;               // constant
};

struct LiftedWindow {
  std::size_t n = 0, l = 0, w0 = 0, s = 0, vars = 0;
  bool has_w = false;
  std::vector<std::vector<Affine>> xi;  // xi[t][i]: ξ_{t+1},i

  LiftedWindow(const Spec& spec, const WindowLp& window, bool next_w)
      : n(spec.n()), l(window.cells.size() / spec.n()), has_w(spec.disturbance.has_value()) {
    w0 = n;
    s = w0 + (has_w ? (l - 1 + (next_w ? 1 : 0)) * n : 0);
    vars = s + 1;
    xi.assign(l, std::vector<Affine>(n, Affine{Zero(), Rational(0)}));
    for (std::size_t i = 0; i < n; ++i) xi[0][i].a[i] = 1;
    for (std::size_t t = 0; t + 1 < l; ++t) {
      const auto cell = window.cells.subspan(t * n, n), next = window.cells.subspan((t + 1) * n, n);
      const RationalVector image = ImageCentre(spec, cell, static_cast<std::size_t>(window.inputs[t]));
      for (std::size_t i = 0; i < n; ++i) {
        Affine& e = xi[t + 1][i];
        for (std::size_t j = 0; j < n; ++j) {
          if (spec.A[i][j] == 0) continue;
          for (std::size_t k = 0; k < vars; ++k) e.a[k] += spec.A[i][j] * xi[t][j].a[k];
          e.c += spec.A[i][j] * xi[t][j].c;
        }
        if (has_w) e.a[w(t, i)] += 1;
        e.c += image[i] - Centre(spec, i, next[i]);
      }
    }
  }
  std::size_t w(std::size_t step, std::size_t i) const { return w0 + step * n + i; }
  std::vector<Rational> Zero() const { return std::vector<Rational>(vars, Rational(0)); }
};

void AddDisturbance(const Spec& spec, const LiftedWindow& v, std::size_t step, LinearSystem& system) {
  for (std::size_t i = 0; i < v.n; ++i) {
    auto lower = v.Zero(), upper = v.Zero();
    lower[v.w(step, i)] = -1;
    upper[v.w(step, i)] = 1;
    system.Add(std::move(lower), -spec.disturbance->lower[i]);
    system.Add(std::move(upper), spec.disturbance->upper[i]);
  }
}

// sign·e + (strict ? s : 0) <= bound, as a row.
void AddBound(const LiftedWindow& v, const Affine& e, int sign, bool strict, const Rational& bound, LinearSystem& system) {
  std::vector<Rational> row = e.a;
  if (sign < 0)
    for (Rational& x : row) x = -x;
  if (strict) row[v.s] += 1;
  system.Add(std::move(row), bound - (sign < 0 ? -e.c : e.c));
}

void AddKnowledge(const Spec& spec, const LiftedWindow& v, LinearSystem& system) {
  for (std::size_t t = 0; t < v.l; ++t)
    for (std::size_t i = 0; i < v.n; ++i) {
      const Rational half = spec.step[i] / 2;
      AddBound(v, v.xi[t][i], -1, false, half, system);  // ξ_t,i >= −Δ_i/2
      AddBound(v, v.xi[t][i], 1, true, half, system);    // ξ_t,i + s <= Δ_i/2
    }
  for (std::size_t t = 0; t + 1 < v.l; ++t)
    if (v.has_w) AddDisturbance(spec, v, t, system);
  auto bounded = v.Zero(), positive = v.Zero();
  bounded[v.s] = 1;  // s <= 1: a bounded objective
  positive[v.s] = -1;  // s >= 0
  system.Add(std::move(bounded), 1);
  system.Add(std::move(positive), 0);
}

}  // namespace

bool LpWindowMeets(const Spec& spec, const WindowLp& window, std::size_t input, std::span<const std::int64_t> target,
                   std::uint64_t* guided) {
  const LiftedWindow v(spec, window, true);
  const std::size_t n = v.n;
  LinearSystem system(v.vars);
  AddKnowledge(spec, v, system);
  if (v.has_w) AddDisturbance(spec, v, v.l - 1, system);
  // η_i = (A ξ_l)_i + w_l,i + d_i, d = A·centre(c_l) + B·u − centre(target): −Δ_i/2 <= η_i, η_i + s <= Δ_i/2.
  const RationalVector image = ImageCentre(spec, window.cells.subspan((v.l - 1) * n, n), input);
  for (std::size_t i = 0; i < n; ++i) {
    Affine eta{v.Zero(), image[i] - Centre(spec, i, target[i])};
    for (std::size_t j = 0; j < n; ++j) {
      if (spec.A[i][j] == 0) continue;
      for (std::size_t k = 0; k < v.vars; ++k) eta.a[k] += spec.A[i][j] * v.xi[v.l - 1][j].a[k];
      eta.c += spec.A[i][j] * v.xi[v.l - 1][j].c;
    }
    if (v.has_w) eta.a[v.w(v.l - 1, i)] += 1;
    const Rational half = spec.step[i] / 2;
    AddBound(v, eta, -1, false, half, system);
    AddBound(v, eta, 1, true, half, system);
  }
  return system.PositiveSlackFeasible(guided);
}

bool LpWindowBeyond(const Spec& spec, const WindowLp& window, std::size_t axis, const Rational& bound, bool above,
                    std::uint64_t* guided) {
  const LiftedWindow v(spec, window, false);
  LinearSystem system(v.vars);
  AddKnowledge(spec, v, system);
  // x = centre + ξ: above, ξ > bound − centre as −ξ + s <= centre − bound; below, ξ + s <= bound − centre.
  const Rational relative = bound - Centre(spec, axis, window.cells[(v.l - 1) * v.n + axis]);
  AddBound(v, v.xi[v.l - 1][axis], above ? -1 : 1, true, above ? -relative : relative, system);
  return system.PositiveSlackFeasible(guided);
}

ProjectedCondition::ProjectedCondition(const Spec& spec, const RationalMatrix& grid_a, const Integer& denominator)
    : n_(spec.n()) {
  const std::size_t n = n_;
  std::vector<Row> rows;
  auto row = [&](bool strict) {
    Row r;
    r.a.assign(2 * n, Rational(0));
    r.strict = strict;
    return r;
  };
  for (std::size_t i = 0; i < n; ++i) {
    Row lower = row(false), upper = row(true);
    lower.a[i] = -1;  // −ξ_i <= 1/2
    lower.b = Rational(1, 2);
    upper.a[i] = 1;  // ξ_i < 1/2
    upper.b = Rational(1, 2);
    rows.push_back(std::move(lower));
    rows.push_back(std::move(upper));
    Rational w_lower = 0, w_upper = 0;
    if (spec.disturbance) {
      w_lower = spec.disturbance->lower[i] / spec.step[i];
      w_upper = spec.disturbance->upper[i] / spec.step[i];
    }
    Row low = row(false), high = row(true);  // −1/2 − w_upper <= (Ãξ)_i + g_i < 1/2 − w_lower
    for (std::size_t j = 0; j < n; ++j) {
      low.a[j] = -grid_a[i][j];
      high.a[j] = grid_a[i][j];
    }
    low.a[n + i] = -1;
    high.a[n + i] = 1;
    low.b = Rational(1, 2) + w_upper;
    high.b = Rational(1, 2) - w_lower;
    rows.push_back(std::move(low));
    rows.push_back(std::move(high));
  }
  for (std::size_t x = 0; x < n && available_; ++x) rows = Eliminate(rows, x);
  if (!available_) return;
  // Integer rows over g: C·g op B with C, B integers; tested as C·(ρ − D·δ) op D·B.
  for (const Row& r : rows) {
    IntegerRow out;
    std::vector<Rational> values(r.a.begin() + static_cast<std::ptrdiff_t>(n), r.a.end());
    values.push_back(r.b);
    const Integer scale = CommonDenominator(values);
    for (std::size_t i = 0; i < n; ++i) {
      out.c.push_back(Integer(values[i] * scale));
      largest_coefficient_ = std::max(largest_coefficient_, Integer(abs(out.c.back())));
    }
    out.b = Integer(r.b * scale) * denominator;
    largest_coefficient_ = std::max(largest_coefficient_, Integer(abs(out.b)));
    out.strict = r.strict;
    rows_.push_back(std::move(out));
  }
  if (largest_coefficient_ >= Integer(1) << 62) return;
  for (const IntegerRow& r : rows_) {
    Int128Row c;
    for (const Integer& x : r.c) c.c.push_back(static_cast<__int128>(x.get_si()));
    c.b = static_cast<__int128>(r.b.get_si());
    c.strict = r.strict;
    rows_128_.push_back(std::move(c));
  }
}

bool ProjectedCondition::FitsInt128(const Integer& numerator_bound) const {
  // n products below 2^62 · 2^56 and the bound: far inside 127 bits for n <= kMaxDimension.
  return available_ && largest_coefficient_ < Integer(1) << 62 && numerator_bound < Integer(1) << 56;
}

bool ProjectedCondition::Meets(const std::vector<__int128>& numerator) const {
  for (const Int128Row& r : rows_128_) {
    __int128 sum = 0;
    for (std::size_t i = 0; i < n_; ++i) sum += r.c[i] * numerator[i];
    if (r.strict ? sum >= r.b : sum > r.b) return false;
  }
  return true;
}

bool ProjectedCondition::Meets(const IntegerVector& numerator) const {
  Integer sum;
  for (const IntegerRow& r : rows_) {
    sum = 0;
    for (std::size_t i = 0; i < n_; ++i) sum += r.c[i] * numerator[i];
    if (r.strict ? sum >= r.b : sum > r.b) return false;
  }
  return true;
}

// Rows scaled so that the coefficients are coprime integers: duplicates then coincide and only
// the tightest bound of each direction is kept.
std::vector<ProjectedCondition::Row> ProjectedCondition::Eliminate(const std::vector<Row>& rows, std::size_t x) {
  std::vector<const Row*> lower, upper;
  std::map<IntegerVector, Row> kept;
  auto keep = [&](Row r) {
    std::vector<Rational> values = r.a;
    const Integer scale = CommonDenominator(values);
    IntegerVector key;
    Integer g = 0;
    for (const Rational& v : values) {
      key.push_back(Integer(v * scale));
      mpz_gcd(g.get_mpz_t(), g.get_mpz_t(), key.back().get_mpz_t());
    }
    if (g == 0) {  // 0 <= b: always true or never (then nothing meets: keep as 0 < 0)
      if (r.b > 0 || (r.b == 0 && !r.strict)) return;
      never_ = true;
      return;
    }
    for (Integer& k : key) k /= g;
    const Rational factor = Rational(scale) / Rational(g);
    for (Rational& v : r.a) v *= factor;
    r.b *= factor;
    auto [it, inserted] = kept.try_emplace(key, r);
    if (!inserted && (r.b < it->second.b || (r.b == it->second.b && r.strict))) it->second = std::move(r);
  };
  for (const Row& r : rows) {
    if (r.a[x] > 0) upper.push_back(&r);
    else if (r.a[x] < 0) lower.push_back(&r);
    else keep(r);
  }
  if (lower.size() * upper.size() + kept.size() > kMaxRows) {
    available_ = false;
    return {};
  }
  for (const Row* l : lower)
    for (const Row* u : upper) {
      // a_u·v <= b_u with a_u[x] > 0 and a_l·v <= b_l with a_l[x] < 0: eliminate v[x].
      const Rational su = -l->a[x], sl = u->a[x];
      Row r;
      r.a.resize(l->a.size());
      for (std::size_t i = 0; i < r.a.size(); ++i) r.a[i] = su * u->a[i] + sl * l->a[i];
      r.a[x] = 0;
      r.b = su * u->b + sl * l->b;
      r.strict = l->strict || u->strict;
      keep(std::move(r));
    }
  std::vector<Row> out;
  if (never_) {
    Row r;
    r.a.assign(rows.front().a.size(), Rational(0));
    r.b = 0;
    r.strict = true;
    out.push_back(r);  // 0 < 0
  }
  for (auto& [key, r] : kept) out.push_back(std::move(r));
  return out;
}



Translation::Translation(const Spec& spec)
    : spec_(spec),
      n_(spec.n()),
      grid_a_(GridA(spec)),
      grid_b_(GridB(spec)),
      denominator_(Denominator(grid_a_, grid_b_)),
      projection_(spec, grid_a_, denominator_) {
  for (std::size_t i = 0; i < n_; ++i)
    for (std::size_t j = 0; j < n_; ++j) scaled_a_.push_back(Integer(grid_a_[i][j] * denominator_));
  for (const RationalVector& b : grid_b_)
    for (const Rational& x : b) scaled_b_.push_back(Integer(x * denominator_));
  // The image of ξ ∈ [−1/2, 1/2)ⁿ plus w/Δ, as an interval hull per axis: every candidate has
  // |δ| <= |centre| + radius + 2, so every numerator |ρ − D·δ| stays below D·reach.
  Rational reach = 2;
  for (std::size_t i = 0; i < n_; ++i) {
    Rational centre = 0, radius = 0;
    for (std::size_t j = 0; j < n_; ++j) radius += abs(grid_a_[i][j]) / 2;
    if (spec.disturbance) {
      centre += (spec.disturbance->lower[i] + spec.disturbance->upper[i]) / 2 / spec.step[i];
      radius += (spec.disturbance->upper[i] - spec.disturbance->lower[i]) / 2 / spec.step[i];
    }
    reach = std::max(reach, Rational(abs(centre) + radius + 3));
    hull_centre_.push_back(centre);
    hull_radius_.push_back(radius);
  }
  int128_ = projection_.FitsInt128(Ceil(reach) * denominator_);
}

RationalMatrix Translation::GridA(const Spec& spec) {
  const std::size_t n = spec.n();
  RationalMatrix a(n, RationalVector(n));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) a[i][j] = spec.A[i][j] * spec.step[j] / spec.step[i];
  return a;
}

RationalMatrix Translation::GridB(const Spec& spec) {
  const std::size_t n = spec.n();
  RationalMatrix all;
  for (const RationalVector& u : spec.inputs) {
    RationalVector b(n);
    for (std::size_t i = 0; i < n; ++i) {
      Rational x = -spec.offset[i];
      for (std::size_t j = 0; j < n; ++j) x += spec.A[i][j] * spec.offset[j];
      for (std::size_t j = 0; j < u.size(); ++j) x += spec.B[i][j] * u[j];
      b[i] = x / spec.step[i];
    }
    all.push_back(std::move(b));
  }
  return all;
}

Integer Translation::Denominator(const RationalMatrix& grid_a, const RationalMatrix& grid_b) {
  std::vector<Rational> all;
  for (const RationalVector& row : grid_a) all.insert(all.end(), row.begin(), row.end());
  for (const RationalVector& b : grid_b) all.insert(all.end(), b.begin(), b.end());
  return CommonDenominator(all);
}

void Translation::Decide(const IntegerVector& rho, std::vector<std::int64_t>& met, DecisionCounts& counts) const {
  std::vector<std::int64_t> lo(n_), hi(n_);
  for (std::size_t i = 0; i < n_; ++i) {
    const Rational centre = Rational(rho[i], denominator_) + hull_centre_[i];
    // Half-open cells [δ − 1/2, δ + 1/2) meeting the closed hull [centre − radius, centre + radius].
    lo[i] = Floor(centre - hull_radius_[i] - Rational(1, 2)).get_si() + 1;
    hi[i] = Floor(centre + hull_radius_[i] + Rational(1, 2)).get_si();
  }
  std::vector<__int128> narrow(n_);
  IntegerVector wide(n_);
  RationalVector offset(n_);
  const __int128 d = int128_ ? static_cast<__int128>(denominator_.get_si()) : 0;
  for (std::vector<std::int64_t> delta = lo;;) {
    bool meets;
    if (int128_) {
      for (std::size_t i = 0; i < n_; ++i) narrow[i] = static_cast<__int128>(rho[i].get_si()) - d * delta[i];
      meets = projection_.Meets(narrow);
      ++counts.projected;
    } else if (projection_.available()) {
      for (std::size_t i = 0; i < n_; ++i) wide[i] = rho[i] - denominator_ * Integer(static_cast<long>(delta[i]));
      meets = projection_.Meets(wide);
      ++counts.projected;
    } else {
      for (std::size_t i = 0; i < n_; ++i)
        offset[i] = spec_.step[i] * (Rational(rho[i], denominator_) - Rational(Integer(static_cast<long>(delta[i]))));
      meets = LpMeetsAtOffset(spec_, offset, &counts.guided);
      ++counts.programs;
    }
    if (meets) met.insert(met.end(), delta.begin(), delta.end());
    std::size_t i = n_;
    while (i > 0 && delta[i - 1] == hi[i - 1]) delta[i - 1] = lo[i - 1], --i;
    if (i == 0) break;
    ++delta[i - 1];
  }
}

}  // namespace qsc::synth::meeting
