#include "qsc/synth/certify.hpp"

#define CGAL_QP_NO_ASSERTIONS
#include <CGAL/Gmpz.h>
#include <CGAL/QP_functions.h>
#include <CGAL/QP_models.h>

#include <boost/graph/compressed_sparse_row_graph.hpp>
#include <boost/graph/strong_components.hpp>
#include <boost/property_map/property_map.hpp>

#include <array>
#include <chrono>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <sstream>
#include <unordered_map>

namespace qsc::synth {
namespace {

using Program = CGAL::Quadratic_program<CGAL::Gmpz>;
using Solution = CGAL::Quadratic_program_solution<CGAL::Gmpz>;

std::string CellText(std::span<const std::int64_t> cell) {
  std::ostringstream out;
  out << "[";
  for (std::size_t i = 0; i < cell.size(); ++i) out << (i ? ", " : "") << cell[i];
  out << "]";
  return out.str();
}

Rational Centre(const Spec& spec, std::size_t axis, std::int64_t k) {
  return spec.offset[axis] + Rational(Integer(static_cast<long>(k))) * spec.step[axis];
}

// Rows a·v <= b over the variables v = (x, w, s), scaled to integers one row at a time.
class LinearSystem {
 public:
  explicit LinearSystem(std::size_t variables) : variables_(variables) {}

  void Add(std::vector<Rational> a, Rational b) {
    a.push_back(b);
    const Integer scale = CommonDenominator(a);
    std::vector<CGAL::Gmpz> row;
    for (const Rational& x : a) row.emplace_back(Integer(x * scale).get_mpz_t());
    rows_.push_back(std::move(row));
  }

  // max s subject to the rows; true when the optimum is positive.
  bool PositiveSlackFeasible() const {
    Program lp(CGAL::SMALLER, false, 0, false, 0);
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      for (std::size_t j = 0; j < variables_; ++j)
        if (rows_[i][j] != 0) lp.set_a(static_cast<int>(j), static_cast<int>(i), rows_[i][j]);
      lp.set_b(static_cast<int>(i), rows_[i][variables_]);
    }
    lp.set_c(static_cast<int>(variables_ - 1), -1);
    const Solution solution = CGAL::solve_linear_program(lp, CGAL::Gmpz());
    if (solution.is_infeasible()) return false;
    return CGAL::sign(solution.objective_value_numerator()) * CGAL::sign(solution.objective_value_denominator()) < 0;
  }

 private:
  std::size_t variables_;
  std::vector<std::vector<CGAL::Gmpz>> rows_;
};

}  // namespace

namespace {

// The meeting test depends on cell, input and target only through the offset
// d = A·centre(cell) + B·u − centre(target): with ξ = x − centre(cell) in [−Δ/2, Δ/2),
// y − centre(target) = A·ξ + d + w must lie in [−Δ/2, Δ/2). One LP over (ξ, w, s).
bool LpMeetsAtOffset(const Spec& spec, const RationalVector& d) {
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
  return system.PositiveSlackFeasible();
}

RationalVector Offset(const Spec& spec, const std::vector<std::int64_t>& cell, std::size_t input,
                      const std::vector<std::int64_t>& target) {
  const std::size_t n = spec.n();
  RationalVector d(n, Rational(0));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) d[i] += spec.A[i][j] * Centre(spec, j, cell[j]);
    for (std::size_t j = 0; j < spec.m(); ++j) d[i] += spec.B[i][j] * spec.inputs[input][j];
    d[i] -= Centre(spec, i, target[i]);
  }
  return d;
}

}  // namespace

bool LpMeets(const Spec& spec, const std::vector<std::int64_t>& cell, std::size_t input,
             const std::vector<std::int64_t>& target) {
  return LpMeetsAtOffset(spec, Offset(spec, cell, input, target));
}

namespace {

bool SameText(const std::vector<std::string>& text, const RationalVector& values) {
  if (text.size() != values.size()) return false;
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::optional<Rational> parsed = ParseRational(text[i]);
    if (!parsed || *parsed != values[i]) return false;
  }
  return true;
}

}  // namespace

namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

