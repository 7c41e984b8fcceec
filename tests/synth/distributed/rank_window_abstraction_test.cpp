#include "qsc/synth/distributed/rank_window_abstraction.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <string>
#include <thread>

#include "test_support.hpp"

namespace qsc::synth {
namespace {

Spec Load(const std::string& path) { return ReadSpec(std::string(QSC_SOURCE_DIR) + "/" + path); }

// Every rank's part, each built on its own thread.
std::vector<RankWindowAbstraction> OnRanks(const Spec& spec, unsigned memory, unsigned ranks) {
  auto exchanges = InProcessExchanges(ranks);
  const CellRange k = InnerCells(spec.K, spec.step, spec.offset);
  const SlabPartition partition = PartitionFor(spec, k, ranks);
  std::vector<RankWindowAbstraction> parts(ranks);
  std::vector<std::thread> threads;
  for (unsigned r = 0; r < ranks; ++r)
    threads.emplace_back([&, r] {
      const RankAbstraction cells(spec, partition, r);
      parts[r] = BuildRankWindowAbstraction(spec, memory, cells, *exchanges[r]);
    });
  for (std::thread& t : threads) t.join();
  return parts;
}

// Every node of the single-process abstraction is owned by exactly one rank, under its global
// id, with the same current cell, window, Safe flag, out flags and successors (by global id); a
// halo node is one of the owner's nodes. Returns the halo nodes of all ranks.
std::uint64_t ExpectTheSingleProcessNodes(const Spec& spec, unsigned memory, unsigned ranks) {
  SCOPED_TRACE(spec.name + " at memory " + std::to_string(memory) + " on " + std::to_string(ranks) + " ranks");
  const WindowAbstraction single = BuildWindowAbstraction(spec, memory);
  const std::vector<RankWindowAbstraction> parts = OnRanks(spec, memory, ranks);
  std::vector<int> owners(single.node_count(), 0);
  std::uint64_t halo = 0;
  const std::uint32_t inputs = single.graph.input_count();
  for (unsigned r = 0; r < ranks; ++r) {
    const RankWindowAbstraction& part = parts[r];
    for (std::uint32_t v = 0; v < part.node_count(); ++v) {
      const std::uint32_t g = part.global[v];
      if (g >= single.node_count()) {
        ADD_FAILURE() << "rank " << r << " node " << v << " has global id " << g;
        continue;
      }
      EXPECT_EQ(part.cell[v], single.cell[g]) << "node " << g;
      EXPECT_EQ(part.safe[v], single.safe[g]) << "node " << g;
      EXPECT_EQ(part.LocalOfGlobal(g), v);
      if (!part.owned[v]) {
        ++halo;
        continue;
      }
      ++owners[g];
      EXPECT_EQ(part.WindowOf(v), single.WindowOf(g)) << "node " << g;
      for (std::uint32_t u = 0; u < inputs; ++u) {
        EXPECT_EQ(part.graph.cell(v).out(u), single.graph.cell(g).out(u)) << "node " << g << " input " << u;
        std::vector<std::uint32_t> expected, actual;
        single.graph.cell(g).ForEachSuccessor(u, [&](std::uint32_t t) { expected.push_back(t); });
        part.graph.cell(v).ForEachSuccessor(u, [&](std::uint32_t t) { actual.push_back(part.global[t]); });
        std::sort(actual.begin(), actual.end());
        EXPECT_EQ(actual, expected) << "node " << g << " input " << u;
      }
    }
  }
  for (std::uint32_t g = 0; g < single.node_count(); ++g) EXPECT_EQ(owners[g], 1) << "node " << g;
  EXPECT_EQ(parts[0].nodes, single.node_count());
  EXPECT_EQ(parts[0].window_classes, single.class_count());
  EXPECT_EQ(parts[0].patterns, single.patterns);
  return halo;
}

TEST(RankWindowAbstraction, HoldsTheSingleProcessNodesOnShippedSpecs) {
  std::uint64_t halo = 0;
  for (const char* path : {"specs/memory_scalar.json", "specs/memory_coarse_velocity.json", "specs/memory_position_only.json"})
    for (unsigned ranks = 1; ranks <= 4; ++ranks) halo += ExpectTheSingleProcessNodes(Load(path), 2, ranks);
  EXPECT_GT(halo, 0u);  // nodes were found across slabs
}

TEST(RankWindowAbstraction, HoldsTheSingleProcessNodesOnRandomSpecsAndLongerMemory) {
  std::mt19937 rng(23);
  std::uint64_t halo = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const Spec spec = testing::RandomSpec(rng, trial % 2 + 1);
    for (unsigned memory = 2; memory <= 3; ++memory) halo += ExpectTheSingleProcessNodes(spec, memory, 1 + trial % 4);
  }
  EXPECT_GT(halo, 0u);
}

}  // namespace
}  // namespace qsc::synth
