#include "qsc/synth/distributed/distributed_synthesis.hpp"

#include <gtest/gtest.h>

#include <string>
#include <thread>

#include "qsc/synth/certificate/certify_memory.hpp"
#include "qsc/synth/model/memory_budget.hpp"
#include "qsc/synth/ranks/slab_partition.hpp"
#include "table_expectations.hpp"

namespace qsc::synth {
namespace {

Spec Load(const std::string& path) { return ReadSpec(std::string(QSC_SOURCE_DIR) + "/" + path); }

// Every rank on its own thread; rank 0's result.
SynthesisResult OnRanks(const Spec& spec, unsigned ranks, const SynthesisOptions& options = {},
                        std::vector<RankFigures>* figures = nullptr) {
  auto exchanges = InProcessExchanges(ranks);
  std::vector<SynthesisResult> results(ranks);
  std::vector<std::thread> threads;
  for (unsigned r = 0; r < ranks; ++r)
    threads.emplace_back([&, r] { results[r] = DistributedSynthesize(spec, options, *exchanges[r], r == 0 ? figures : nullptr); });
  for (std::thread& t : threads) t.join();
  for (unsigned r = 1; r < ranks; ++r) EXPECT_TRUE(results[r].table.empty()) << "rank " << r << " holds a table";
  return std::move(results[0]);
}

// The counts both runs report: the sets, the verdict, the basins' summaries, the abstraction's.
void ExpectSameCounts(const SynthesisResult& single, const SynthesisResult& ranked) {
  EXPECT_EQ(ranked.sets.k_cells, single.sets.k_cells);
  EXPECT_EQ(ranked.sets.h_cells, single.sets.h_cells);
  EXPECT_EQ(ranked.sets.j_cells, single.sets.j_cells);
  EXPECT_EQ(ranked.sets.j_cells_outside_basin, single.sets.j_cells_outside_basin);
  EXPECT_EQ(ranked.sets.j_cells_outside_table, single.sets.j_cells_outside_table);
  EXPECT_EQ(ranked.sets.first_j_cell_outside_table, single.sets.first_j_cell_outside_table);
  EXPECT_EQ(ranked.invariant_cells, single.invariant_cells);
  EXPECT_EQ(ranked.realizable, single.realizable);
  EXPECT_EQ(ranked.table_covers_j, single.table_covers_j);
  for (auto summary : {&SynthesisResult::maximal_summary, &SynthesisResult::rounding_summary}) {
    EXPECT_EQ((ranked.*summary).cells, (single.*summary).cells);
    EXPECT_EQ((ranked.*summary).unbounded, (single.*summary).unbounded);
    EXPECT_EQ((ranked.*summary).max_steps, (single.*summary).max_steps);
  }
  EXPECT_EQ(ranked.fixpoint.outer_iterations, single.fixpoint.outer_iterations);
  EXPECT_EQ(ranked.abstraction_summary.cells, single.abstraction_summary.cells);
  EXPECT_EQ(ranked.abstraction_summary.transitions, single.abstraction_summary.transitions);
  EXPECT_EQ(ranked.abstraction_summary.out_pairs, single.abstraction_summary.out_pairs);
  EXPECT_EQ(ranked.abstraction_summary.exact_tests, single.abstraction_summary.exact_tests);
}

// Against the single-process synthesis, and the table through the independent certificate.
void ExpectSingleProcessResult(const Spec& spec, unsigned ranks) {
  SCOPED_TRACE(spec.name + " on " + std::to_string(ranks) + " ranks");
  const SynthesisResult single = Synthesize(spec, {.certify = false});
  std::vector<RankFigures> figures;
  const SynthesisResult ranked = OnRanks(spec, ranks, {}, &figures);
  testing::ExpectSameTable(single.table, ranked.table);
  ExpectSameCounts(single, ranked);
  ASSERT_EQ(figures.size(), ranks);
  std::uint64_t owned = 0;
  for (const RankFigures& f : figures) {
    owned += f.owned_cells;
    EXPECT_GE(f.extended_cells, f.owned_cells);
    EXPECT_GT(f.peak_rss_bytes, 0u);
  }
  EXPECT_EQ(owned, single.sets.k_cells);
  const Certificate certificate = Certify(spec, ranked.table);
  EXPECT_TRUE(certificate.ok) << certificate.failure;
}

TEST(DistributedSynthesis, WritesTheSingleProcessTableOnEveryObjective) {
  for (const char* path : {"specs/canon_unstable.json", "specs/double_integrator.json", "specs/two_input.json",
                           "specs/scalar_unstable.json", "specs/canon3.json", "tests/data/mpi_reach.json",
                           "tests/data/mpi_invariance.json"}) {
    const Spec spec = Load(path);
    for (unsigned ranks = 1; ranks <= 4; ++ranks) ExpectSingleProcessResult(spec, ranks);
  }
}

// The rounding feedback's table on its own basin, and the maximal basin's counts beside it.
TEST(DistributedSynthesis, WritesTheSingleProcessRoundingTable) {
  // (mpi_invariance: the rounding basin is 6 % of the maximal one; double_integrator: empty)
  for (const char* path : {"specs/canon_unstable.json", "specs/scalar_unstable.json", "specs/canon3.json",
                           "specs/double_integrator.json", "tests/data/mpi_invariance.json",
                           "tests/data/mpi_reach.json"}) {
    const Spec spec = Load(path);
    const SynthesisResult single = Synthesize(spec, {.method = Method::kRounding, .certify = false});
    for (unsigned ranks = 1; ranks <= 4; ++ranks) {
      SCOPED_TRACE(spec.name + " on " + std::to_string(ranks) + " ranks");
      const SynthesisResult ranked = OnRanks(spec, ranks, {.method = Method::kRounding});
      testing::ExpectSameTable(single.table, ranked.table);
      ASSERT_TRUE(ranked.rounding.has_value());
      ExpectSameCounts(single, ranked);
    }
  }
}

TEST(DistributedSynthesis, SplitsKAlongItsLastAxisWhenThatIsLongest) {
  const Spec spec = Load("tests/data/mpi_invariance.json");
  const CellRange k = InnerCells(spec.K, spec.step, spec.offset);
  ASSERT_EQ(PartitionFor(spec, k, 3).axis(), 1u);  // the slabs' cells interleave in the row-major order
  ExpectSingleProcessResult(spec, 3);
}

TEST(DistributedSynthesis, RanksWithoutHCellsOrWithoutLayers) {
  const Spec spec = Load("specs/canon_unstable.json");
  const CellRange k = InnerCells(spec.K, spec.step, spec.offset), h = InnerCells(spec.H, spec.step, spec.offset);
  const SlabPartition four = PartitionFor(spec, k, 4);
  const CellRange slab = four.Slab(0);
  ASSERT_LT(slab.upper[four.axis()], h.lower[four.axis()]) << "rank 0 of 4 should own no H cell";
  ExpectSingleProcessResult(spec, 4);
  const std::int64_t layers = k.upper[four.axis()] - k.lower[four.axis()] + 1;
  const unsigned ranks = static_cast<unsigned>(layers) + 3;
  ASSERT_TRUE(PartitionFor(spec, k, ranks).Layers(ranks - 1).empty()) << "the last rank should own no layer";
  ExpectSingleProcessResult(spec, ranks);
}

// Every rank on its own thread; what each one's BudgetExceeded says (empty: none thrown).
std::vector<std::string> RefusalsOnRanks(const Spec& spec, const SynthesisOptions& options, unsigned ranks) {
  auto exchanges = InProcessExchanges(ranks);
  std::vector<std::string> errors(ranks);
  std::vector<std::thread> threads;
  for (unsigned r = 0; r < ranks; ++r)
    threads.emplace_back([&, r] {
      try {
        DistributedSynthesize(spec, options, *exchanges[r]);
      } catch (const BudgetExceeded& e) {
        errors[r] = e.what();
      }
    });
  for (std::thread& t : threads) t.join();
  return errors;
}

TEST(DistributedSynthesis, ARankBeyondItsBudgetStopsEveryRank) {
  const Spec spec = Load("tests/data/mpi_long_first_axis.json");
  SynthesisOptions options;
  options.abstraction.memory_budget = ParseByteCount("19M");  // every slab of four needs more (over 19 MiB)
  const std::vector<std::string> errors = RefusalsOnRanks(spec, options, 4);
  for (unsigned r = 0; r < 4; ++r) EXPECT_NE(errors[r].find("$.sets.K: rank "), std::string::npos) << errors[r];
  EXPECT_NE(errors[0].find("of 4 (its slab of K and the halo): the synthesis over K's"), std::string::npos) << errors[0];
  // The same budget is enough for each slab of eight (at most 18.3 MiB), not for one process (38 MiB).
  EXPECT_THROW(Synthesize(spec, options), BudgetExceeded);
  EXPECT_FALSE(OnRanks(spec, 8, options).table.empty());
}

// Memory L: the machine table byte for byte (its controller.json), every count of the summaries,
// and the table through the independent memory certificate.
void ExpectSingleProcessMemoryResult(const Spec& spec, unsigned memory, unsigned ranks) {
  SCOPED_TRACE(spec.name + " at memory " + std::to_string(memory) + " on " + std::to_string(ranks) + " ranks");
  const SynthesisOptions options{.memory = memory, .certify = false};
  const SynthesisResult single = Synthesize(spec, options);
  std::vector<RankFigures> figures;
  const SynthesisResult ranked = OnRanks(spec, ranks, options, &figures);
  EXPECT_EQ(runtime::MemoryControllerJson(ranked.memory_table), runtime::MemoryControllerJson(single.memory_table));
  const MemorySummary &a = ranked.memory_summary, &b = single.memory_summary;
  EXPECT_EQ(a.nodes, b.nodes);
  EXPECT_EQ(a.safe_nodes, b.safe_nodes);
  EXPECT_EQ(a.invariant_nodes, b.invariant_nodes);
  EXPECT_EQ(a.basin_nodes, b.basin_nodes);
  EXPECT_EQ(a.window_classes, b.window_classes);
  EXPECT_EQ(a.patterns, b.patterns);
  EXPECT_EQ(a.invariant_cells, b.invariant_cells);
  EXPECT_EQ(a.basin_start_cells, b.basin_start_cells);
  EXPECT_EQ(a.memoryless_basin_cells, b.memoryless_basin_cells);
  EXPECT_EQ(a.memory_basin, b.memory_basin);
  EXPECT_EQ(a.memoryless_basin, b.memoryless_basin);
  EXPECT_EQ(a.knowledge_nodes, b.knowledge_nodes);
  EXPECT_EQ(a.start_cells_memoryless_too, b.start_cells_memoryless_too);
  EXPECT_EQ(a.start_cells_only_with_memory, b.start_cells_only_with_memory);
  EXPECT_EQ(a.start_cells_only_memoryless, b.start_cells_only_memoryless);
  ExpectSameCounts(single, ranked);
  ASSERT_EQ(figures.size(), ranks);
  std::uint64_t owned = 0;
  for (const RankFigures& f : figures) owned += f.owned_cells;
  EXPECT_EQ(owned, single.memory_summary.nodes);  // every node owned once
  const Certificate certificate = CertifyMemory(spec, ranked.memory_table, memory);
  EXPECT_TRUE(certificate.ok) << certificate.failure;
}

TEST(DistributedSynthesis, WritesTheSingleProcessMemoryTable) {
  for (const char* path : {"specs/memory_scalar.json", "specs/memory_coarse_velocity.json", "specs/memory_position_only.json"})
    for (unsigned ranks = 1; ranks <= 4; ++ranks) ExpectSingleProcessMemoryResult(Load(path), 2, ranks);
  ExpectSingleProcessMemoryResult(Load("specs/memory_coarse_velocity.json"), 3, 3);
  ExpectSingleProcessMemoryResult(Load("specs/memory_scalar.json"), 2, 7);  // 5 layers: ranks 5 and 6 own none
  ExpectSingleProcessMemoryResult(Load("tests/data/mpi_reach.json"), 2, 3);
  ExpectSingleProcessMemoryResult(Load("tests/data/mpi_invariance.json"), 2, 2);
}

TEST(DistributedSynthesis, AMemoryRankBeyondItsBudgetStopsEveryRank) {
  // P1 on four ranks: 64 MiB per rank memoryless (accepted), its nodes at memory 2 far more.
  const Spec spec = Load("specs/bench/P1.json");
  SynthesisOptions options{.memory = 2};
  options.abstraction.memory_budget = ParseByteCount("100M");
  const std::vector<std::string> errors = RefusalsOnRanks(spec, options, 4);
  for (unsigned r = 0; r < 4; ++r) EXPECT_NE(errors[r].find("$.synthesis.memory: "), std::string::npos) << errors[r];
  EXPECT_NE(errors[0].find("$.synthesis.memory: memory 2 on rank 0 of 4: the synthesis over its "), std::string::npos)
      << errors[0];
}

}  // namespace
}  // namespace qsc::synth
