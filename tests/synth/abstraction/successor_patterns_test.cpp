// The fast path (successors as translated patterns, predecessors by lattice inversion) against the
// exact-only path (every pair decided by the exact test and stored): identical abstractions,
// fixed points and controllers on random problems with uneven steps, offsets, disturbances and
// fractional A in grid units (many residue classes).

#include "qsc/synth/abstraction/successor_patterns.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>

#include "qsc/synth/abstraction/abstraction.hpp"
#include "qsc/synth/games/controller.hpp"
#include "qsc/synth/games/fixpoint.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

using testing::RandomRational;

Spec VariedSpec(std::mt19937& rng, std::size_t n) {
  Spec spec = testing::RandomSpec(rng, n);
  const std::vector<Rational> steps{Rational(1, 2), Rational(1, 3), Rational(2, 5), Rational(3, 4)};
  std::uniform_int_distribution<std::size_t> pick(0, steps.size() - 1);
  for (std::size_t i = 0; i < n; ++i) spec.step[i] = steps[pick(rng)];
  for (auto& row : spec.A)
    for (auto& a : row) a = RandomRational(rng, -2, 2, {1, 2, 3, 5});
  std::uniform_int_distribution<int> below(n == 3 ? 2 : 3, n == 3 ? 3 : 7), above(n == 3 ? 2 : 3, n == 3 ? 4 : 8);
  auto face = [&](std::size_t i, int k) -> Rational { return spec.offset[i] + (Rational(k) - Rational(1, 2)) * spec.step[i]; };
  for (std::size_t i = 0; i < n; ++i) {
    spec.K.lower[i] = face(i, -below(rng));
    spec.K.upper[i] = face(i, above(rng) + 1);
    spec.H.lower[i] = face(i, -1);
    spec.H.upper[i] = face(i, 2);
  }
  spec.J = spec.H;
  return spec;
}

