#include "qsc/synth/games/fixpoint.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "qsc/synth/pipeline/synthesis.hpp"
#include "random_abstraction.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

using testing::RefBasin;
using testing::RefInvariant;
using testing::RefRanks;
using testing::ToRef;

Spec Canon() { return ReadSpec(QSC_SOURCE_DIR "/specs/canon_unstable.json"); }

std::size_t Count(const CellSet& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), 1)); }

TEST(Fixpoint, CanonicalExampleInvariantIsAllOfH) {
  const Spec spec = Canon();
  const Abstraction a = BuildAbstraction(spec);
  const CellSet h = CellsOf(a.grid(), InnerCells(spec.H, spec.step, spec.offset));
  const FixpointResult r = Solve(a, h, Objective::kPracticalStability);
  EXPECT_EQ(Count(h), 49u);
  EXPECT_EQ(r.invariant, h);  // h* = (μ + Δ‖a‖₁)/2 = 0.875 is tight
  EXPECT_EQ(Count(r.basin), 265u);
}

// Closed cells (an image touching a face counts) in the canonical example, by a separating-axis
// test with non-strict comparisons: the invariant set collapses to nothing.
TEST(Fixpoint, ClosedCellsWouldLoseTheInvariantSet) {
  const Spec spec = Canon();
  const Grid grid(InnerCells(spec.K, spec.step, spec.offset));
  const auto& A = spec.A;
  const Rational half = spec.step[0] / 2;  // both axes
  // Normals of the parallelogram A·cell ⊕ cell: the axes and the perpendiculars of A's columns.
  const std::vector<std::array<Rational, 2>> normals = {
      {1, 0}, {0, 1}, {A[1][0], -A[0][0]}, {A[1][1], -A[0][1]}};
  auto closed_meets = [&](const CellIndex& k, std::size_t u, const CellIndex& j) {
    Rational d[2];
    for (int i = 0; i < 2; ++i)
      d[i] = A[i][0] * spec.step[0] * k[0] + A[i][1] * spec.step[1] * k[1] + spec.B[i][0] * spec.inputs[u][0] -
             spec.step[i] * j[i];
    for (const auto& c : normals) {
      const Rational proj = c[0] * d[0] + c[1] * d[1];
      Rational radius = 0;
      for (int g = 0; g < 2; ++g) radius += abs(c[0] * A[0][g] + c[1] * A[1][g]) * half + abs(c[g]) * half;
      if (abs(proj) > radius) return false;
    }
    return true;
  };
  std::vector<std::vector<std::uint32_t>> successors;
  std::vector<std::uint8_t> out;
  for (std::uint32_t c = 0; c < grid.size(); ++c)
    for (std::size_t u = 0; u < spec.inputs.size(); ++u) {
      const CellIndex k = grid.Index(c);
      std::vector<std::uint32_t> list;
      bool leaves = false;
      // The image spans at most ±1 cell (axis 0) and ±3 cells (axis 1) around its centre.
      std::int64_t centre[2];
      for (int i = 0; i < 2; ++i)
        centre[i] = Floor((A[i][0] * spec.step[0] * k[0] + A[i][1] * spec.step[1] * k[1] +
                           spec.B[i][0] * spec.inputs[u][0]) / spec.step[i]).get_si();
      for (std::int64_t j0 = centre[0] - 3; j0 <= centre[0] + 3; ++j0)
        for (std::int64_t j1 = centre[1] - 5; j1 <= centre[1] + 5; ++j1) {
          if (!closed_meets(k, u, {j0, j1})) continue;
          if (grid.Contains({j0, j1})) {
            list.push_back(grid.Id({j0, j1}));
          } else {
            leaves = true;
          }
        }
      if (leaves) list.clear();
      successors.push_back(list);
      out.push_back(leaves);
    }
  const Abstraction closed = Abstraction::FromSuccessors(grid, static_cast<std::uint32_t>(spec.inputs.size()),
                                                         successors, out);
  EXPECT_GT(closed.transition_count(), 0u);
  const CellSet h = CellsOf(grid, InnerCells(spec.H, spec.step, spec.offset));
  const auto invariant = RefInvariant(closed, ToRef(h));
  EXPECT_EQ(std::count(invariant.begin(), invariant.end(), true), 0);
  EXPECT_EQ(Count(Solve(BuildAbstraction(spec), h, Objective::kInvariance).invariant), 49u);
}

void ExpectMatchesReference(const Abstraction& a, const CellSet& h, const std::string& what) {
  const auto ref_inv = RefInvariant(a, ToRef(h));
  for (Objective objective : {Objective::kPracticalStability, Objective::kInvariance, Objective::kReach}) {
    const FixpointResult r = Solve(a, h, objective);
    ASSERT_EQ(ToRef(r.invariant), ref_inv) << what;
    ASSERT_EQ(ToRef(r.basin), RefBasin(a, ToRef(h), objective)) << what << " " << ObjectiveName(objective);
    const auto ranks = RefRanks(a, objective == Objective::kReach ? ToRef(h) : ref_inv);
    for (std::uint32_t c = 0; c < a.cell_count(); ++c) {
      if (objective == Objective::kInvariance) {
        ASSERT_EQ(r.rank[c] == 0, ref_inv[c] != 0);
        continue;
      }
      const std::uint32_t expected = ranks[c] < 0 ? kUnreached : static_cast<std::uint32_t>(ranks[c]);
      ASSERT_EQ(r.rank[c], expected) << what << " cell " << c;
    }
  }
}

