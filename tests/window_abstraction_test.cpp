#include "qsc/synth/window_abstraction.hpp"

#include <gtest/gtest.h>

#include <random>

#include "memory_reference.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

// The engine's node graph against the independent reference: the same windows with the same
// successors, out pairs and Safe flags.
void ExpectSameAsReference(const Spec& spec, unsigned memory) {
  const WindowAbstraction w = BuildWindowAbstraction(spec, memory);
  const testing::MemoryReference ref = testing::ReferenceMemory(spec, memory);
  ASSERT_EQ(w.windows.size(), ref.nodes) << "memory " << memory;
  EXPECT_EQ(w.graph.transition_count(), ref.transitions) << "memory " << memory;
  EXPECT_EQ(w.graph.out_pair_count(), ref.out_pairs) << "memory " << memory;
  std::uint64_t safe = 0;
  for (std::uint32_t v = 0; v < w.windows.size(); ++v) {
    const auto it = ref.windows.find(w.windows[v]);
    ASSERT_NE(it, ref.windows.end()) << "memory " << memory << ": node " << v << " is not a reference node";
    EXPECT_EQ(w.safe[v] != 0, it->second.safe) << "memory " << memory << " node " << v;
    safe += w.safe[v];
    for (std::uint32_t u = 0; u < w.graph.input_count(); ++u) {
      const auto pair = w.graph.Pair(v, u);
      const auto listed = ref.successors.find({w.windows[v], u});
      ASSERT_EQ(w.graph.out(pair), listed == ref.successors.end()) << "memory " << memory << " node " << v << " u " << u;
      if (listed == ref.successors.end()) continue;
      std::vector<Window> mine;
      for (std::uint32_t t : w.graph.successors(pair)) mine.push_back(w.windows[t]);
      std::sort(mine.begin(), mine.end());
      EXPECT_EQ(mine, listed->second) << "memory " << memory << " node " << v << " u " << u;
    }
  }
  EXPECT_EQ(safe, ref.safe_nodes);
}

TEST(WindowAbstraction, MemoryScalarMatchesTheIndependentCounts) {
  const Spec spec = ReadSpec(QSC_SOURCE_DIR "/specs/memory_scalar.json");
  const std::uint64_t nodes[] = {5, 80, 943}, transitions[] = {57, 878, 10873}, safe[] = {1, 24, 361};
  for (unsigned memory = 1; memory <= 3; ++memory) {
    const WindowAbstraction w = BuildWindowAbstraction(spec, memory);
    EXPECT_EQ(w.windows.size(), nodes[memory - 1]);
    EXPECT_EQ(w.graph.transition_count(), transitions[memory - 1]);
    EXPECT_EQ(std::count(w.safe.begin(), w.safe.end(), 1), static_cast<std::ptrdiff_t>(safe[memory - 1]));
  }
}

TEST(WindowAbstraction, AgreesWithTheReferenceOnRandomSystems) {
  std::mt19937 rng(2026);
  for (int trial = 0; trial < 7; ++trial) {
    Spec spec = testing::RandomSpec(rng, trial % 3 == 2 ? 2 : 1);  // the LP reference is slow in 2-D
    if (spec.n() == 2) spec.inputs.resize(std::min<std::size_t>(spec.inputs.size(), 3));
    SCOPED_TRACE("trial " + std::to_string(trial));
    for (unsigned memory = 1; memory <= (spec.n() == 1 ? 3u : 2u); ++memory) ExpectSameAsReference(spec, memory);
  }
}

// Memory 1 is the memoryless abstraction: node = cell, the same successors.
TEST(WindowAbstraction, MemoryOneIsTheMemorylessAbstraction) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 8; ++trial) {
    const Spec spec = testing::RandomSpec(rng, 1 + trial % 2);
    const Abstraction cells = BuildAbstraction(spec);
    const WindowAbstraction w = BuildWindowAbstraction(spec, 1);
    ASSERT_EQ(w.windows.size(), cells.cell_count());
    for (std::uint32_t c = 0; c < cells.cell_count(); ++c) {
      EXPECT_EQ(w.windows[c], cells.grid().Index(c));
      EXPECT_EQ(w.safe[c] != 0, InnerCells(spec.H, spec.step, spec.offset).Contains(cells.grid().Index(c)));
      for (std::uint32_t u = 0; u < cells.input_count(); ++u)
        EXPECT_EQ(w.graph.successors(w.graph.Pair(c, u)), cells.successors(cells.Pair(c, u))) << c << " " << u;
    }
  }
}

// A longer memory never loses a start cell: what a shorter window forces, a longer one forces too.
TEST(WindowAbstraction, LongerMemoryKeepsEveryBasinStartCell) {
  std::mt19937 rng(5);
  int grew = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const Spec spec = testing::RandomSpec(rng, 1);
    SynthesisOptions options = testing::WithoutCertificate();
    std::vector<std::uint8_t> previous;
    for (unsigned memory = 1; memory <= 3; ++memory) {
      options.memory = memory;
      const SynthesisResult r = Synthesize(spec, options);
      std::vector<std::uint8_t> start(r.sets.k_cells);
      for (std::uint32_t c = 0; c < start.size(); ++c) start[c] = r.fixpoint.basin[c];  // start nodes come first
      if (!previous.empty()) {
        for (std::size_t c = 0; c < start.size(); ++c) EXPECT_LE(previous[c], start[c]) << "trial " << trial << " cell " << c;
        grew += start != previous;
      }
      previous = start;
    }
  }
  EXPECT_GT(grew, 0);  // memory helps somewhere
}

}  // namespace
}  // namespace qsc::synth
