#include "qsc/synth/abstraction/abstraction.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <vector>

#include "qsc/synth/certificate/certify.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

using testing::CellSamples;
using testing::DisturbanceSamples;
using testing::ExactCell;
using testing::HullCells;
using testing::Image;
using testing::RandomSpec;

Spec Canon() { return ReadSpec(QSC_SOURCE_DIR "/specs/canon_unstable.json"); }

TEST(Abstraction, CanonicalExampleMatchesIndependentCounts) {
  const Abstraction a = BuildAbstraction(Canon());
  EXPECT_EQ(a.cell_count(), 289u);
  EXPECT_EQ(a.input_count(), 25u);
  EXPECT_EQ(a.transition_count(), 7685u);  // successors over the pairs that stay in K
}

TEST(Abstraction, ThreadCountDoesNotChangeTheResult) {
  const Spec spec = Canon();
  AbstractionOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const Abstraction a = BuildAbstraction(spec, one), b = BuildAbstraction(spec, two);
  ASSERT_EQ(a.pair_count(), b.pair_count());
  for (std::uint64_t p = 0; p < a.pair_count(); ++p) {
    ASSERT_EQ(a.out(p), b.out(p));
    ASSERT_TRUE(std::ranges::equal(a.successors(p), b.successors(p)));
  }
}


// A block that throws (a progress callback stopping the work) neither ends the process nor cuts
// the other blocks short; ParallelBlocks rethrows once they are done.
TEST(Abstraction, ParallelBlocksRethrowsWhatABlockThrewOnceAllHaveEnded) {
  std::vector<std::uint8_t> visited(1000, 0);
  EXPECT_THROW(ParallelBlocks(1000, 2,
                              [&](unsigned t, std::uint32_t begin, std::uint32_t end) {
                                if (t == 1) throw std::runtime_error("stop");
                                for (std::uint32_t i = begin; i < end; ++i) visited[i] = 1;
                              }),
               std::runtime_error);
  EXPECT_EQ(std::count(visited.begin(), visited.end(), 1), 500);
  EXPECT_EQ(std::count(visited.begin(), visited.begin() + 500, 1), 500);
}

class RandomSystems : public ::testing::TestWithParam<int> {};