TEST(Fixpoint, MatchesReferenceOnRandomGames) {
  std::mt19937 rng(2024);
  int basin_beyond_attractor = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const testing::RandomGame game = testing::MakeRandomGame(rng);
    ExpectMatchesReference(game.abstraction, game.h, "game " + std::to_string(trial));
    const FixpointResult r = Solve(game.abstraction, game.h, Objective::kPracticalStability);
    for (std::uint32_t c = 0; c < game.abstraction.cell_count(); ++c)
      basin_beyond_attractor += r.basin[c] && r.rank[c] == kUnreached;
  }
  // The random games must exercise the case where the basin is larger than Attr(Inv).
  EXPECT_GT(basin_beyond_attractor, 0);
}

TEST(Fixpoint, MatchesReferenceOnRandomSystems) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 30; ++trial) {
    const Spec spec = testing::RandomSpec(rng, 1 + trial % 3);
    const Abstraction a = BuildAbstraction(spec);
    ExpectMatchesReference(a, CellsOf(a.grid(), InnerCells(spec.H, spec.step, spec.offset)),
                           "system " + std::to_string(trial));
  }
}

// P1's dynamics on a coarser grid (45 369 cells): attractor levels of thousands of cells take
// the two-thread path. One thread, two threads and the explicit lists must agree exactly, and so
// must the controllers chosen from them.
TEST(Fixpoint, ThreadsAndStoragesGiveTheSameFixedPoints) {
  Spec spec = ReadSpec(QSC_SOURCE_DIR "/specs/bench/P1.json");
  spec.step = {Rational(1, 50), Rational(1, 50)};
  spec.K = Box{{Rational(-213, 100), Rational(-213, 100)}, {Rational(213, 100), Rational(213, 100)}};
  spec.H = Box{{Rational(-89, 100), Rational(-89, 100)}, {Rational(89, 100), Rational(89, 100)}};
  AbstractionOptions one, two, explicit_lists;
  one.threads = 1;
  two.threads = 2;
  explicit_lists.threads = 2;  // the explicit lists filtered by input range
  explicit_lists.storage = Storage::kExplicit;
  const Abstraction a1 = BuildAbstraction(spec, one), a2 = BuildAbstraction(spec, two),
                    ae = BuildAbstraction(spec, explicit_lists);
  ASSERT_TRUE(a2.patterned());
  ASSERT_EQ(a2.threads(), 2u);
  const CellSet h = CellsOf(a1.grid(), InnerCells(spec.H, spec.step, spec.offset));
  const FixpointResult r1 = Solve(a1, h, spec.objective), r2 = Solve(a2, h, spec.objective),
                       re = Solve(ae, h, spec.objective);
  std::map<std::uint32_t, std::size_t> level_sizes;  // cells per rank = attractor level
  for (std::uint32_t rank : r1.rank) ++level_sizes[rank];
  EXPECT_TRUE(std::any_of(level_sizes.begin(), level_sizes.end(), [](const auto& level) {
    return level.first != 0 && level.first != kUnreached && level.second >= kParallelLevelCells;
  })) << "no level large enough for the two-thread path";
  EXPECT_EQ(r1.invariant, r2.invariant);
  EXPECT_EQ(r1.basin, r2.basin);
  EXPECT_EQ(r1.rank, r2.rank);
  EXPECT_EQ(r1.layer, r2.layer);
  EXPECT_EQ(r1.rank, re.rank);
  EXPECT_EQ(r1.basin, re.basin);
  const std::vector<std::uint32_t> preference = InputPreference(spec);
  const ControllerChoice c1 = ChooseController(a1, r1, h, spec.objective, preference),
                         c2 = ChooseController(a2, r2, h, spec.objective, preference),
                         ce = ChooseController(ae, re, h, spec.objective, preference);
  EXPECT_EQ(c1.input, c2.input);
  EXPECT_EQ(c1.steps, c2.steps);
  EXPECT_EQ(c1.input, ce.input);
}

