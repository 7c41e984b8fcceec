#include "qsc/synth/model/grid.hpp"

#include <gtest/gtest.h>

namespace qsc::synth {
namespace {

Box Interval(Rational lo, Rational hi) { return Box{{lo}, {hi}}; }

TEST(InnerCells, KeepsCellsInsideTheClosedBox) {
  // Cells of side 1/4 centred on multiples of 1/4: [-2.125, 2.125] holds k = -8..8 exactly.
  const CellRange r = InnerCells(Interval(Rational(-17, 8), Rational(17, 8)), {Rational(1, 4)}, {Rational(0)});
  EXPECT_EQ(r.lower[0], -8);
  EXPECT_EQ(r.upper[0], 8);
  // Slightly smaller box: the end cells no longer fit.
  const CellRange s = InnerCells(Interval(Rational(-2), Rational(2)), {Rational(1, 4)}, {Rational(0)});
  EXPECT_EQ(s.lower[0], -7);
  EXPECT_EQ(s.upper[0], 7);
}

TEST(OuterCells, CoversEveryPointOfTheClosedBox) {
  // [-1.5, 1.5] with side 1/4: the point 1.5 is the lower face of cell 6 ([1.375, 1.625)), -1.5
  // lies in cell -6 ([-1.625, -1.375)).
  const CellRange r = OuterCells(Interval(Rational(-3, 2), Rational(3, 2)), {Rational(1, 4)}, {Rational(0)});
  EXPECT_EQ(r.lower[0], -6);
  EXPECT_EQ(r.upper[0], 6);
  // A box ending exactly on a lower face includes that cell (half-open cells own their lower face).
  const CellRange t = OuterCells(Interval(Rational(0), Rational(1, 2)), {Rational(1)}, {Rational(0)});
  EXPECT_EQ(t.lower[0], 0);
  EXPECT_EQ(t.upper[0], 1);
  // ...but a box starting exactly on an upper face excludes the cell below.
  const CellRange u = OuterCells(Interval(Rational(1, 2), Rational(1)), {Rational(1)}, {Rational(0)});
  EXPECT_EQ(u.lower[0], 1);
}

TEST(InnerCells, HonoursTheOffset) {
  // Offset 1/3, side 1: cell k = [k - 1/6, k + 5/6).
  const CellRange r = InnerCells(Interval(Rational(-1, 6), Rational(17, 6)), {Rational(1)}, {Rational(1, 3)});
  EXPECT_EQ(r.lower[0], 0);
  EXPECT_EQ(r.upper[0], 2);
}

TEST(Grid, NumbersCellsRowMajor) {
  const Grid grid(CellRange{{-1, 2}, {1, 4}});
  EXPECT_EQ(grid.size(), 9u);
  EXPECT_EQ(grid.Id({-1, 2}), 0u);
  EXPECT_EQ(grid.Id({-1, 3}), 1u);
  EXPECT_EQ(grid.Id({0, 2}), 3u);
  for (std::uint32_t id = 0; id < grid.size(); ++id) EXPECT_EQ(grid.Id(grid.Index(id)), id);
  EXPECT_FALSE(grid.Contains({2, 2}));
}

TEST(Grid, RefusesMoreThan32BitIds) {
  EXPECT_THROW(Grid(CellRange{{0, 0}, {100000, 100000}}), std::length_error);
}

}  // namespace
}  // namespace qsc::synth