using Residue = std::array<std::int64_t, kMaxDimension>;
struct ResidueHash {
  std::size_t operator()(const Residue& r) const {
    std::uint64_t h = 0x9E3779B97F4A7C15ull;
    for (std::int64_t x : r) h = (h ^ static_cast<std::uint64_t>(x)) * 0x100000001B3ull;
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

// The meeting condition projected onto the offset g (grid units, target centre relative to the
// image centre): ∃ ξ ∈ [−1/2, 1/2)ⁿ, w ∈ W/Δ with Ã·ξ + w + g ∈ [−1/2, 1/2)ⁿ. Eliminating w is
// direct (it widens the target rows); ξ goes by Fourier–Motzkin, which is exact over the rationals
// with strict and non-strict rows (a combination is strict when either row is). What remains is a
// list of rows c·g ≤ b (or <), decided per candidate in 128-bit integers.
class ProjectedCondition {
 public:
  static constexpr std::size_t kMaxRows = 4096;

  ProjectedCondition(const Spec& spec, const RationalMatrix& grid_a, const Integer& denominator) : n_(spec.n()) {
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
    Integer largest = 0;
    for (const Row& r : rows) {
      IntegerRow out;
      std::vector<Rational> values(r.a.begin() + static_cast<std::ptrdiff_t>(n), r.a.end());
      values.push_back(r.b);
      const Integer scale = CommonDenominator(values);
      for (std::size_t i = 0; i < n; ++i) {
        const Integer c = Integer(values[i] * scale);
        largest = std::max(largest, Integer(abs(c)));
        out.c.push_back(c);
      }
      out.b = Integer(r.b * scale) * denominator;
      largest = std::max(largest, Integer(abs(out.b)));
      out.strict = r.strict;
      integer_rows_.push_back(std::move(out));
    }
    largest_coefficient_ = largest;
  }

  bool available() const { return available_; }
  std::size_t rows() const { return integer_rows_.size(); }
  const Integer& largest_coefficient() const { return largest_coefficient_; }

  // Whether the target at g = (numerator)/D meets the image; numerator = ρ − D·δ, |numerator|
  // and every coefficient bounded so that the sums fit (checked by the caller).
  bool Meets(const std::vector<__int128>& numerator) const {
    for (const CompiledRow& r : compiled_) {
      __int128 sum = 0;
      for (std::size_t i = 0; i < n_; ++i) sum += r.c[i] * numerator[i];
      if (r.strict ? sum >= r.b : sum > r.b) return false;
    }
    return true;
  }
  void Compile() {
    for (const IntegerRow& r : integer_rows_) {
      CompiledRow c;
      for (const Integer& x : r.c) c.c.push_back(static_cast<__int128>(x.get_si()));
      c.b = static_cast<__int128>(r.b.get_si());
      c.strict = r.strict;
      compiled_.push_back(std::move(c));
    }
  }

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
  struct CompiledRow {
    std::vector<__int128> c;
    __int128 b = 0;
    bool strict = false;
  };

  // Rows scaled so that the coefficients are coprime integers: duplicates then coincide and only
  // the tightest bound of each direction is kept.
  std::vector<Row> Eliminate(const std::vector<Row>& rows, std::size_t x) {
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

  std::size_t n_;
  bool available_ = true, never_ = false;
  std::vector<IntegerRow> integer_rows_;
  std::vector<CompiledRow> compiled_;
  Integer largest_coefficient_ = 0;
};

// The cells met by an image depend on the source cell and input only through the offset
// d = A·centre(cell) + B·u − centre(target). In grid units d/Δ = Ã·k + b_u − j; with D the common
// denominator, z = D(Ã·k + b_u) is an integer vector, and writing z = D·q + ρ (0 <= ρ < D) gives
// d/Δ = ρ/D − (j − q). So the met targets are q + δ for a list of δ that depends on ρ alone,
// decided once per ρ by one exact LP per candidate δ of the image's interval hull.
class Translation {
 public:
  explicit Translation(const Spec& spec) : spec_(spec), n_(spec.n()) {
    std::vector<Rational> all;
    grid_a_.assign(n_, RationalVector(n_));
    for (std::size_t i = 0; i < n_; ++i)
      for (std::size_t j = 0; j < n_; ++j) all.push_back(grid_a_[i][j] = spec.A[i][j] * spec.step[j] / spec.step[i]);
    for (const RationalVector& u : spec.inputs) {
      RationalVector b(n_);
      for (std::size_t i = 0; i < n_; ++i) {
        Rational x = -spec.offset[i];
        for (std::size_t j = 0; j < n_; ++j) x += spec.A[i][j] * spec.offset[j];
        for (std::size_t j = 0; j < u.size(); ++j) x += spec.B[i][j] * u[j];
        all.push_back(b[i] = x / spec.step[i]);
      }
      grid_b_.push_back(std::move(b));
    }
    denominator_ = CommonDenominator(all);
    projection_.emplace(spec, grid_a_, denominator_);
    // 128-bit sums: every |ρ − D·δ| below D·(reach + 2), coefficients below 2^62.
    Rational reach = 2;
    for (std::size_t i = 0; i < n_; ++i) {
      Rational row = 0;
      for (std::size_t j = 0; j < n_; ++j) row += abs(grid_a_[i][j]);
      if (spec.disturbance)
        row += (abs(spec.disturbance->lower[i]) + abs(spec.disturbance->upper[i])) / spec.step[i];
      reach = std::max(reach, Rational(row + 2));
    }
    if (projection_->available() && projection_->largest_coefficient() < (Integer(1) << 62) &&
        Ceil(reach) * denominator_ < (Integer(1) << 56)) {
      projection_->Compile();
    } else {
      projection_.reset();
    }
  }

  std::size_t projection_rows() const { return projection_ ? projection_->rows() : 0; }
  const ProjectedCondition* projection() const { return projection_ ? &*projection_ : nullptr; }

  const Integer& denominator() const { return denominator_; }
  Integer ScaledA(std::size_t i, std::size_t j) const { return Integer(grid_a_[i][j] * denominator_); }
  Integer ScaledB(std::size_t u, std::size_t i) const { return Integer(grid_b_[u][i] * denominator_); }

  // The met offsets δ for residue ρ (flattened, n per cell); counts the candidates decided by the
  // projected rows and by LPs.
  void Decide(const Residue& rho, std::vector<std::int64_t>& met, std::size_t& projected, std::size_t& programs) const {
    std::vector<std::int64_t> lo(n_), hi(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      Rational centre = Rational(Integer(static_cast<long>(rho[i])), denominator_), radius = 0;
      for (std::size_t j = 0; j < n_; ++j) radius += abs(grid_a_[i][j]) / 2;
      if (spec_.disturbance) {
        centre += (spec_.disturbance->lower[i] + spec_.disturbance->upper[i]) / 2 / spec_.step[i];
        radius += (spec_.disturbance->upper[i] - spec_.disturbance->lower[i]) / 2 / spec_.step[i];
      }
      // Half-open cells [δ − 1/2, δ + 1/2) meeting the closed hull [centre − radius, centre + radius].
      lo[i] = Floor(centre - radius - Rational(1, 2)).get_si() + 1;
      hi[i] = Floor(centre + radius + Rational(1, 2)).get_si();
    }
    std::vector<std::int64_t> delta = lo;
    RationalVector d(n_);
    std::vector<__int128> numerator(n_);
    const std::int64_t den = denominator_.get_si();
    for (;;) {
      bool meets;
      if (projection_) {
        for (std::size_t i = 0; i < n_; ++i) numerator[i] = static_cast<__int128>(rho[i]) - static_cast<__int128>(den) * delta[i];
        meets = projection_->Meets(numerator);
        ++projected;
      } else {
        for (std::size_t i = 0; i < n_; ++i)
          d[i] = spec_.step[i] * (Rational(Integer(static_cast<long>(rho[i])), denominator_) - Rational(Integer(static_cast<long>(delta[i]))));
        meets = LpMeetsAtOffset(spec_, d);
        ++programs;
      }
      if (meets) met.insert(met.end(), delta.begin(), delta.end());
      std::size_t i = n_;
      while (i > 0 && delta[i - 1] == hi[i - 1]) delta[i - 1] = lo[i - 1], --i;
      if (i == 0) break;
      ++delta[i - 1];
    }
  }

 private:
  const Spec& spec_;
  std::size_t n_;
  RationalMatrix grid_a_, grid_b_;
  Integer denominator_;
  std::optional<ProjectedCondition> projection_;
};

// The cells of K (inner) or H as index ranges, from the boxes directly.
void InnerRange(const Spec& spec, const Box& box, std::vector<std::int64_t>& lo, std::vector<std::int64_t>& hi) {
  for (std::size_t i = 0; i < spec.n(); ++i) {
    lo.push_back(Ceil((box.lower[i] - spec.offset[i]) / spec.step[i] + Rational(1, 2)).get_si());
    hi.push_back(Floor((box.upper[i] - spec.offset[i]) / spec.step[i] - Rational(1, 2)).get_si());
  }
}

bool InRange(const std::int64_t* cell, const std::vector<std::int64_t>& lo, const std::vector<std::int64_t>& hi) {
  for (std::size_t i = 0; i < lo.size(); ++i)
    if (cell[i] < lo[i] || cell[i] > hi[i]) return false;
  return true;
}

template <class Int>
Int FloorDivide(Int a, Int b) {  // b > 0
  Int q = a / b;
  return q * b > a ? q - 1 : q;
}

// An input iterator over generated (source, target) pairs: next(edge) produces the following one
// or returns false. Lets Boost.Graph build its CSR without an edge list stored beside it.
template <class Next>
class GeneratedEdges {
 public:
  using iterator_category = std::input_iterator_tag;
  using value_type = std::pair<std::uint32_t, std::uint32_t>;
  using difference_type = std::ptrdiff_t;
  using pointer = const value_type*;
  using reference = const value_type&;

  GeneratedEdges() = default;  // the end
  explicit GeneratedEdges(Next& next) : next_(&next) { ++*this; }
  reference operator*() const { return edge_; }
  pointer operator->() const { return &edge_; }
  GeneratedEdges& operator++() {
    if (next_ != nullptr && !(*next_)(edge_)) next_ = nullptr;
    return *this;
  }
  bool operator==(const GeneratedEdges& other) const { return next_ == other.next_; }
  bool operator!=(const GeneratedEdges& other) const { return next_ != other.next_; }

 private:
  Next* next_ = nullptr;
  value_type edge_{};
};

}  // namespace

std::optional<bool> ProjectedMeets(const Spec& spec, const std::vector<std::int64_t>& cell, std::size_t input,
                                   const std::vector<std::int64_t>& target) {
  const Translation translation(spec);
  if (!translation.projection()) return std::nullopt;
  // Numerator of g = Ã·k + b_u − j over the common denominator D.
  std::vector<__int128> numerator;
  for (std::size_t i = 0; i < spec.n(); ++i) {
    Integer z = translation.ScaledB(input, i) - translation.denominator() * Integer(static_cast<long>(target[i]));
    for (std::size_t j = 0; j < spec.n(); ++j) z += translation.ScaledA(i, j) * Integer(static_cast<long>(cell[j]));
    if (abs(z) >= Integer(1) << 56) throw std::out_of_range("ProjectedMeets: offset beyond the 128-bit bound");
    numerator.push_back(static_cast<__int128>(z.get_si()));
  }
  return translation.projection()->Meets(numerator);
}

Certificate Certify(const Spec& spec, const runtime::ControllerTable& table) {
  const auto start = std::chrono::steady_clock::now();
  Certificate result;
  result.entries = table.size();
  auto finish = [&](std::string failure, std::optional<std::vector<std::int64_t>> cell) {
    result.ok = false;
    result.failure = std::move(failure);
    result.failing_cell = std::move(cell);
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
  };

  const std::size_t n = spec.n();
  if (table.step.size() != n) return finish("the table's cells have the wrong dimension", std::nullopt);
  if (!SameText(table.step_exact, spec.step) || !SameText(table.offset_exact, spec.offset))
    return finish("the table's grid (step/offset) differs from the spec's output quantizer", std::nullopt);
  if (table.inputs_exact.size() != spec.inputs.size())
    return finish("the table's alphabet has " + std::to_string(table.inputs_exact.size()) +
                      " inputs, the spec's " + std::to_string(spec.inputs.size()),
                  std::nullopt);
  for (std::size_t u = 0; u < spec.inputs.size(); ++u)
    if (!SameText(table.inputs_exact[u], spec.inputs[u]))
      return finish("input " + std::to_string(u) + " of the table differs from the spec's alphabet", std::nullopt);

  std::vector<std::int64_t> k_lo, k_hi, h_lo, h_hi;
  InnerRange(spec, spec.K, k_lo, k_hi);
  InnerRange(spec, spec.H, h_lo, h_hi);
  const Translation translation(spec);
  // z = D·Ã·k + D·b_u in 64-bit integers: refuse (not certified) data that would not fit.
  const Integer& denominator = translation.denominator();
  Integer bound = 0, largest_k = 0;
  for (std::size_t i = 0; i < n; ++i) largest_k = std::max({largest_k, Integer(std::abs(k_lo[i])), Integer(std::abs(k_hi[i]))});
  std::vector<std::int64_t> scaled_a(n * n), scaled_b(spec.inputs.size() * n);
  for (std::size_t i = 0; i < n; ++i) {
    Integer row = 0;
    for (std::size_t j = 0; j < n; ++j) row += abs(translation.ScaledA(i, j)) * largest_k;
    for (std::size_t u = 0; u < spec.inputs.size(); ++u) bound = std::max(bound, Integer(row + abs(translation.ScaledB(u, i))));
  }
  if (bound >= Integer(1) << 62 || denominator >= Integer(1) << 62)
    return finish("not certified: the translation offsets exceed 64-bit integers (denominator " +
                      denominator.get_str() + ")",
                  std::nullopt);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) scaled_a[i * n + j] = translation.ScaledA(i, j).get_si();
    for (std::size_t u = 0; u < spec.inputs.size(); ++u) scaled_b[u * n + i] = translation.ScaledB(u, i).get_si();
  }
  const std::int64_t d = denominator.get_si();
  result.projection_rows = translation.projection_rows();