std::vector<std::uint64_t> PredecessorPairs(const Abstraction& a, std::uint32_t cell) {
  std::vector<std::uint64_t> pairs;
  a.ForEachPredecessor(cell, [&](std::uint32_t c, std::uint32_t u) { pairs.push_back(a.Pair(c, u)); });
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

// The same pairs, enumerated as two input ranges split at `split`; each pair must be in its range.
std::vector<std::uint64_t> SplitPredecessorPairs(const Abstraction& a, std::uint32_t cell, std::uint32_t split) {
  std::vector<std::uint64_t> pairs;
  for (const auto [first, end] : {std::pair{0u, split}, std::pair{split, a.input_count()}})
    a.ForEachPredecessor(cell, first, end, [&](std::uint32_t c, std::uint32_t u) {
      EXPECT_TRUE(u >= first && u < end) << "input " << u << " outside [" << first << ", " << end << ")";
      pairs.push_back(a.Pair(c, u));
    });
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

// Compares everything the two storages answer; returns whether the patterns applied (else
// expects the reason to be a singular A) and whether they have several residue classes.
std::pair<bool, bool> ExpectAgreement(const Spec& spec, const std::string& trial) {
  AbstractionOptions fast_options, exact_options;
  fast_options.storage = Storage::kAuto;
  exact_options.storage = Storage::kExplicit;
  const Abstraction fast = BuildAbstraction(spec, fast_options);
  const Abstraction exact = BuildAbstraction(spec, exact_options);
  const std::string what = trial + " (" + fast.storage_note() + ")";
  EXPECT_FALSE(exact.patterned());
  if (!fast.patterned()) {
    EXPECT_NE(fast.storage_note().find("singular"), std::string::npos) << what;
    return {false, false};
  }
  EXPECT_EQ(fast.transition_count(), exact.transition_count()) << what;
  EXPECT_EQ(fast.out_pair_count(), exact.out_pair_count()) << what;
  for (std::uint64_t p = 0; p < exact.pair_count(); ++p) {
    EXPECT_EQ(fast.out(p), exact.out(p)) << what << " pair " << p;
    EXPECT_EQ(fast.successors(p), exact.successors(p)) << what << " pair " << p;
    if (::testing::Test::HasFailure()) return {true, false};
  }
  for (std::uint32_t c = 0; c < exact.cell_count(); ++c) {
    const std::vector<std::uint64_t> expected = PredecessorPairs(exact, c);
    EXPECT_EQ(PredecessorPairs(fast, c), expected) << what << " cell " << c;
    const std::uint32_t split = c % (exact.input_count() + 1);
    EXPECT_EQ(SplitPredecessorPairs(fast, c, split), expected) << what << " cell " << c << " split " << split;
    EXPECT_EQ(SplitPredecessorPairs(exact, c, split), expected) << what << " cell " << c << " split " << split;
  }

  const CellSet h = CellsOf(exact.grid(), InnerCells(spec.H, spec.step, spec.offset));
  const std::vector<std::uint32_t> preference = InputPreference(spec);
  for (Objective objective : {Objective::kPracticalStability, Objective::kInvariance, Objective::kReach}) {
    const FixpointResult f = Solve(fast, h, objective), e = Solve(exact, h, objective);
    EXPECT_EQ(f.invariant, e.invariant) << what;
    EXPECT_EQ(f.basin, e.basin) << what;
    EXPECT_EQ(f.rank, e.rank) << what;
    EXPECT_EQ(f.layer, e.layer) << what;
    const ControllerChoice cf = ChooseController(fast, f, h, objective, preference);
    const ControllerChoice ce = ChooseController(exact, e, h, objective, preference);
    EXPECT_EQ(cf.input, ce.input) << what;
    EXPECT_EQ(cf.steps, ce.steps) << what;
  }
  return {true, fast.patterns()->pattern_count() > spec.inputs.size()};
}

TEST(SuccessorPatterns, AgreeWithTheExplicitExactPathOnRandomProblems) {
  std::mt19937 rng(2026);
  int patterned = 0, with_classes = 0;
  for (int trial = 0; trial < 36 && !HasFailure(); ++trial) {
    const auto [applied, classes] = ExpectAgreement(VariedSpec(rng, 1 + trial % 3), "trial " + std::to_string(trial));
    patterned += applied;
    with_classes += classes;
  }
  // The comparison must have exercised the patterns, including many residue classes.
  EXPECT_GE(patterned, 24);
  EXPECT_GE(with_classes, 12);
}

Rational Determinant(const std::vector<RationalVector>& a) {
  if (a.size() == 1) return a[0][0];
  if (a.size() == 2) return a[0][0] * a[1][1] - a[0][1] * a[1][0];
  Rational det = 0;
  for (std::size_t j = 0; j < 3; ++j) {
    const std::size_t k = (j + 1) % 3, l = (j + 2) % 3;
    det += a[0][j] * (a[1][k] * a[2][l] - a[1][l] * a[2][k]);
  }
  return det;
}

// On a wider K most targets lie away from its boundary, where the predecessors skip every
// per-entry test: both kinds of target must agree with the explicit lists, in 1 to 3 dimensions
// and for both signs of det M (that of det A: M = diag(Δ)⁻¹·A·diag(Δ)·diag(d) with Δ, d > 0).
TEST(SuccessorPatterns, AgreeWithTheExplicitPathAwayFromTheBoundaryOfK) {
  std::mt19937 rng(5150);
  std::array<std::uint64_t, 4> interior{}, boundary{};  // per dimension
  int positive = 0, negative = 0;
  for (int trial = 0; trial < 15 && !HasFailure(); ++trial) {
    const std::size_t n = 1 + trial % 3;
    Spec spec = VariedSpec(rng, n);
    for (auto& row : spec.A)
      for (auto& a : row) a /= 3;
    for (std::size_t i = 0; i < n; ++i) {
      const Rational cells = n == 1 ? 40 : n == 2 ? 14 : 6;
      spec.K.lower[i] = spec.offset[i] - (cells + Rational(1, 2)) * spec.step[i];
      spec.K.upper[i] = spec.offset[i] + (cells + Rational(1, 2)) * spec.step[i];
    }
    if (!ExpectAgreement(spec, "wide trial " + std::to_string(trial)).first) continue;
    ++(Determinant(spec.A) > 0 ? positive : negative);
    const Abstraction a = BuildAbstraction(spec);
    for (std::uint32_t c = 0; c < a.cell_count(); ++c) ++(a.patterns()->AllEntriesPass(c) ? interior[n] : boundary[n]);
  }
  for (std::size_t n = 1; n <= 3; ++n) {
    EXPECT_GT(interior[n], 100u) << "n = " << n;
    EXPECT_GT(boundary[n], 100u) << "n = " << n;
  }
  EXPECT_GE(positive, 3);
  EXPECT_GE(negative, 3);
}

// Steps above 1 with expanding dynamics: images reach far beyond K in cells (the range the exact
// test is bounded for must still hold them).
TEST(SuccessorPatterns, AgreeWithTheExplicitPathForCoarseStepsAndExpandingDynamics) {
  std::mt19937 rng(77);
  int patterned = 0;
  for (int trial = 0; trial < 12 && !HasFailure(); ++trial) {
    const std::size_t n = 1 + trial % 3;
    Spec spec = VariedSpec(rng, n);
    const Rational scale = trial % 2 ? Rational(5) : Rational(12, 5);
    for (std::size_t i = 0; i < n; ++i) {
      spec.step[i] *= scale;
      spec.offset[i] *= scale;
      spec.K.lower[i] *= scale, spec.K.upper[i] *= scale;
      spec.H.lower[i] *= scale, spec.H.upper[i] *= scale;
      spec.A[i][i] += 2;  // expanding
    }
    for (auto& u : spec.inputs)
      for (auto& v : u) v *= scale;
    if (spec.disturbance)
      for (std::size_t i = 0; i < n; ++i) spec.disturbance->lower[i] *= scale, spec.disturbance->upper[i] *= scale;
    spec.J = spec.H;
    patterned += ExpectAgreement(spec, "coarse trial " + std::to_string(trial)).first;
  }
  EXPECT_GE(patterned, 8);
}

// Stepping the cursor cell by cell (no division) gives the context computed from scratch, across
// the carries of every axis and the class wrap-arounds.
TEST(SuccessorPatterns, CursorStepsAgreeWithContextsFromScratch) {
  std::mt19937 rng(99);
  int checked = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const Spec spec = VariedSpec(rng, 1 + trial % 3);
    const Abstraction a = BuildAbstraction(spec);
    if (!a.patterned()) continue;
    const SuccessorPatterns& p = *a.patterns();
    for (std::uint32_t start : {0u, a.cell_count() / 3}) {
      SuccessorPatterns::Cursor cursor(p, start);
      for (std::uint32_t c = start; c < a.cell_count(); ++c, cursor.Next()) {
        const SuccessorPatterns::Context expected = p.ContextOf(c);
        ASSERT_EQ(cursor.context().pattern_row, expected.pattern_row) << "trial " << trial << " cell " << c;
        ASSERT_EQ(cursor.context().id_shift, expected.id_shift) << "trial " << trial << " cell " << c;
        ASSERT_EQ(cursor.context().shift, expected.shift) << "trial " << trial << " cell " << c;
        ++checked;
      }
    }
    std::uint32_t next = 5;
    a.ForEachCell(5, a.cell_count(), [&](std::uint32_t c, const Abstraction::CellView& view) {
      EXPECT_EQ(c, next++);
      for (std::uint32_t u = 0; u < a.input_count(); ++u) EXPECT_EQ(view.SuccessorList(u), a.cell(c).SuccessorList(u));
    });
    EXPECT_EQ(next, std::max(5u, a.cell_count()));
  }
  EXPECT_GT(checked, 1000);
}

TEST(SuccessorPatterns, PredecessorsInvertSuccessors) {
  std::mt19937 rng(7);
  const Spec spec = VariedSpec(rng, 2);
  const Abstraction a = BuildAbstraction(spec);
  ASSERT_TRUE(a.patterned()) << a.storage_note();
  std::uint64_t total = 0;
  for (std::uint32_t c = 0; c < a.cell_count(); ++c)
    a.ForEachPredecessor(c, [&](std::uint32_t from, std::uint32_t u) {
      const auto succ = a.successors(a.Pair(from, u));
      EXPECT_TRUE(std::binary_search(succ.begin(), succ.end(), c));
      ++total;
    });
  EXPECT_EQ(total, a.transition_count());
}

TEST(SuccessorPatterns, SingularSystemsFallBackToExplicitLists) {
  std::mt19937 rng(11);
  Spec spec = VariedSpec(rng, 2);
  spec.A = {{Rational(1), Rational(2)}, {Rational(1, 2), Rational(1)}};  // det 0
  const Abstraction a = BuildAbstraction(spec);
  EXPECT_FALSE(a.patterned());
  EXPECT_NE(a.storage_note().find("singular"), std::string::npos) << a.storage_note();
  AbstractionOptions only_patterns;
  only_patterns.storage = Storage::kPatterns;
  EXPECT_THROW(BuildAbstraction(spec, only_patterns), std::invalid_argument);
}

TEST(SuccessorPatterns, ClassesFollowTheDenominatorsOfAInGridUnits) {
  // Ã = diag(Δ)⁻¹ A diag(Δ): with A = [[1, 1/10], [0, 1]] and equal steps, column 2 has period 10,
  // so 10 classes (K has more than 10 cells along axis 2), one pattern per class and input.
  Spec spec;
  spec.A = {{Rational(1), Rational(1, 10)}, {Rational(0), Rational(1)}};
  spec.B = {{Rational(0)}, {Rational(1, 10)}};
  spec.inputs = {{Rational(-1)}, {Rational(0)}, {Rational(1)}};
  spec.step = {Rational(1, 20), Rational(1, 20)};
  spec.offset = {Rational(0), Rational(0)};
  spec.K = Box{{Rational(-41, 40), Rational(-41, 40)}, {Rational(41, 40), Rational(41, 40)}};
  spec.H = Box{{Rational(-11, 40), Rational(-11, 40)}, {Rational(11, 40), Rational(11, 40)}};
  spec.J = spec.H;
  std::string why;
  const auto patterns = SuccessorPatterns::Make(spec, Grid(InnerCells(spec.K, spec.step, spec.offset)), why);
  ASSERT_NE(patterns, nullptr) << why;
  EXPECT_EQ(patterns->pattern_count(), 10u * 3u);
  EXPECT_EQ(patterns->lattice_index(), 10u);  // |det M| = det(Ã) · 1 · 10
}

}  // namespace
}  // namespace qsc::synth
