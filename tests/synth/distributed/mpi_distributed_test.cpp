// Run under mpirun: every rank solves its slab with the others over MPI and checks its owned
// cells against the single-process Solve, which it also computes.
#include <gtest/gtest.h>

#include <random>

#include "qsc/synth/distributed/distributed_fixpoint.hpp"
#include "qsc/synth/mpi/mpi_exchange.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

RankExchange* world = nullptr;

// The owned cells' fixed points and the rounds, against Solve on the whole abstraction.
void ExpectDistributedEqualsSolve(const Spec& spec, const std::string& what) {
  const Abstraction whole = BuildAbstraction(spec);
  const CellRange h = InnerCells(spec.H, spec.step, spec.offset);
  const FixpointResult single = Solve(whole, CellsOf(whole.grid(), h), spec.objective);
  const SlabPartition partition(whole.grid().range(), world->ranks());
  const RankAbstraction part(spec, partition, world->rank());
  const std::uint32_t cells = part.local().cell_count();
  CellSet h_cells(cells, 0);
  for (std::uint32_t c = 0; c < cells; ++c) h_cells[c] = h.Contains(part.local().grid().Index(c));
  const FixpointResult mine = DistributedSolve(part, h_cells, spec.objective, *world);
  std::uint64_t wrong = 0;
  for (std::uint32_t c = 0; c < cells; ++c) {
    if (!part.Owned(c)) continue;
    const std::uint64_t id = part.GlobalId(c);
    wrong += mine.invariant[c] != single.invariant[id] || mine.basin[c] != single.basin[id] ||
             mine.rank[c] != single.rank[id] || mine.layer[c] != single.layer[id];
  }
  EXPECT_EQ(wrong, 0u) << what << ": rank " << world->rank() << " of " << world->ranks();
  EXPECT_EQ(mine.outer_iterations, single.outer_iterations) << what;
  EXPECT_EQ(world->Sum(wrong), 0u) << what << ": some rank differs";
}

TEST(MpiDistributedSolve, EqualsSolveOnShippedSpecsAndEveryObjective) {
  Spec spec = ReadSpec(QSC_SOURCE_DIR "/specs/canon_unstable.json");
  for (Objective objective : {Objective::kPracticalStability, Objective::kInvariance, Objective::kReach}) {
    spec.objective = objective;
    ExpectDistributedEqualsSolve(spec, "canon_unstable, " + std::string(ObjectiveName(objective)));
  }
  Spec p1 = ReadSpec(QSC_SOURCE_DIR "/specs/bench/P1.json");
  p1.step = {Rational(1, 50), Rational(1, 50)};  // 45 369 cells
  p1.K = Box{{Rational(-213, 100), Rational(-213, 100)}, {Rational(213, 100), Rational(213, 100)}};
  p1.H = Box{{Rational(-89, 100), Rational(-89, 100)}, {Rational(89, 100), Rational(89, 100)}};
  ExpectDistributedEqualsSolve(p1, "P1 on a coarser grid");
}

TEST(MpiDistributedSolve, EqualsSolveOnRandomSystems) {
  std::mt19937 rng(21);  // the same systems on every rank
  for (int trial = 0; trial < 12; ++trial) {
    Spec spec = testing::RandomSpec(rng, 1 + trial % 3);
    spec.objective = static_cast<Objective>(trial % 3);
    ExpectDistributedEqualsSolve(spec, "random system " + std::to_string(trial));
  }
}

}  // namespace
}  // namespace qsc::synth

int main(int argc, char** argv) {
  const qsc::synth::MpiSession session(argc, argv);
  const auto exchange = qsc::synth::WorldExchange();
  qsc::synth::world = exchange.get();
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