  // Every cell inside K first: then the bounding box below has at most K's cells.
  const std::size_t count = table.size();
  for (std::size_t e = 0; e < count; ++e)
    if (!InRange(table.cell(e).data(), k_lo, k_hi))
      return finish("cell " + CellText(table.cell(e)) + " is not a cell of K",
                    std::vector<std::int64_t>(table.cell(e).begin(), table.cell(e).end()));
  // Entry of a cell: a dense slot per cell of the table's bounding box when that is affordable.
  const runtime::CellBox box = table.Bounds();
  std::vector<std::uint32_t> slot;
  if (box.cells <= (std::uint64_t{1} << 28) && box.cells <= 16 * std::uint64_t{count} + 1024) {
    slot.assign(box.cells, kNone);
    for (std::size_t e = 0; e < count; ++e) slot[box.Id(table.cell(e))] = static_cast<std::uint32_t>(e);
  }
  // Row-major strides of the box: an offset δ moves a slot id by Σ δ_i·stride_i while q + δ
  // stays inside the box.
  std::vector<std::int64_t> box_stride(n, 1);
  for (std::size_t i = n; i-- > 1;) box_stride[i - 1] = box_stride[i] * static_cast<std::int64_t>(box.extent(i));
  auto find = [&](const std::int64_t* cell) -> std::uint32_t {
    const std::span<const std::int64_t> probe(cell, n);
    if (!slot.empty()) return box.Contains(probe) ? slot[box.Id(probe)] : kNone;
    const std::size_t entry = table.Find(probe);
    return entry == runtime::ControllerTable::kNotFound ? kNone : static_cast<std::uint32_t>(entry);
  };

