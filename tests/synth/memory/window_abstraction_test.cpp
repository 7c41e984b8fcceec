#include "qsc/synth/memory/window_abstraction.hpp"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <set>

#include "qsc/synth/memory/window_patterns.hpp"

#include "memory_reference.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

// The engine's node graph against the independent reference over windows: every reference
// window is the node of its key, with the same Safe flag, out pairs and successors (as keys);
// every node is the key of some reference window.
void ExpectSameAsReference(const Spec& spec, unsigned memory) {
  const WindowAbstraction w = BuildWindowAbstraction(spec, memory);
  const testing::MemoryReference ref = testing::ReferenceMemory(spec, memory);
  std::map<std::vector<Rational>, std::uint32_t> node_of;
  for (std::uint32_t v = 0; v < w.node_count(); ++v) {
    const Window window = w.WindowOf(v);
    ASSERT_TRUE(ref.windows.contains(window)) << "memory " << memory << ": node " << v << " is not a reference window";
    ASSERT_TRUE(node_of.emplace(testing::TranslationKey(spec, window), v).second) << "memory " << memory << ": two nodes of one key";
    EXPECT_EQ(w.CurrentCell(v), CellIndex(window.end() - static_cast<std::ptrdiff_t>(spec.n()), window.end()));
  }
  for (const auto& [window, facts] : ref.windows) {
    const auto it = node_of.find(testing::TranslationKey(spec, window));
    ASSERT_NE(it, node_of.end()) << "memory " << memory << ": a reference window has no node";
    const std::uint32_t v = it->second;
    EXPECT_EQ(w.safe[v] != 0, facts.safe) << "memory " << memory << " node " << v;
    for (std::uint32_t u = 0; u < w.graph.input_count(); ++u) {
      const auto pair = w.graph.Pair(v, u);
      const auto listed = ref.successors.find({window, u});
      ASSERT_EQ(w.graph.out(pair), listed == ref.successors.end()) << "memory " << memory << " node " << v << " u " << u;
      if (listed == ref.successors.end()) continue;
      std::set<std::uint32_t> expected;
      for (const Window& s : listed->second) {
        const auto t = node_of.find(testing::TranslationKey(spec, s));
        ASSERT_NE(t, node_of.end()) << "memory " << memory << ": a reference successor has no node";
        expected.insert(t->second);
      }
      const std::vector<std::uint32_t> mine = w.graph.successors(pair);
      EXPECT_EQ(std::set<std::uint32_t>(mine.begin(), mine.end()), expected) << "memory " << memory << " node " << v << " u " << u;
    }
  }
}

// memory_scalar at memory 2: x+ = 2x + u, unit cells centred on the integers, u in steps of 1/2.
// A window (c0, u, c1) has offset d = c1 − 2c0 − u; cell(c1) meets [2c0 + u − 1, 2c0 + u + 1)
// exactly for d in {−1, −1/2, 0, 1/2, 1}: five classes beside the start class. The 80 windows
// of the count become fewer nodes, with the same answers.
TEST(WindowAbstraction, MemoryScalarWindowsFallIntoSixClasses) {
  const Spec spec = ReadSpec(QSC_SOURCE_DIR "/specs/memory_scalar.json");
  const WindowAbstraction one = BuildWindowAbstraction(spec, 1);
  EXPECT_EQ(one.class_count(), 1u);
  EXPECT_EQ(one.node_count(), 5u);
  const WindowAbstraction two = BuildWindowAbstraction(spec, 2);
  EXPECT_EQ(two.class_count(), 6u);
  EXPECT_LT(two.node_count(), 80u);
  ExpectSameAsReference(spec, 2);
  ExpectSameAsReference(spec, 3);
}

