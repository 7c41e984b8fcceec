#include "qsc/synth/ranks/slab_partition.hpp"

#include <gtest/gtest.h>

#include <random>

#include "qsc/synth/abstraction/abstraction.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

TEST(SlabPartition, SplitsTheLongestAxisIntoEvenSlabs) {
  const CellRange k{{0, -6, 3}, {4, 5, 9}};  // extents 5, 12, 7
  for (unsigned ranks = 1; ranks <= 15; ++ranks) {
    const SlabPartition partition(k, ranks);
    ASSERT_EQ(partition.axis(), 1u);
    std::int64_t next = -6, largest = 0, smallest = 12;
    for (unsigned r = 0; r < ranks; ++r) {
      const LayerRange layers = partition.Layers(r);
      EXPECT_EQ(layers.first, next) << ranks << " ranks, rank " << r;  // contiguous, in rank order
      next = std::max(next, layers.end);
      largest = std::max(largest, layers.size());
      smallest = std::min(smallest, layers.size());
      const CellRange slab = partition.Slab(r);
      EXPECT_EQ(slab.empty(), layers.empty());
      if (!layers.empty()) {
        EXPECT_EQ(slab.lower, (CellIndex{0, layers.first, 3}));
        EXPECT_EQ(slab.upper, (CellIndex{4, layers.end - 1, 9}));
      }
    }
    EXPECT_EQ(next, 6) << "the slabs cover the axis";
    EXPECT_EQ(largest, (12 + ranks - 1) / ranks);
    EXPECT_EQ(smallest, 12 / ranks);
    for (std::int64_t layer = -6; layer <= 5; ++layer) {
      const unsigned owner = partition.Owner(layer);
      EXPECT_LE(partition.Layers(owner).first, layer);
      EXPECT_GT(partition.Layers(owner).end, layer);
    }
  }
  EXPECT_EQ(SlabPartition(CellRange{{0, 0}, {3, 3}}, 2).axis(), 0u) << "ties go to the lowest axis";
  EXPECT_THROW(SlabPartition(k, 0), std::invalid_argument);
  EXPECT_THROW(SlabPartition(k, 2).Owner(6), std::out_of_range);
}

// A double integrator on a square grid of width-1 cells: x1⁺ = x1 + x2 / 2 moves a slab of
// x1-layers by up to 10 layers, x2⁺ = x2 + u (|u| <= 1) a slab of x2-layers by one. Both axes
// are longest; the halo of x2-slabs is the thinner, and slabs along it are chosen.
TEST(PartitionFor, TakesTheLongestAxisWithTheThinnestHalo) {
  Spec spec;
  spec.A = {{1, Rational(1, 2)}, {0, 1}};
  spec.B = {{0}, {1}};
  spec.inputs = {{-1}, {0}, {1}};
  spec.step = {1, 1};
  spec.offset = {0, 0};
  const CellRange k{{-20, -20}, {20, 20}};
  for (unsigned ranks : {2u, 3u, 5u}) {
    const SlabPartition chosen = PartitionFor(spec, k, ranks);
    EXPECT_EQ(chosen.axis(), 1u) << ranks << " ranks";
    for (unsigned r = 0; r < ranks; ++r) {
      const LayerRange own = chosen.Layers(r), reach = SuccessorLayers(spec, k, chosen.Slab(r), 1);
      EXPECT_GE(own.first - Hull(own, reach).first, 0);
      EXPECT_LE(own.first - Hull(own, reach).first, 2) << "x2 moves by at most one cell (and a half-open edge)";
    }
  }
  // Lengthened along x1, K is split along x1 however thick its halo.
  EXPECT_EQ(PartitionFor(spec, CellRange{{-30, -20}, {30, 20}}, 2).axis(), 0u);
  EXPECT_EQ(Hull(LayerRange{3, 5}, LayerRange{}), (LayerRange{3, 5}));
  EXPECT_EQ(Hull(LayerRange{}, LayerRange{1, 2}), (LayerRange{1, 2}));
  EXPECT_EQ(Hull(LayerRange{3, 5}, LayerRange{1, 2}), (LayerRange{1, 5}));
}