  const bool reach = spec.objective == Objective::kReach;
  std::vector<std::uint8_t> in_h(count, 0);
  struct Decided {
    std::uint64_t begin = 0, end = 0;  // into `met` (n per cell) and `met_shift`
    std::size_t candidates = 0;
    std::vector<std::int64_t> low, high;  // bounds of the δ's per axis
  };
  std::vector<std::int64_t> met_shift;  // per met cell: Σ δ_i·stride_i (with the slot lookup)
  std::unordered_map<Residue, std::uint32_t, ResidueHash> residue_index;
  std::vector<Decided> decided;
  std::vector<std::int64_t> met;  // the δ lists of all residues, n per cell
  std::vector<std::uint32_t> decision(count, kNone);
  std::vector<std::int64_t> q(n), target(n);
  // z = D(Ã·k + b_u) = D·q + ρ for an entry with an input.
  struct Entry {
    std::span<const std::int64_t> cell;
    std::int32_t input;
    std::optional<std::uint32_t> steps;
  };
  auto entry_at = [&](std::size_t e) { return Entry{table.cell(e), table.input(e), table.steps(e)}; };
  auto copy = [](std::span<const std::int64_t> cell) { return std::vector<std::int64_t>(cell.begin(), cell.end()); };
  auto translate = [&](const Entry& entry, Residue& rho) {
    const std::size_t input = static_cast<std::size_t>(entry.input);
    for (std::size_t i = 0; i < n; ++i) {
      std::int64_t z = scaled_b[input * n + i];
      for (std::size_t j = 0; j < n; ++j) z += scaled_a[i * n + j] * entry.cell[j];
      q[i] = FloorDivide(z, d);
      rho[i] = z - q[i] * d;
    }
  };
  // Pass 1: validate the entries' inputs, decide each residue once, count the closed-loop edges.
  // For reach, the run is over once in H: edges out of H cells are checked but not part of the
  // closed loop.
  std::uint64_t graph_edges = 0;
  Residue rho{};
  for (std::size_t e = 0; e < count; ++e) {
    const Entry entry = entry_at(e);
    in_h[e] = InRange(entry.cell.data(), h_lo, h_hi);
    if (entry.input < 0 || static_cast<std::size_t>(entry.input) >= spec.inputs.size()) {
      if (entry.input < 0 && reach && in_h[e]) continue;
      return finish("cell " + CellText(entry.cell) + (entry.input < 0 ? " has no input" : " has an input outside the alphabet"),
                    copy(entry.cell));
    }
    translate(entry, rho);
    auto [known, inserted] = residue_index.try_emplace(rho, static_cast<std::uint32_t>(decided.size()));
    if (inserted) {
      Decided answer;
      answer.begin = met.size() / n;
      std::size_t projected = 0, programs = 0;
      translation.Decide(rho, met, projected, programs);
      answer.end = met.size() / n;
      answer.candidates = projected + programs;
      answer.low.assign(n, std::numeric_limits<std::int64_t>::max());
      answer.high.assign(n, std::numeric_limits<std::int64_t>::min());
      for (std::uint64_t m = answer.begin; m < answer.end; ++m) {
        std::int64_t shift = 0;
        for (std::size_t i = 0; i < n; ++i) {
          answer.low[i] = std::min(answer.low[i], met[m * n + i]);
          answer.high[i] = std::max(answer.high[i], met[m * n + i]);
          shift += met[m * n + i] * box_stride[i];
        }
        met_shift.push_back(shift);
      }
      result.projected_decisions += projected;
      result.linear_programs += programs;
      decided.push_back(answer);
    }
    decision[e] = known->second;
    const Decided& answer = decided[known->second];
    result.candidates += answer.candidates;
    result.transitions += answer.end - answer.begin;
    if (!(reach && in_h[e])) graph_edges += answer.end - answer.begin;
  }
  residue_index = {};
  if (graph_edges >= std::numeric_limits<std::uint32_t>::max())
    return finish("not certified: the closed loop has more than 2^32 - 1 transitions", std::nullopt);

