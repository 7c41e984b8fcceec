#include "qsc/synth/theory/theory.hpp"

#include <gtest/gtest.h>

#include "qsc/synth/certificate/certify.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

using testing::RandomRational;

RationalMatrix Mul(const RationalMatrix& x, const RationalMatrix& y) {
  RationalMatrix z(x.size(), RationalVector(y[0].size(), Rational(0)));
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t k = 0; k < y.size(); ++k)
      for (std::size_t j = 0; j < y[0].size(); ++j) z[i][j] += x[i][k] * y[k][j];
  return z;
}

// det by cofactor expansion (tiny matrices only): independent of the engine's elimination.
Rational Det(const RationalMatrix& m) {
  if (m.size() == 1) return m[0][0];
  Rational d = 0;
  for (std::size_t c = 0; c < m.size(); ++c) {
    RationalMatrix minor;
    for (std::size_t r = 1; r < m.size(); ++r) {
      RationalVector row;
      for (std::size_t j = 0; j < m.size(); ++j)
        if (j != c) row.push_back(m[r][j]);
      minor.push_back(row);
    }
    d += (c % 2 ? -1 : 1) * m[0][c] * Det(minor);
  }
  return d;
}

TEST(Analyze, CanonicalExampleByHand) {
  const Theory t = Analyze(ReadSpec(QSC_SOURCE_DIR "/specs/canon_unstable.json"));
  // det(zI − A) = z² − 3z + 2 for A = [[0, 1], [−2, 3]].
  EXPECT_EQ(t.a, (RationalVector{2, -3}));
  EXPECT_EQ(t.S, 5);
  EXPECT_EQ(t.abs_det, 2);
  EXPECT_TRUE(t.controllable);
  EXPECT_TRUE(t.canonical_coordinates);
  EXPECT_EQ(t.k, (RationalVector{-2, 3}));  // u = −kᵀz = 2z₁ − 3z₂ cancels the last row
  EXPECT_EQ(*t.h_star, Rational(7, 8));     // (1/2 + 5/4)/2
  EXPECT_EQ(*t.exact_state_min_half_width, Rational(1, 4));
  EXPECT_EQ(*t.j_max, Rational(9, 8));      // (12 + 1/2)(1/2)/5 − 1/8
  EXPECT_EQ(*t.epsilon, Rational(7, 8));
  ASSERT_EQ(t.eigenvalues.size(), 2u);
  EXPECT_NEAR(std::abs(t.eigenvalues[0] * t.eigenvalues[1]), 2.0, 1e-12);
}

// x+ = 2x + u with μ = 1/2, N = 6, Δ = 1: h* = (1/2 + 2)/2 = 5/4 but (6 + 1/2)(1/2)/2 − 1/2 = 9/8,
// so no j is in the range and none is reported.
TEST(Analyze, AnEmptyJRangeIsNotReported) {
  const Theory t = Analyze(ReadSpec(QSC_SOURCE_DIR "/specs/memory_scalar.json"));
  EXPECT_EQ(t.S, 2);
  EXPECT_EQ(*t.h_star, Rational(5, 4));
  EXPECT_FALSE(t.j_min.has_value());
  EXPECT_FALSE(t.j_max.has_value());
}