// x⁺ = x/2 on cells of width 1: the slab of layers 5..10 (states [4.5, 10.5)) maps into
// [2.25, 5.25], which meets the cells 2..5.
TEST(SuccessorLayers, ContractionByHand) {
  Spec spec;
  spec.A = {{Rational(1, 2), 0}, {0, Rational(1, 2)}};
  spec.B = {{0}, {0}};
  spec.inputs = {{0}};
  spec.step = {1, 1};
  spec.offset = {0, 0};
  const CellRange k{{-10, -10}, {10, 10}};
  EXPECT_EQ(SuccessorLayers(spec, k, CellRange{{5, -10}, {10, 10}}, 0), (LayerRange{2, 6}));
  // With w_0 in [-1, 0] the image reaches down to 1.25, in cell 1.
  spec.disturbance = Box{{-1, 0}, {0, 0}};
  EXPECT_EQ(SuccessorLayers(spec, k, CellRange{{5, -10}, {10, 10}}, 0), (LayerRange{1, 6}));
  EXPECT_TRUE(SuccessorLayers(spec, k, CellRange{{5, 0}, {4, 0}}, 0).empty()) << "an empty slab";
}

// An image far beyond K (here 2^41 · x1) has cell indices beyond 64-bit range checks; it is
// clipped to K first, and the bound still holds every successor of the exact abstraction.
TEST(SuccessorLayers, ImagesFarBeyondKAreClippedFirst) {
  Spec spec;
  spec.A = {{Rational(Integer(1) << 41), 0}, {0, Rational(1, 2)}};
  spec.B = {{0}, {1}};
  spec.inputs = {{0}};
  spec.step = {1, 1};
  spec.offset = {0, 0};
  spec.K = Box{{Rational(-5, 2), Rational(-5, 2)}, {Rational(5, 2), Rational(5, 2)}};
  spec.H = spec.J = spec.K;
  const Abstraction a = BuildAbstraction(spec);
  const Grid& grid = a.grid();
  for (std::size_t axis = 0; axis < 2; ++axis) {
    const LayerRange reach = SuccessorLayers(spec, grid.range(), grid.range(), axis);
    for (std::uint32_t c = 0; c < grid.size(); ++c)
      a.cell(c).ForEachSuccessor(0, [&](std::uint32_t t) {
        const std::int64_t layer = grid.Index(t)[axis];
        EXPECT_TRUE(layer >= reach.first && layer < reach.end) << "axis " << axis << ": layer " << layer;
      });
  }
  // x2⁺ = x2 / 2 maps [-2.5, 2.5] into [-1.25, 1.25]: cells -1..1.
  EXPECT_EQ(SuccessorLayers(spec, grid.range(), grid.range(), 1), (LayerRange{-1, 2}));
}

// Against the exact abstraction: every successor of every slab cell lies in the slab's layers.
TEST(SuccessorLayers, HoldEverySuccessorOfRandomSystems) {
  std::mt19937 rng(15);
  for (int trial = 0; trial < 30; ++trial) {
    const Spec spec = testing::RandomSpec(rng, 1 + trial % 3);
    const Abstraction a = BuildAbstraction(spec);
    const Grid& grid = a.grid();
    for (unsigned ranks = 1; ranks <= 4; ++ranks) {
      const SlabPartition partition(grid.range(), ranks);
      const std::size_t axis = partition.axis();
      for (unsigned r = 0; r < ranks; ++r) {
        const CellRange slab = partition.Slab(r);
        const LayerRange reach = SuccessorLayers(spec, grid.range(), slab, axis);
        for (std::uint32_t c = 0; c < grid.size(); ++c) {
          if (!slab.Contains(grid.Index(c))) continue;
          for (std::uint32_t u = 0; u < a.input_count(); ++u)
            a.cell(c).ForEachSuccessor(u, [&](std::uint32_t t) {
              const std::int64_t layer = grid.Index(t)[axis];
              EXPECT_TRUE(layer >= reach.first && layer < reach.end)
                  << "trial " << trial << ", rank " << r << " of " << ranks << ": successor layer " << layer;
            });
        }
      }
    }
  }
}

}  // namespace
}  // namespace qsc::synth
