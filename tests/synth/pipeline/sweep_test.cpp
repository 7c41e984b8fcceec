#include "qsc/synth/pipeline/sweep.hpp"

#include <gtest/gtest.h>

#include "qsc/synth/pipeline/synthesis.hpp"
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

// Per memory, whether the spec (its J) is realizable with H = H_h is what a separate synthesis
// with that H and memory says; memory_coarse_velocity needs memory 2 and h = 1.
TEST(Sweep, MemoriesMatchSeparateSynthesesPerH) {
  const Spec spec = ReadSpec(QSC_SOURCE_DIR "/specs/memory_coarse_velocity.json");
  const std::vector<Rational> hs = ParseRange("1/2:3/2:1/4");
  const SweepResult r = Sweep(spec, hs, {}, {}, {1, 2});
  ASSERT_EQ(r.memories.size(), 2u);
  for (const MemorySweep& m : r.memories) {
    ASSERT_EQ(m.realizable.size(), hs.size());
    for (std::size_t i = 0; i < hs.size(); ++i) {
      Spec one = spec;
      one.H = Box{RationalVector(2, -hs[i]), RationalVector(2, hs[i])};
      SynthesisOptions options = testing::WithoutCertificate();
      options.memory = m.memory;
      EXPECT_EQ(m.realizable[i], Synthesize(one, options).realizable) << "memory " << m.memory << " h " << ToString(hs[i]);
    }
  }
  EXPECT_EQ(r.memories[0].memory, 1u);
  EXPECT_FALSE(r.memories[0].smallest_realizable_h.has_value());
  EXPECT_EQ(r.memories[1].smallest_realizable_h, Rational(1));
  EXPECT_EQ(r.memories[1].nodes, BuildWindowAbstraction(spec, 2).node_count());
  const std::string json = SweepJson(spec, r), svg = SweepSvg(spec, r);
  EXPECT_NE(json.find("\"smallest_realizable_h\""), std::string::npos);
  EXPECT_NE(svg.find("memory 2: smallest h realizable with the spec's J, h = 1 (vertical line)<"), std::string::npos) << svg;
  EXPECT_NE(svg.find("memory 1: not realizable for any h in the range"), std::string::npos);
  // Without memories the output has no memory block.
  const SweepResult plain = Sweep(spec, hs, {});
  EXPECT_TRUE(plain.memories.empty());
  EXPECT_EQ(SweepJson(spec, plain).find("\"memory\""), std::string::npos);
  EXPECT_EQ(SweepSvg(spec, plain).find("memory 1"), std::string::npos);
}

TEST(Sweep, RefusesHOutsideK) {
  EXPECT_THROW(Sweep(Canon(), {Rational(3)}, {}), std::invalid_argument);
}

TEST(Sweep, RefusesMemoriesOutsideOneToTheLimit) {
  EXPECT_THROW(Sweep(Canon(), {Rational(1)}, {}, {}, {0}), std::invalid_argument);
  EXPECT_THROW(Sweep(Canon(), {Rational(1)}, {}, {}, {1, kMaxMemory + 1}), std::invalid_argument);
}

}  // namespace
}  // namespace qsc::synth