// On random controllable systems: T carries the companion form, k is dead-beat, a is det(zI − A).
TEST(Analyze, CanonicalFormAndDeadBeatGainAreExact) {
  std::mt19937 rng(11);
  int checked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const std::size_t n = 1 + trial % 3;
    Spec spec = testing::RandomSpec(rng, n);
    spec.B.assign(n, RationalVector{Rational(0)});
    for (auto& row : spec.B) row[0] = RandomRational(rng, -1, 1, {1, 2});
    spec.inputs = {{Rational(-1)}, {Rational(0)}, {Rational(1)}};
    const Theory t = Analyze(spec);
    for (int z = -2; z <= 2; ++z) {
      RationalMatrix m = spec.A;
      for (auto& row : m)
        for (auto& x : row) x = -x;
      for (std::size_t i = 0; i < n; ++i) m[i][i] += z;
      Rational p = 1;
      for (std::size_t i = 0; i < n; ++i) p *= z;
      for (std::size_t i = 0; i < n; ++i) {
        Rational zi = 1;
        for (std::size_t e = 0; e < i; ++e) zi *= z;
        p += t.a[i] * zi;
      }
      ASSERT_EQ(Det(m), p);
    }
    if (!t.controllable) continue;
    ++checked;
    RationalMatrix companion(n, RationalVector(n, Rational(0)));
    for (std::size_t i = 0; i + 1 < n; ++i) companion[i][i + 1] = 1;
    for (std::size_t j = 0; j < n; ++j) companion[n - 1][j] = -t.a[j];
    ASSERT_EQ(Mul(spec.A, t.T), Mul(t.T, companion));
    for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(t.T[i][n - 1], spec.B[i][0]);
    RationalMatrix closed = spec.A;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) closed[i][j] -= spec.B[i][0] * t.k[j];
    RationalMatrix power = closed;
    for (std::size_t i = 1; i < n; ++i) power = Mul(power, closed);
    for (const auto& row : power)
      for (const auto& x : row) ASSERT_EQ(x, 0);
  }
  EXPECT_GT(checked, 20);
}

// A canonical-form spec: z_i+ = z_{i+1}, z_n+ = −a·z + u, cells of side Δ centred on ΔZⁿ,
// K = H_k, H = H_h (both cell aligned: k, h multiples of Δ plus Δ/2), U = μ·{−N..N} wide enough.
struct Canonical {
  Spec spec;
  Rational mu, delta, S;
};

Canonical RandomCanonical(std::mt19937& rng, std::size_t n) {
  Canonical c;
  c.delta = testing::RandomPositive(rng, {2, 3, 4, 5});
  c.mu = RandomRational(rng, 1, 2, {2, 3, 4});
  if (c.mu == 0) c.mu = Rational(1, 2);
  RationalVector a(n);
  for (auto& x : a) x = RandomRational(rng, -2, 2, {1, 2, 3});
  c.S = 0;
  for (auto& x : a) c.S += abs(x);
  Spec& s = c.spec;
  s.A.assign(n, RationalVector(n, Rational(0)));
  for (std::size_t i = 0; i + 1 < n; ++i) s.A[i][i + 1] = 1;
  for (std::size_t j = 0; j < n; ++j) s.A[n - 1][j] = -a[j];
  s.B.assign(n, RationalVector{Rational(0)});
  s.B[n - 1][0] = 1;
  s.step.assign(n, c.delta);
  s.offset.assign(n, Rational(0));
  return c;
}

Rational CellAligned(const Rational& at_least, const Rational& delta) {  // smallest (k + 1/2)Δ >= at_least
  Integer k = Ceil(at_least / delta - Rational(1, 2));
  if (k < 0) k = 0;
  return (Rational(k) + Rational(1, 2)) * delta;
}

void SetSets(Canonical& c, const Rational& k, const Rational& h) {
  const std::size_t n = c.spec.n();
  c.spec.K = Box{RationalVector(n, -k), RationalVector(n, k)};
  c.spec.H = Box{RationalVector(n, -h), RationalVector(n, h)};
  c.spec.J = c.spec.K;
  // Inputs never saturate inside K: |a·ŷ| <= S·(k + Δ/2).
  const Integer N = Ceil(c.S * (k + c.delta / 2) / c.mu) + 1;
  c.spec.inputs.clear();
  for (Integer q = -N; q <= N; ++q) c.spec.inputs.push_back({Rational(q) * c.mu});
}

std::size_t Count(const CellSet& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), 1)); }

class RandomCanonicalSystems : public ::testing::TestWithParam<int> {};

