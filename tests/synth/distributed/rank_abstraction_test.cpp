#include "qsc/synth/distributed/rank_abstraction.hpp"

#include <gtest/gtest.h>

#include <random>

#include "test_support.hpp"

namespace qsc::synth {
namespace {

// Owned by the cell's coordinate along the split axis.
bool OwnsLayerOf(const RankAbstraction& part, const SlabPartition& partition, const CellIndex& index) {
  const LayerRange own = partition.Layers(part.rank());
  return index[partition.axis()] >= own.first && index[partition.axis()] < own.end;
}

// Each rank's numbering agrees with K's row-major grid, and its owned cells have exactly the
// successors and out flags of the whole abstraction.
TEST(RankAbstraction, OwnedCellsKeepTheirExactSuccessors) {
  std::mt19937 rng(7);
  bool split_beyond_axis_0 = false;
  for (int trial = 0; trial < 20; ++trial) {
    Spec spec = testing::RandomSpec(rng, 1 + trial % 3);
    if (trial % 2 == 1 && spec.n() >= 2) testing::LengthenKAlongTheLastAxis(spec);
    const Abstraction whole = BuildAbstraction(spec);
    const Grid& grid = whole.grid();
    for (unsigned ranks = 1; ranks <= 4; ++ranks) {
      const SlabPartition partition(grid.range(), ranks);
      split_beyond_axis_0 |= partition.axis() != 0;
      std::uint64_t owned_cells = 0;
      for (unsigned r = 0; r < ranks; ++r) {
        const RankAbstraction part(spec, partition, r);
        const Abstraction& local = part.local();
        // ForEachOwned: the owned cells in order, with their grid ids.
        std::vector<std::uint32_t> listed, expected;
        part.ForEachOwned([&](std::uint32_t c, std::uint64_t global) {
          listed.push_back(c);
          ASSERT_EQ(global, grid.Id(local.grid().Index(c)));
        });
        for (std::uint32_t c = 0; c < local.cell_count(); ++c)
          if (OwnsLayerOf(part, partition, local.grid().Index(c))) expected.push_back(c);
        ASSERT_EQ(listed, expected) << "trial " << trial << ", rank " << r;
        for (std::uint32_t c = 0; c < local.cell_count(); ++c) {
          const CellIndex index = local.grid().Index(c);
          const std::uint32_t global = grid.Id(index);
          ASSERT_EQ(part.GlobalId(c), global) << "trial " << trial;
          ASSERT_EQ(part.LocalId(global), c);
          ASSERT_EQ(part.Layer(c), index[partition.axis()]);
          ASSERT_EQ(part.GlobalLayer(global), index[partition.axis()]);
          if (!part.Owned(c)) continue;
          ++owned_cells;
          for (std::uint32_t u = 0; u < local.input_count(); ++u) {
            ASSERT_EQ(local.cell(c).out(u), whole.cell(global).out(u)) << "trial " << trial << ", rank " << r;
            std::vector<std::uint32_t> mapped;
            local.cell(c).ForEachSuccessor(u, [&](std::uint32_t t) { mapped.push_back(static_cast<std::uint32_t>(part.GlobalId(t))); });
            ASSERT_EQ(mapped, whole.cell(global).SuccessorList(u)) << "trial " << trial << ", rank " << r;
          }
        }
      }
      EXPECT_EQ(owned_cells, grid.size()) << "every cell owned once";
    }
  }
  EXPECT_TRUE(split_beyond_axis_0) << "some K should be split along another axis than the first";
}

}  // namespace
}  // namespace qsc::synth