// (a) soundness: every sampled concrete successor is in Post, or outside K only for an out pair;
// (b) exactness: Post is exactly the set of cells an independent exact LP says are met, and every
//     out pair has an LP-witnessed cell outside K.
TEST_P(RandomSystems, PostIsSoundAndExact) {
  const int seed = GetParam();
  std::mt19937 rng(seed);
  const std::size_t n = 1 + seed % 3;
  const Spec spec = RandomSpec(rng, n);
  const Abstraction a = BuildAbstraction(spec);
  const Grid& grid = a.grid();
  const std::uint32_t stride = n == 3 ? 7 : 1;  // 3-D: every 7th cell keeps the exact LPs affordable
  for (std::uint32_t c = 0; c < grid.size(); c += stride) {
    const CellIndex cell = grid.Index(c);
    for (std::uint32_t u = 0; u < a.input_count(); ++u) {
      const std::uint64_t p = a.Pair(c, u);
      const auto post = a.successors(p);
      bool sampled_outside = false;
      for (const RationalVector& x : CellSamples(spec, cell))
        for (const RationalVector& w : DisturbanceSamples(spec)) {
          const CellIndex t = ExactCell(spec, Image(spec, x, u, w));
          if (!grid.Contains(t)) {
            sampled_outside = true;
            ASSERT_TRUE(a.out(p)) << "seed " << seed << ": a sampled state leaves K but the pair is not out";
            continue;
          }
          if (!a.out(p))
            ASSERT_TRUE(std::binary_search(post.begin(), post.end(), grid.Id(t)))
                << "seed " << seed << ": sampled successor missing from Post";
        }
      bool lp_outside = false;
      for (const CellIndex& t : HullCells(spec, cell, u)) {
        const bool met = LpMeets(spec, cell, u, t);
        if (!grid.Contains(t)) {
          lp_outside = lp_outside || met;
          continue;
        }
        if (!a.out(p))
          ASSERT_EQ(met, std::binary_search(post.begin(), post.end(), grid.Id(t))) << "seed " << seed;
      }
      ASSERT_EQ(a.out(p), lp_outside) << "seed " << seed;
      if (sampled_outside) ASSERT_TRUE(lp_outside);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, RandomSystems, ::testing::Range(0, 24));

// Wider exact arithmetic (int128, GMP) decides exactly as the int64 fast path does.
TEST(Abstraction, AllArithmeticsAgree) {
  std::mt19937 rng(99);
  for (int trial = 0; trial < 9; ++trial) {
    const Spec spec = RandomSpec(rng, 1 + trial % 3);
    const Abstraction fast = BuildAbstraction(spec);
    ASSERT_EQ(fast.arithmetic(), Arithmetic::kInt64);
    for (Arithmetic wide : {Arithmetic::kInt128, Arithmetic::kGmp}) {
      AbstractionOptions options;
      options.arithmetic = wide;
      const Abstraction slow = BuildAbstraction(spec, options);
      ASSERT_EQ(slow.arithmetic(), wide);
      ASSERT_EQ(fast.pair_count(), slow.pair_count());
      for (std::uint64_t p = 0; p < fast.pair_count(); ++p) {
        ASSERT_EQ(fast.out(p), slow.out(p));
        ASSERT_TRUE(std::ranges::equal(fast.successors(p), slow.successors(p)));
      }
    }
  }
}

// Coefficients with huge denominators push the magnitude bound past 2^61 and 2^124: the int128
// and GMP kernels take over, and Post must still equal the exact LP's answer for every cell.
TEST(Abstraction, HugeDenominatorsSwitchToWideArithmeticAndStayExact) {
  for (const auto& [exponent, expected] :
       std::vector<std::pair<int, Arithmetic>>{{62, Arithmetic::kInt128}, {130, Arithmetic::kGmp}}) {
    SCOPED_TRACE(exponent);
    const Integer power = Integer(1) << exponent;
    Spec spec;
    Rational a(power + 1, power);  // 1 + 2^-exponent: images overhang a face by a hair
    a.canonicalize();
    spec.A = {{a, Rational(1, 2)}, {Rational(0), Rational(-1)}};
    spec.B = {{0}, {1}};
    spec.inputs = {{Rational(0)}, {Rational(1, 2)}, {Rational(-1, 3)}};
    spec.step = {Rational(1, 2), Rational(1, 2)};
    spec.offset = {Rational(0), Rational(0)};
    spec.K = Box{{Rational(-9, 4), Rational(-9, 4)}, {Rational(9, 4), Rational(9, 4)}};
    spec.H = spec.K;
    spec.J = spec.K;
    const Abstraction a_wide = BuildAbstraction(spec);
    ASSERT_EQ(a_wide.arithmetic(), expected);
    const Grid& grid = a_wide.grid();
    for (std::uint32_t c = 0; c < grid.size(); ++c)
      for (std::uint32_t u = 0; u < a_wide.input_count(); ++u) {
        const std::uint64_t p = a_wide.Pair(c, u);
        bool lp_outside = false;
        for (const CellIndex& t : HullCells(spec, grid.Index(c), u)) {
          const bool met = LpMeets(spec, grid.Index(c), u, t);
          if (!grid.Contains(t)) {
            lp_outside = lp_outside || met;
          } else if (!a_wide.out(p)) {
            const auto post = a_wide.successors(p);
            ASSERT_EQ(met, std::binary_search(post.begin(), post.end(), grid.Id(t)));
          }
        }
        ASSERT_EQ(a_wide.out(p), lp_outside);
      }
  }
}

}  // namespace
}  // namespace qsc::synth
