#include "qsc/synth/distributed/distributed_fixpoint.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <thread>

#include "qsc/synth/pipeline/synthesis.hpp"
#include "random_abstraction.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

using RankSolver = std::function<FixpointResult(const RankAbstraction&, const CellSet& h, RankExchange&)>;
using PartMaker = std::function<RankAbstraction(const SlabPartition&, unsigned rank)>;

// Runs `ranks` threads, each with its RankAbstraction and exchange, and gathers what each found
// on its owned cells by global id (outer_iterations: rank 0's, checked equal on all).
FixpointResult Gathered(const Grid& grid, const CellSet& h, unsigned ranks, const PartMaker& make, const RankSolver& solve) {
  const SlabPartition partition(grid.range(), ranks);
  auto exchanges = InProcessExchanges(ranks);
  FixpointResult all;
  constexpr std::uint32_t kUnwritten = kUnreached - 1;
  all.invariant.assign(grid.size(), 2);
  all.basin.assign(grid.size(), 2);
  all.rank.assign(grid.size(), kUnwritten);
  all.layer.assign(grid.size(), kUnwritten);
  std::vector<std::uint32_t> iterations(ranks);
  std::vector<std::thread> threads;
  for (unsigned r = 0; r < ranks; ++r)
    threads.emplace_back([&, r] {
      const RankAbstraction part = make(partition, r);
      const std::uint32_t cells = part.local().cell_count();
      CellSet h_cells(cells, 0);
      for (std::uint32_t c = 0; c < cells; ++c) h_cells[c] = h[part.GlobalId(c)];
      const FixpointResult mine = solve(part, h_cells, *exchanges[r]);
      iterations[r] = mine.outer_iterations;
      for (std::uint32_t c = 0; c < cells; ++c) {
        if (!part.Owned(c)) continue;  // owned cells are disjoint: no two threads write one entry
        const std::uint64_t id = part.GlobalId(c);
        if (!mine.invariant.empty()) all.invariant[id] = mine.invariant[c];
        if (!mine.basin.empty()) all.basin[id] = mine.basin[c];
        if (!mine.rank.empty()) all.rank[id] = mine.rank[c];
        if (!mine.layer.empty()) all.layer[id] = mine.layer[c];
      }
    });
  for (std::thread& t : threads) t.join();
  for (unsigned r = 1; r < ranks; ++r) EXPECT_EQ(iterations[r], iterations[0]);
  all.outer_iterations = iterations[0];
  return all;
}

// The same for the parts of a spec.
FixpointResult Gathered(const Spec& spec, unsigned ranks, const RankSolver& solve) {
  const Grid grid(InnerCells(spec.K, spec.step, spec.offset));
  return Gathered(grid, CellsOf(grid, InnerCells(spec.H, spec.step, spec.offset)), ranks,
                  [&](const SlabPartition& partition, unsigned r) { return RankAbstraction(spec, partition, r); }, solve);
}

FixpointResult RanksOnly(const RankAbstraction& part, const CellSet& h, RankExchange& exchange) {
  FixpointResult result;
  result.rank = DistributedAttractorRanks(part, h, exchange);
  return result;
}

void ExpectSame(const FixpointResult& distributed, const FixpointResult& single, const std::string& what) {
  EXPECT_EQ(distributed.invariant, single.invariant) << what;
  EXPECT_EQ(distributed.basin, single.basin) << what;
  EXPECT_EQ(distributed.rank, single.rank) << what;
  EXPECT_EQ(distributed.layer, single.layer) << what;
  EXPECT_EQ(distributed.outer_iterations, single.outer_iterations) << what;
}

TEST(DistributedAttractorRanks, EqualTheSingleProcessRanksOnRandomSystems) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 24; ++trial) {
    const Spec spec = testing::RandomSpec(rng, 1 + trial % 3);
    const Abstraction whole = BuildAbstraction(spec);
    const std::vector<std::uint32_t> expected =
        AttractorRanks(whole, CellsOf(whole.grid(), InnerCells(spec.H, spec.step, spec.offset)));
    for (unsigned ranks = 1; ranks <= 4; ++ranks)
      EXPECT_EQ(Gathered(spec, ranks, RanksOnly).rank, expected) << "trial " << trial << ", " << ranks << " ranks";
  }
}

// Every objective: the invariant, basin, ranks, layers and rounds of Solve.
TEST(DistributedSolve, EqualsSolveOnRandomSystems) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 24; ++trial) {
    Spec spec = testing::RandomSpec(rng, 1 + trial % 3);
    spec.objective = static_cast<Objective>(trial % 3);
    if (trial % 4 >= 2 && spec.n() >= 2) testing::LengthenKAlongTheLastAxis(spec);  // split along the last axis
    const Abstraction whole = BuildAbstraction(spec);
    const FixpointResult single = Solve(whole, CellsOf(whole.grid(), InnerCells(spec.H, spec.step, spec.offset)), spec.objective);
    for (unsigned ranks = 1; ranks <= 4; ++ranks)
      ExpectSame(Gathered(spec, ranks,
                          [&](const RankAbstraction& part, const CellSet& h, RankExchange& exchange) {
                            return DistributedSolve(part, h, spec.objective, exchange);
                          }),
                 single, "trial " + std::to_string(trial) + ", " + std::to_string(ranks) + " ranks");
  }
}

