#include "qsc/synth/games/controller.hpp"

#include <gtest/gtest.h>

#include "qsc/synth/pipeline/synthesis.hpp"
#include "random_abstraction.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

// Checks a controller on its closed-loop graph, by brute force: closure in the basin, cycles in H
// (reach: no cycle avoiding H), steps equal to the longest closed-loop path into the region the
// loop never leaves, and to the optimal attractor rank of the reference.
void ExpectValidController(const Abstraction& a, const CellSet& h, Objective objective, const std::string& what) {
  const FixpointResult fix = Solve(a, h, objective);
  const ControllerChoice choice = ChooseController(a, fix, h, objective, [&] {
    std::vector<std::uint32_t> order(a.input_count());
    std::iota(order.begin(), order.end(), 0);
    return order;
  }());
  const std::uint32_t n = a.cell_count();
  std::vector<std::vector<std::uint32_t>> next(n);
  for (std::uint32_t c = 0; c < n; ++c) {
    if (!fix.basin[c]) {
      ASSERT_EQ(choice.input[c], kNoInput);
      continue;
    }
    if (choice.input[c] == kNoInput) {
      ASSERT_TRUE(objective == Objective::kReach && h[c]) << what << " cell " << c << " has no input";
      continue;
    }
    const std::uint64_t p = a.Pair(c, static_cast<std::uint32_t>(choice.input[c]));
    ASSERT_FALSE(a.out(p)) << what;
    for (std::uint32_t t : a.successors(p)) {
      ASSERT_TRUE(fix.basin[t]) << what << " cell " << c << " leaves the basin";
      next[c].push_back(t);
    }
  }
  // reachable[c][d]: d reachable from c in one or more steps (for reach: stopping in H).
  std::vector<std::vector<bool>> reachable(n, std::vector<bool>(n, false));
  auto moves = [&](std::uint32_t c) {
    return objective == Objective::kReach && h[c] ? std::vector<std::uint32_t>{} : next[c];
  };
  for (std::uint32_t c = 0; c < n; ++c) {
    std::vector<std::uint32_t> stack = moves(c);
    while (!stack.empty()) {
      const std::uint32_t d = stack.back();
      stack.pop_back();
      if (reachable[c][d]) continue;
      reachable[c][d] = true;
      for (std::uint32_t e : moves(d)) stack.push_back(e);
    }
  }
  for (std::uint32_t c = 0; c < n; ++c) {
    if (!reachable[c][c]) continue;
    ASSERT_TRUE(objective != Objective::kReach) << what << " cell " << c << " on a cycle before reaching H";
    ASSERT_TRUE(h[c]) << what << " cell " << c << " on a cycle outside H";
  }
  // F: H for reach; else the cells of H whose every descendant is in H.
  std::vector<bool> in_f(n);
  for (std::uint32_t c = 0; c < n; ++c) {
    in_f[c] = fix.basin[c] && h[c];
    if (objective != Objective::kReach)
      for (std::uint32_t d = 0; d < n; ++d) in_f[c] = in_f[c] && !(reachable[c][d] && !h[d]);
  }
  std::function<int(std::uint32_t, int)> worst = [&](std::uint32_t c, int depth) -> int {
    if (in_f[c]) return 0;
    if (depth > static_cast<int>(n)) return 1 << 20;  // on or behind a cycle outside F
    int w = 0;
    for (std::uint32_t d : next[c]) w = std::max(w, worst(d, depth + 1));
    return 1 + w;
  };
  const auto optimal = testing::RefRanks(a, objective == Objective::kReach ? testing::ToRef(h)
                                                                             : testing::ToRef(fix.invariant));
  for (std::uint32_t c = 0; c < n; ++c) {
    if (!fix.basin[c]) continue;
    const int w = worst(c, 0);
    if (choice.steps[c] == kUnreached) {
      ASSERT_EQ(objective, Objective::kPracticalStability) << what;
      ASSERT_GE(w, 1 << 20) << what << " cell " << c << " has a bound " << w << " but claims none";
      ASSERT_LT(optimal[c], 0) << what;
    } else {
      ASSERT_EQ(static_cast<int>(choice.steps[c]), w) << what << " cell " << c;
      ASSERT_EQ(static_cast<int>(choice.steps[c]), optimal[c]) << what << " cell " << c << " not optimal";
    }
  }
}

TEST(ChooseController, IsValidOnRandomGames) {
  std::mt19937 rng(77);
  for (int trial = 0; trial < 300; ++trial) {
    const testing::RandomGame game = testing::MakeRandomGame(rng);
    for (Objective o : {Objective::kPracticalStability, Objective::kInvariance, Objective::kReach})
      ExpectValidController(game.abstraction, game.h, o, "game " + std::to_string(trial));
  }
}

TEST(ChooseController, IsValidOnRandomSystems) {
  std::mt19937 rng(8);
  for (int trial = 0; trial < 12; ++trial) {
    const Spec spec = testing::RandomSpec(rng, 1 + trial % 2);
    const Abstraction a = BuildAbstraction(spec);
    const CellSet h = CellsOf(a.grid(), InnerCells(spec.H, spec.step, spec.offset));
    for (Objective o : {Objective::kPracticalStability, Objective::kInvariance, Objective::kReach})
      ExpectValidController(a, h, o, "system " + std::to_string(trial));
  }
}

TEST(InputPreference, SmallestInputsFirst) {
  const Spec spec = ReadSpec(QSC_SOURCE_DIR "/specs/canon_unstable.json");
  const auto order = InputPreference(spec);
  ASSERT_EQ(order.size(), 25u);
  EXPECT_EQ(spec.inputs[order[0]][0], 0);
  EXPECT_EQ(abs(spec.inputs[order[1]][0]), Rational(1, 2));
  EXPECT_EQ(abs(spec.inputs[order.back()][0]), 6);
}

TEST(MakeTable, ListsTheBasinWithExactGridAndAlphabet) {
  const Spec spec = ReadSpec(QSC_SOURCE_DIR "/specs/canon_unstable.json");
  const SynthesisResult r = Synthesize(spec, testing::WithoutCertificate());
  EXPECT_EQ(r.table.size(), 265u);
  EXPECT_EQ(r.table.step_exact, (std::vector<std::string>{"1/4", "1/4"}));
  EXPECT_EQ(r.table.inputs_exact.front(), std::vector<std::string>{"-6"});
  for (std::size_t e = 1; e < r.table.size(); ++e)
    EXPECT_TRUE(std::ranges::lexicographical_compare(r.table.cell(e - 1), r.table.cell(e)));
}

}  // namespace
}  // namespace qsc::synth