  // Coverage of J (outer cells: every initial state in J), counted now while the lookup exists.
  std::vector<std::int64_t> lo(n), hi(n);
  for (std::size_t i = 0; i < n; ++i) {
    lo[i] = Floor((spec.J.lower[i] - spec.offset[i]) / spec.step[i] - Rational(1, 2)).get_si() + 1;
    hi[i] = Floor((spec.J.upper[i] - spec.offset[i]) / spec.step[i] + Rational(1, 2)).get_si();
  }
  std::uint64_t j_cells = 0, j_uncovered = 0;
  std::optional<std::vector<std::int64_t>> first_uncovered;
  for (std::vector<std::int64_t> j = lo;;) {
    ++j_cells;
    if (find(j.data()) == kNone) {
      ++j_uncovered;
      if (!first_uncovered) first_uncovered = j;
    }
    std::size_t i = n;
    while (i > 0 && j[i - 1] == hi[i - 1]) j[i - 1] = lo[i - 1], --i;
    if (i == 0) break;
    ++j[i - 1];
  }

  // Pass 2, inside the graph's construction: every successor of every entry, in entry order, is
  // checked to be a table entry inside K; the first that is not stops the construction.
  // When all of an entry's successors q + δ lie in the box (so in K), each one's slot is the
  // slot of q moved by the δ's shift: no per-successor range test or id computation.
  std::size_t next_entry = 0;
  std::uint32_t source = 0;
  bool in_graph = false, inside_box = false;
  std::int64_t q_id = 0;
  std::uint64_t next_met = 0, end_met = 0;
  std::optional<Certificate> failed;
  auto next_edge = [&](std::pair<std::uint32_t, std::uint32_t>& edge) {
    for (;;) {
      while (next_met == end_met) {
        if (next_entry == count) return false;
        const std::size_t e = next_entry++;
        if (decision[e] == kNone) continue;
        translate(entry_at(e), rho);
        source = static_cast<std::uint32_t>(e);
        in_graph = !(reach && in_h[e]);
        const Decided& answer = decided[decision[e]];
        next_met = answer.begin;
        end_met = answer.end;
        inside_box = !slot.empty() && answer.end > answer.begin;
        q_id = 0;
        for (std::size_t i = 0; i < n && inside_box; ++i) {
          inside_box = q[i] + answer.low[i] >= box.lower[i] && q[i] + answer.high[i] <= box.upper[i];
          if (inside_box) q_id += (q[i] - box.lower[i]) * box_stride[i];
        }
      }
      const std::uint64_t m = next_met++;
      if (inside_box) {
        const std::uint32_t reached = slot[static_cast<std::uint64_t>(q_id + met_shift[m])];
        if (reached != kNone) {
          if (!in_graph) continue;
          edge = {source, reached};
          return true;
        }
      }
      for (std::size_t i = 0; i < n; ++i) target[i] = q[i] + met[m * n + i];
      const Entry entry = entry_at(source);
      if (!InRange(target.data(), k_lo, k_hi)) {
        failed = finish("cell " + CellText(entry.cell) + " with input " + std::to_string(entry.input) +
                            " can leave K (reaches cell " + CellText(target) + ")",
                        copy(entry.cell));
        return false;
      }
      const std::uint32_t reached = find(target.data());
      if (reached == kNone) {
        failed = finish("cell " + CellText(entry.cell) + " with input " + std::to_string(entry.input) +
                            " reaches cell " + CellText(target) + ", which has no entry",
                        copy(entry.cell));
        return false;
      }
      if (!in_graph) continue;
      edge = {source, reached};
      return true;
    }
  };
  using Graph = boost::compressed_sparse_row_graph<boost::directedS, boost::no_property, boost::no_property,
                                                   boost::no_property, std::uint32_t, std::uint32_t>;
  const Graph graph(boost::edges_are_sorted, GeneratedEdges<decltype(next_edge)>(next_edge),
                    GeneratedEdges<decltype(next_edge)>(), static_cast<std::uint32_t>(count),
                    static_cast<std::uint32_t>(graph_edges));
  if (failed) return *failed;
  decision = {};
  slot = {};
  std::vector<std::uint32_t> component(count);
  const std::uint32_t components =
      count ? boost::strong_components(
                  graph, boost::make_iterator_property_map(component.begin(), boost::get(boost::vertex_index, graph)))
            : 0;
  // Tarjan's algorithm completes a component after every component it reaches, so the numbering is
  // a reverse topological order of the condensation; checked here rather than assumed.
  std::vector<std::uint8_t> self_loop(count, 0);
  for (std::uint32_t e = 0; e < count; ++e) {
    for (auto [t, end] = boost::adjacent_vertices(e, graph); t != end; ++t) {
      if (component[*t] > component[e])
        return finish("internal: strong components not in reverse topological order", std::nullopt);
      self_loop[e] = self_loop[e] || *t == e;
    }
  }