// x+ = 10^6 x + u (or x+ = 2x + u + w, |w| <= 10^6) on memory_scalar's five unit cells: the image
// of a cell is 10^6 cells wide, so every pair leaves K and no start node has a successor; the
// engine finds this without enumerating the cells of the image (as the memoryless path does).
TEST(WindowAbstraction, AnImageWiderThanKLeavesIt) {
  for (const bool disturbed : {false, true}) {
    SCOPED_TRACE(disturbed ? "W = [-10^6, 10^6]" : "A = 10^6");
    Spec spec = ReadSpec(QSC_SOURCE_DIR "/specs/memory_scalar.json");
    if (disturbed) {
      spec.disturbance = Box{{Rational(-1000000)}, {Rational(1000000)}};
    } else {
      spec.A = {{Rational(1000000)}};
    }
    const WindowAbstraction w = BuildWindowAbstraction(spec, 2);
    EXPECT_EQ(w.node_count(), 5u);
    for (std::uint32_t v = 0; v < w.node_count(); ++v)
      for (std::uint32_t u = 0; u < w.graph.input_count(); ++u) EXPECT_TRUE(w.graph.out(w.graph.Pair(v, u))) << v << " " << u;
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

// A plane sampled in full precision, as scipy's cont2discrete gives them: A near an expansion
// with a rotation, B, and W (or none) drawn as doubles, each taken as its exact binary value, so
// that nearly every window is a class of its own (as with specs/sampled/).
Spec GenericPlanarSpec(std::mt19937& rng, std::size_t inputs, int half_cells) {
  std::uniform_real_distribution<double> unit(-1, 1);
  std::bernoulli_distribution coin(0.5);
  Spec spec;
  spec.name = "generic";
  spec.A = {{Rational(1.05 + 0.05 * unit(rng)), Rational(0.1 * unit(rng))}, {Rational(0.4 * unit(rng)), Rational(1.0 + 0.1 * unit(rng))}};
  spec.B = {{Rational(0.01 * unit(rng))}, {Rational(0.2 + 0.05 * unit(rng))}};
  for (std::size_t k = 0; k < inputs; ++k) spec.inputs.push_back({Rational(static_cast<long>(k) - static_cast<long>(inputs / 2), 4)});
  if (coin(rng)) {
    const double w0 = 0.004 * (1 + unit(rng)), w1 = 0.01 * (1 + unit(rng));
    spec.disturbance = Box{{Rational(-w0), Rational(-w1)}, {Rational(w0), Rational(w1)}};
  }
  spec.step = {Rational(1, 10), Rational(1, 10)};
  spec.offset = {Rational(0), Rational(0)};
  const Rational k(2 * half_cells + 1, 20);
  spec.K = Box{{-k, -k}, {k, k}};
  spec.H = Box{{Rational(-3, 20), Rational(-3, 20)}, {Rational(3, 20), Rational(3, 20)}};
  spec.J = spec.H;
  return spec;
}

void ExpectSameAbstraction(const WindowAbstraction& a, const WindowAbstraction& b) {
  ASSERT_EQ(a.node_count(), b.node_count());
  EXPECT_EQ(a.cell, b.cell);
  EXPECT_EQ(a.window_class, b.window_class);
  EXPECT_EQ(a.parent, b.parent);
  EXPECT_EQ(a.parent_input, b.parent_input);
  EXPECT_EQ(a.class_length, b.class_length);
  EXPECT_EQ(a.safe, b.safe);
  for (std::uint32_t v = 0; v < a.node_count(); ++v)
    for (std::uint32_t u = 0; u < a.graph.input_count(); ++u) {
      ASSERT_EQ(a.graph.out(a.graph.Pair(v, u)), b.graph.out(b.graph.Pair(v, u))) << "node " << v << " u " << u;
      ASSERT_EQ(a.graph.successors(a.graph.Pair(v, u)), b.graph.successors(b.graph.Pair(v, u))) << "node " << v << " u " << u;
    }
}

// The interval filter decides most patterns of generic planar data, and the abstraction is the
// exact path's to the last node and successor, at memory 2 and 3 (where windows of 2 cells are
// filtered and longer ones exact), with and without disturbance. On the larger planes, past the
// first few hundred patterns, they are made from geometry computed ahead on a second thread.
TEST(WindowAbstraction, FilteredGeometryGivesTheExactAbstractionOnGenericData) {
  std::mt19937 rng(2612);
  for (int trial = 0; trial < 4; ++trial) {
    const bool long_windows = trial == 3;  // the exact path at memory 3 is slow: smaller
    const Spec spec = GenericPlanarSpec(rng, long_windows ? 3 : 5, long_windows ? 2 : 3);
    SCOPED_TRACE("trial " + std::to_string(trial) + (spec.disturbance ? " with W" : " without W"));
    for (unsigned memory = 2; memory <= (long_windows ? 3u : 2u); ++memory) {
      SCOPED_TRACE("memory " + std::to_string(memory));
      const WindowAbstraction filtered = BuildWindowAbstraction(spec, memory);
      const WindowAbstraction exact =
          BuildWindowAbstraction(spec, memory, kDenseNodeIndexBudget, 0, {}, WindowGeometry::kExact);
      EXPECT_EQ(exact.filtered_patterns, 0u);
      if (memory == 2) EXPECT_GT(filtered.filtered_patterns, filtered.patterns * 9 / 10);
      if (memory == 2 && !long_windows) EXPECT_GT(filtered.ahead_patterns, 0u);
      if (memory == 3) EXPECT_GT(filtered.filtered_patterns, 0u);
      ExpectSameAbstraction(filtered, exact);
    }
  }
}

// The same filtered path against the independent LP reference, on a small generic plane.
TEST(WindowAbstraction, FilteredGeometryAgreesWithTheReferenceOnGenericData) {
  std::mt19937 rng(1226);
  for (int trial = 0; trial < 2; ++trial) {
    const Spec spec = GenericPlanarSpec(rng, 3, 3);
    SCOPED_TRACE("trial " + std::to_string(trial));
    ASSERT_GT(BuildWindowAbstraction(spec, 2).filtered_patterns, 0u);
    ExpectSameAsReference(spec, 2);
  }
}

// With generic data no pattern is used twice, and after the first few hundred they are no longer
// kept; one asked for again is computed again, the same as when it was kept.
TEST(WindowPatterns, APatternNotKeptIsComputedAgainTheSame) {
  std::mt19937 rng(77);
  const Spec spec = GenericPlanarSpec(rng, 3, 9);  // 19 × 19 cells: more start patterns than are judged
  WindowPatterns dropping(spec, 2);
  const Grid& grid = dropping.k_grid();
  std::vector<std::int64_t> floor_a;
  auto start_window = [&](std::uint32_t id) { return [&grid, id] { return Window(grid.Index(id)); }; };
  for (std::uint32_t id = 0; id < grid.size(); ++id) dropping.PatternOf(0, grid.Index(id), floor_a, start_window(id));
  ASSERT_EQ(dropping.pattern_count(), grid.size());
  ASSERT_LT(dropping.kept_pattern_count(), grid.size());
  for (std::uint32_t id = grid.size(); id-- > grid.size() - 40;) {
    WindowPatterns fresh(spec, 2);
    std::vector<std::int64_t> fresh_floor;
    const WindowPattern& expected = fresh.PatternOf(0, grid.Index(id), fresh_floor, start_window(id));
    const WindowPattern& again = dropping.PatternOf(0, grid.Index(id), floor_a, start_window(id));
    EXPECT_EQ(floor_a, fresh_floor);
    EXPECT_EQ(again.lower, expected.lower) << id;
    EXPECT_EQ(again.upper, expected.upper) << id;
    EXPECT_EQ(again.first, expected.first) << id;
    EXPECT_EQ(again.met, expected.met) << id;
    EXPECT_EQ(again.met_class.size(), expected.met_class.size()) << id;
  }
  EXPECT_EQ(dropping.pattern_count(), grid.size());
}

// The node index's open-addressing fallback (budgets 0: never dense; 12 entries: dense for the
// first two classes of 5 cells, then moved over) numbers the nodes exactly as the dense rows do.
TEST(WindowAbstraction, NodeIndexFallbackGivesTheSameGraph) {
  const Spec spec = ReadSpec(QSC_SOURCE_DIR "/specs/memory_scalar.json");
  const WindowAbstraction dense = BuildWindowAbstraction(spec, 3);
  for (const std::uint64_t budget : {std::uint64_t{0}, std::uint64_t{12}}) {
    const WindowAbstraction sparse = BuildWindowAbstraction(spec, 3, budget);
    ASSERT_EQ(sparse.node_count(), dense.node_count()) << budget;
    EXPECT_EQ(sparse.cell, dense.cell);
    EXPECT_EQ(sparse.window_class, dense.window_class);
    EXPECT_EQ(sparse.safe, dense.safe);
    for (std::uint32_t v = 0; v < dense.node_count(); ++v)
      for (std::uint32_t u = 0; u < dense.graph.input_count(); ++u)
        EXPECT_EQ(sparse.graph.successors(sparse.graph.Pair(v, u)), dense.graph.successors(dense.graph.Pair(v, u)));
  }
}

// Memory 1 is the memoryless abstraction: node = cell, the same successors.
TEST(WindowAbstraction, MemoryOneIsTheMemorylessAbstraction) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 8; ++trial) {
    const Spec spec = testing::RandomSpec(rng, 1 + trial % 2);
    const Abstraction cells = BuildAbstraction(spec);
    const WindowAbstraction w = BuildWindowAbstraction(spec, 1);
    ASSERT_EQ(w.node_count(), cells.cell_count());
    EXPECT_EQ(w.class_count(), 1u);
    for (std::uint32_t c = 0; c < cells.cell_count(); ++c) {
      EXPECT_EQ(w.WindowOf(c), cells.grid().Index(c));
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