TEST_P(RandomCanonicalSystems, EngineMatchesTheory) {
  std::mt19937 rng(GetParam());
  const std::size_t n = 1 + GetParam() % 3;
  Canonical c = RandomCanonical(rng, n);
  const Rational h_star = (c.mu + c.delta * c.S) / 2;
  SCOPED_TRACE("n = " + std::to_string(n) + ", mu = " + ToString(c.mu) + ", delta = " + ToString(c.delta) +
               ", S = " + ToString(c.S));
  // (a) sufficiency: every cell-aligned h >= h* (the first two) is all invariant.
  for (int extra = 0; extra < 2; ++extra) {
    const Rational h = CellAligned(h_star, c.delta) + extra * c.delta;
    SetSets(c, h + c.delta, h);
    ASSERT_TRUE(Analyze(c.spec).canonical_coordinates);
    ASSERT_EQ(*Analyze(c.spec).h_star, h_star);
    const Abstraction a = BuildAbstraction(c.spec);
    const CellSet hs = CellsOf(a.grid(), InnerCells(c.spec.H, c.spec.step, c.spec.offset));
    EXPECT_EQ(Solve(a, hs, Objective::kInvariance).invariant, hs) << "h = " << ToString(h);
  }
  // (b) necessity: with S > 1 no centred hypercube with h < μ/2 is controlled invariant.
  if (c.S > 1)
    for (Rational h = c.delta / 2; h < c.mu / 2; h += c.delta) {
      SetSets(c, CellAligned(h_star, c.delta) + c.delta, h);
      const Abstraction a = BuildAbstraction(c.spec);
      const CellSet hs = CellsOf(a.grid(), InnerCells(c.spec.H, c.spec.step, c.spec.offset));
      EXPECT_NE(Solve(a, hs, Objective::kInvariance).invariant, hs) << "h = " << ToString(h);
    }
  // (c) the rounding controller is certified and every sampled trajectory is in H_{h*} after n
  // steps; (d) its basin lies inside the engine's.
  const Rational k_half = CellAligned(h_star, c.delta) + 2 * c.delta;
  SetSets(c, k_half, CellAligned(h_star, c.delta));
  SynthesisOptions options;
  options.method = Method::kRounding;
  const SynthesisResult r = Synthesize(c.spec, options);
  ASSERT_TRUE(r.certificate.ok) << r.certificate.failure;
  ASSERT_TRUE(r.rounding.has_value());
  for (std::uint32_t cell = 0; cell < r.abstraction.cell_count(); ++cell)
    if (r.rounding->fixpoint.basin[cell]) ASSERT_TRUE(r.fixpoint.basin[cell]);
  const std::vector<std::uint32_t> inputs = RoundingInputs(c.spec, r.theory, r.abstraction.grid());
  std::uniform_int_distribution<int> fraction(0, 16);
  for (int sample = 0; sample < 200; ++sample) {
    RationalVector z(n);
    for (auto& x : z) x = Rational(fraction(rng) - 8, 8) * k_half * Rational(31, 32);
    for (std::size_t t = 0; t < n + 2; ++t) {
      const CellIndex cell = testing::ExactCell(c.spec, z);
      ASSERT_TRUE(r.abstraction.grid().Contains(cell));
      z = testing::Image(c.spec, z, inputs[r.abstraction.grid().Id(cell)], {});
      if (t + 1 >= n)
        for (const Rational& x : z) ASSERT_LE(abs(x), h_star) << "step " << t + 1;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, RandomCanonicalSystems, ::testing::Range(0, 18));

TEST(RoundingUnavailable, ExplainsWhy) {
  const Theory two_input = Analyze(ReadSpec(QSC_SOURCE_DIR "/specs/two_input.json"));
  ASSERT_TRUE(RoundingUnavailable(two_input).has_value());
  EXPECT_NE(RoundingUnavailable(two_input)->find("single-input"), std::string::npos);
  EXPECT_FALSE(RoundingUnavailable(Analyze(ReadSpec(QSC_SOURCE_DIR "/specs/canon_unstable.json"))).has_value());
}

}  // namespace
}  // namespace qsc::synth