FixpointResult DistributedGame(const Abstraction& game, const CellSet& h, unsigned ranks, Objective objective) {
  return Gathered(
      game.grid(), h, ranks, [&](const SlabPartition& partition, unsigned r) { return RankAbstraction::Cut(game, partition, r); },
      [&](const RankAbstraction& part, const CellSet& h_cells, RankExchange& exchange) {
        return DistributedSolve(part, h_cells, objective, exchange);
      });
}

// A chain that needs one outer round per link, crossing every slab boundary. Cell 0 (in H) stays;
// cell 2k - 1 (outside H) goes to 2k - 2; cell 2k (in H) may stay or go to 2k - 1. So 0, 1 are
// Attr(Inv); round 2 adds cell 2 (it stays in H or moves on down), and round j >= 3 adds 2j - 3
// (CPre) and 2j - 2:
// by hand, the basin is the whole chain and Solve takes links + 2 rounds.
TEST(DistributedSolve, EqualsSolveOnAChainOfRounds) {
  constexpr std::uint32_t kLinks = 9, kCells = 2 * kLinks + 1;
  std::vector<std::vector<std::uint32_t>> successors(kCells);
  CellSet h(kCells, 0);
  successors[0] = {0};
  h[0] = 1;
  for (std::uint32_t k = 1; k <= kLinks; ++k) {
    successors[2 * k - 1] = {2 * k - 2};
    successors[2 * k] = {2 * k - 1, 2 * k};
    h[2 * k] = 1;
  }
  const Abstraction game = Abstraction::FromSuccessors(Grid(CellRange{{0}, {kCells - 1}}), 1, successors,
                                                       std::vector<std::uint8_t>(kCells, 0));
  const FixpointResult single = Solve(game, h, Objective::kPracticalStability);
  ASSERT_EQ(single.outer_iterations, kLinks + 2);
  ASSERT_EQ(single.basin, CellSet(kCells, 1));
  for (unsigned ranks = 1; ranks <= 6; ++ranks)
    ExpectSame(DistributedGame(game, h, ranks, Objective::kPracticalStability), single, std::to_string(ranks) + " ranks");
}

// Random games: successors anywhere, so every halo is all of K.
TEST(DistributedSolve, EqualsSolveOnRandomGames) {
  std::mt19937 rng(2024);
  for (int trial = 0; trial < 60; ++trial) {
    const testing::RandomGame game = testing::MakeRandomGame(rng);
    const Objective objective = static_cast<Objective>(trial % 3);
    const FixpointResult single = Solve(game.abstraction, game.h, objective);
    for (unsigned ranks = 2; ranks <= 4; ++ranks)
      ExpectSame(DistributedGame(game.abstraction, game.h, ranks, objective), single,
                 "game " + std::to_string(trial) + ", " + std::to_string(ranks) + " ranks");
  }
}

// More ranks than layers (some own nothing), uneven slabs, and ranks that own no H cell.
TEST(DistributedSolve, HoldsWithEmptyAndUnevenSlabs) {
  const Spec spec = ReadSpec(QSC_SOURCE_DIR "/specs/canon_unstable.json");
  const Abstraction whole = BuildAbstraction(spec);
  const FixpointResult single = Solve(whole, CellsOf(whole.grid(), InnerCells(spec.H, spec.step, spec.offset)), spec.objective);
  const CellRange h = InnerCells(spec.H, spec.step, spec.offset);
  const std::size_t axis = SlabPartition(whole.grid().range(), 1).axis();
  bool a_rank_without_h = false, a_rank_without_cells = false;
  for (unsigned ranks : {3u, 5u, static_cast<unsigned>(whole.grid().extent(axis)) + 2}) {
    ExpectSame(Gathered(spec, ranks,
                        [&](const RankAbstraction& part, const CellSet& h_cells, RankExchange& exchange) {
                          return DistributedSolve(part, h_cells, spec.objective, exchange);
                        }),
               single, std::to_string(ranks) + " ranks");
    const SlabPartition partition(whole.grid().range(), ranks);
    for (unsigned r = 0; r < ranks; ++r) {
      const LayerRange owned = partition.Layers(r);
      a_rank_without_cells |= owned.empty();
      a_rank_without_h |= !owned.empty() && (owned.end <= h.lower[axis] || owned.first > h.upper[axis]);
    }
  }
  EXPECT_TRUE(a_rank_without_h && a_rank_without_cells) << "the cases this test is for";
}

}  // namespace
}  // namespace qsc::synth
