#include "qsc/synth/sweep.hpp"

#include <gtest/gtest.h>

#include "qsc/synth/synthesis.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

Spec Canon() { return ReadSpec(QSC_SOURCE_DIR "/specs/canon_unstable.json"); }

TEST(ParseRange, ReadsExactRanges) {
  const auto v = ParseRange("0.125:0.5:1/8");
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v.front(), Rational(1, 8));
  EXPECT_EQ(v.back(), Rational(1, 2));
  EXPECT_THROW(ParseRange("1:0:1"), std::invalid_argument);
  EXPECT_THROW(ParseRange("0:1:0"), std::invalid_argument);
  EXPECT_THROW(ParseRange("0:1"), std::invalid_argument);
  EXPECT_THROW(ParseRange("0:1e9:1e-9"), std::invalid_argument);
}

TEST(Sweep, SmallestInvariantHypercubeIsHStarOnTheCanonicalExample) {
  const Spec spec = Canon();
  const SweepResult r = Sweep(spec, ParseRange("1/8:2:1/8"), {});
  ASSERT_TRUE(r.smallest_invariant_h.has_value());
  EXPECT_EQ(*r.smallest_invariant_h, Rational(7, 8));
  EXPECT_EQ(*r.theory.h_star, Rational(7, 8));
}

// Re-solving one abstraction gives what a fresh synthesis with that H gives.
TEST(Sweep, MatchesIndependentSynthesesPerH) {
  const Spec spec = Canon();
  const std::vector<Rational> hs = {Rational(7, 8), Rational(5, 4), Rational(15, 8)};
  const SweepResult r = Sweep(spec, hs, {Rational(1), Rational(3, 2), Rational(2)});
  ASSERT_EQ(r.rows.size(), hs.size());
  for (std::size_t i = 0; i < hs.size(); ++i) {
    Spec one = spec;
    one.H = Box{RationalVector(2, -hs[i]), RationalVector(2, hs[i])};
    const SynthesisResult s = Synthesize(one, testing::WithoutCertificate());
    std::uint64_t invariant = 0, basin = 0;
    for (std::uint32_t c = 0; c < s.abstraction.cell_count(); ++c) {
      invariant += s.fixpoint.invariant[c];
      basin += s.fixpoint.basin[c];
    }
    EXPECT_EQ(r.rows[i].invariant_cells, invariant);
    EXPECT_EQ(r.rows[i].basin_cells, basin);
    for (const Rational& j : {Rational(1), Rational(3, 2), Rational(2)}) {
      one.J = Box{RationalVector(2, -j), RationalVector(2, j)};
      const bool covered = Synthesize(one, testing::WithoutCertificate()).realizable;
      EXPECT_EQ(covered, r.rows[i].largest_j && *r.rows[i].largest_j >= j) << ToString(hs[i]) << " " << ToString(j);
    }
  }
  EXPECT_NE(SweepSvg(spec, r).find("<svg"), std::string::npos);
  EXPECT_NE(SweepJson(spec, r).find("\"smallest_invariant_h\""), std::string::npos);
}

TEST(Sweep, RefusesHOutsideK) {
  EXPECT_THROW(Sweep(Canon(), {Rational(3)}, {}), std::invalid_argument);
}

}  // namespace
}  // namespace qsc::synth