// Each pass of Solve reports counts up to its total: every cell checked once by the invariant,
// twice by each later round, and as many cells ranked as end with a finite rank.
TEST(Fixpoint, ProgressCountsEachPassToItsEnd) {
  Spec spec = ReadSpec(QSC_SOURCE_DIR "/specs/bench/P1.json");
  spec.step = {Rational(1, 50), Rational(1, 50)};
  spec.K = Box{{Rational(-213, 100), Rational(-213, 100)}, {Rational(213, 100), Rational(213, 100)}};
  spec.H = Box{{Rational(-89, 100), Rational(-89, 100)}, {Rational(89, 100), Rational(89, 100)}};
  ASSERT_EQ(spec.objective, Objective::kPracticalStability);
  AbstractionOptions two;
  two.threads = 2;
  const Abstraction a = BuildAbstraction(spec, two);
  const CellSet h = CellsOf(a.grid(), InnerCells(spec.H, spec.step, spec.offset));
  std::mutex mutex;
  std::vector<std::string> passes;  // in the order they first report
  std::map<std::string, std::vector<std::uint64_t>> counts;
  std::map<std::string, std::pair<std::string, std::uint64_t>> unit_and_total;
  const FixpointResult reported = Solve(a, h, spec.objective, [&](std::string_view pass, std::string_view unit,
                                                                   std::uint64_t done, std::uint64_t total) {
    std::lock_guard lock(mutex);
    const std::string name(pass);
    if (counts.count(name) == 0) passes.push_back(name);
    counts[name].push_back(done);
    unit_and_total[name] = {std::string(unit), total};
  });
  const FixpointResult silent = Solve(a, h, spec.objective);
  EXPECT_EQ(reported.basin, silent.basin);
  EXPECT_EQ(reported.rank, silent.rank);

  const std::uint64_t cells = a.cell_count();
  const std::uint64_t ranked = static_cast<std::uint64_t>(
      std::count_if(silent.rank.begin(), silent.rank.end(), [](std::uint32_t r) { return r != kUnreached; }));
  ASSERT_GE(silent.outer_iterations, 2u);
  std::vector<std::string> expected = {"invariant", "attractor"};
  std::map<std::string, std::pair<std::string, std::uint64_t>> expected_unit_and_total = {
      {"invariant", {"checked", cells}}, {"attractor", {"ranked", cells}}};
  for (std::uint32_t round = 2; round <= silent.outer_iterations; ++round) {
    expected.push_back("round " + std::to_string(round));
    expected_unit_and_total[expected.back()] = {"checked", 2 * cells};
  }
  EXPECT_EQ(passes, expected);
  EXPECT_EQ(unit_and_total, expected_unit_and_total);
  for (auto& [pass, done] : counts) {
    std::sort(done.begin(), done.end());
    EXPECT_EQ(std::adjacent_find(done.begin() + 1, done.end()), done.end()) << pass << ": a count repeated";
    EXPECT_EQ(done.front(), 0u) << pass;
    EXPECT_EQ(done.back(), pass == "attractor" ? ranked : unit_and_total[pass].second) << pass;
  }
}

// A callback may stop Solve by throwing (Python's timeout and Ctrl-C do): from a worker thread too,
// where an exception that escaped would end the process.
TEST(Fixpoint, AProgressCallbackThatThrowsStopsSolveWithItsException) {
  Spec spec = ReadSpec(QSC_SOURCE_DIR "/specs/bench/P1.json");
  spec.step = {Rational(1, 50), Rational(1, 50)};
  spec.K = Box{{Rational(-213, 100), Rational(-213, 100)}, {Rational(213, 100), Rational(213, 100)}};
  spec.H = Box{{Rational(-89, 100), Rational(-89, 100)}, {Rational(89, 100), Rational(89, 100)}};
  AbstractionOptions two;
  two.threads = 2;
  const Abstraction a = BuildAbstraction(spec, two);
  ASSERT_EQ(a.threads(), 2u);
  const CellSet h = CellsOf(a.grid(), InnerCells(spec.H, spec.step, spec.offset));
  struct Stop {};
  const std::thread::id caller = std::this_thread::get_id();
  std::atomic<int> from_workers{0};
  EXPECT_THROW(Solve(a, h, spec.objective,
                     [&](std::string_view, std::string_view, std::uint64_t, std::uint64_t) {
                       if (std::this_thread::get_id() == caller) return;
                       ++from_workers;
                       throw Stop{};
                     }),
               Stop);
  EXPECT_GE(from_workers.load(), 1);
  int calls = 0;
  EXPECT_THROW(Solve(a, h, spec.objective,
                     [&](std::string_view pass, std::string_view, std::uint64_t, std::uint64_t) {
                       if (pass == "attractor" && ++calls == 3) throw Stop{};
                     }),
               Stop);
}

TEST(Fixpoint, PredecessorsInvertSuccessors) {
  std::mt19937 rng(3);
  const testing::RandomGame game = testing::MakeRandomGame(rng);
  const Abstraction& a = game.abstraction;
  std::uint64_t total = 0;
  for (std::uint32_t c = 0; c < a.cell_count(); ++c)
    a.ForEachPredecessor(c, [&](std::uint32_t from, std::uint32_t u) {
      const auto succ = a.successors(a.Pair(from, u));
      EXPECT_TRUE(std::find(succ.begin(), succ.end(), c) != succ.end());
      ++total;
    });
  EXPECT_EQ(total, a.transition_count());
}

}  // namespace
}  // namespace qsc::synth