  // The entries grouped by component, in component order.
  std::vector<std::uint32_t> order(count), first(components + 1, 0);
  for (std::uint32_t e = 0; e < count; ++e) ++first[component[e] + 1];
  for (std::uint32_t c = 0; c < components; ++c) first[c + 1] += first[c];
  {
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (std::uint32_t e = 0; e < count; ++e) order[fill[component[e]]++] = e;
  }

  // Cycles: for practical stability / invariance each must lie in H; for reach there may be none
  // before H is reached.
  for (std::uint32_t e = 0; e < count; ++e) {
    if (first[component[e] + 1] - first[component[e]] == 1 && !self_loop[e]) continue;
    if (reach || !in_h[e])
      return finish("cell " + CellText(table.cell(e)) + " lies on a closed-loop cycle " +
                        (reach ? "that never visits H" : "that leaves H"),
                    copy(table.cell(e)));
  }

  // Worst-case steps: the longest closed-loop path into the region F the loop never leaves again
  // (H itself for reach; else the largest successor-closed set of H cells). Cells that can reach a
  // cycle outside F have no bound. Components in increasing number come successors first.
  constexpr std::uint32_t kUnbounded = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint8_t> in_f(count, 0);
  std::vector<std::uint32_t> steps(count, kUnbounded);
  for (std::uint32_t c = 0; c < components; ++c) {
    const std::uint32_t* begin = order.data() + first[c];
    const std::uint32_t* end = order.data() + first[c + 1];
    bool closed = true;  // every member in H with every successor in the component or in F
    for (const std::uint32_t* v = begin; v != end && closed; ++v) {
      closed = in_h[*v] != 0;
      for (auto [t, t_end] = boost::adjacent_vertices(*v, graph); t != t_end && closed; ++t)
        closed = component[*t] == c || in_f[*t];
    }
    if (reach) closed = in_h[*begin] != 0;
    if (closed) {
      for (const std::uint32_t* v = begin; v != end; ++v) in_f[*v] = 1, steps[*v] = 0;
      continue;
    }
    if (end - begin > 1 || self_loop[*begin]) continue;  // a cycle outside F: unbounded
    const std::uint32_t v = *begin;
    std::uint32_t longest = 0;
    bool bounded = boost::out_degree(v, graph) > 0;
    for (auto [t, t_end] = boost::adjacent_vertices(v, graph); t != t_end && bounded; ++t) {
      bounded = steps[*t] != kUnbounded;
      longest = std::max(longest, steps[*t]);
    }
    if (bounded) steps[v] = longest + 1;
  }
  for (std::size_t e = 0; e < count; ++e) {
    const Entry entry = entry_at(e);
    const bool bounded = steps[e] != kUnbounded;
    if (bounded) {
      result.max_steps = std::max(result.max_steps.value_or(0), steps[e]);
    } else {
      ++result.unbounded_entries;
    }
    const bool claim_ok = bounded ? entry.steps == steps[e] : !entry.steps.has_value();
    if (!claim_ok)
      return finish("cell " + CellText(entry.cell) + " claims steps " +
                        (entry.steps ? std::to_string(*entry.steps) : std::string("null")) +
                        ", the closed loop needs " + (bounded ? std::to_string(steps[e]) : std::string("unbounded")),
                    copy(entry.cell));
  }

  result.ok = true;
  result.j_cells = j_cells;
  result.j_cells_uncovered = j_uncovered;
  result.j_covered = !first_uncovered;
  if (first_uncovered) {
    result.failure = "J cell " + CellText(*first_uncovered) + " has no entry";
    result.failing_cell = *first_uncovered;
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace qsc::synth
