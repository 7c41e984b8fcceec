#include "qsc/synth/abstraction/image_shape.hpp"

#include <gtest/gtest.h>

#include "qsc/synth/certificate/certify.hpp"
#include "test_support.hpp"

namespace qsc::synth {
namespace {

// A spec by hand: K = [-kh, kh]^n, cells of side `step` centred on offset + step·Z.
Spec HandSpec(RationalMatrix a, RationalMatrix b, RationalMatrix inputs, Rational step, Rational kh,
              Rational offset = 0) {
  Spec spec;
  const std::size_t n = a.size();
  spec.A = std::move(a);
  spec.B = std::move(b);
  spec.inputs = std::move(inputs);
  spec.step.assign(n, step);
  spec.offset.assign(n, offset);
  spec.K = Box{RationalVector(n, -kh), RationalVector(n, kh)};
  spec.H = spec.K;
  spec.J = spec.K;
  return spec;
}

std::vector<CellIndex> Post(const Spec& spec, const CellIndex& cell, std::size_t input, bool* out = nullptr) {
  const Grid grid(InnerCells(spec.K, spec.step, spec.offset));
  const ImageShape shape(spec, grid.range());
  std::vector<std::uint32_t> ids;
  const bool stays = shape.Successors(cell, input, grid, ids);
  if (out) *out = !stays;
  std::vector<CellIndex> cells;
  for (std::uint32_t id : ids) cells.push_back(grid.Index(id));
  return cells;
}

using Cells = std::vector<CellIndex>;

TEST(ImageShape, IdentityKeepsEachCellAlone) {
  // Image = the cell itself; its neighbours only touch it at faces it does not own.
  const Spec spec = HandSpec({{1}}, {{1}}, {{0}}, 1, Rational(11, 2));
  EXPECT_EQ(Post(spec, {2}, 0), (Cells{{2}}));
}

TEST(ImageShape, ShiftByOneCellHitsExactlyOneCell) {
  // [k - 1/2, k + 1/2) + 1 = [k + 1/2, k + 3/2): cell k + 1 and nothing else, although the closed
  // image touches cells k and k + 2.
  const Spec spec = HandSpec({{1}}, {{1}}, {{1}, {Rational(1, 2)}}, 1, Rational(11, 2));
  EXPECT_EQ(Post(spec, {0}, 0), (Cells{{1}}));
  EXPECT_EQ(Post(spec, {0}, 1), (Cells{{0}, {1}}));
}

TEST(ImageShape, NegationOwnsTheUpperEndPoint) {
  // x ↦ -x maps [k - 1/2, k + 1/2) to (-k - 1/2, -k + 1/2]: the state on the lower face of cell k
  // lands on the lower face of cell -k + 1, which therefore is a successor; -k - 1 is not.
  const Spec spec = HandSpec({{-1}}, {{1}}, {{0}}, 1, Rational(11, 2));
  EXPECT_EQ(Post(spec, {2}, 0), (Cells{{-2}, {-1}}));
}

TEST(ImageShape, DoublingReachesThreeCells) {
  // 2·[1/2, 3/2) = [1, 3): cells 1, 2 and 3 ([5/2, 7/2) starts below 3).
  const Spec spec = HandSpec({{2}}, {{1}}, {{0}}, 1, Rational(11, 2));
  EXPECT_EQ(Post(spec, {1}, 0), (Cells{{1}, {2}, {3}}));
}

TEST(ImageShape, OffsetGrid) {
  // Offset 1/3, side 1: cell k = [k - 1/6, k + 5/6); adding 1/3 gives [k + 1/6, k + 7/6).
  const Spec spec = HandSpec({{1}}, {{1}}, {{Rational(1, 3)}, {1}}, 1, Rational(9, 2), Rational(1, 3));
  EXPECT_EQ(Post(spec, {0}, 0), (Cells{{0}, {1}}));
  EXPECT_EQ(Post(spec, {0}, 1), (Cells{{1}}));
}

TEST(ImageShape, SingularMatrixMapsOntoTheDiagonal) {
  // A = [[1,1],[1,1]]: the image of cell (0,0) is {(s,s) : s in [-1, 1)}.
  const Spec spec = HandSpec({{1, 1}, {1, 1}}, {{0}, {1}}, {{0}}, 1, Rational(7, 2));
  EXPECT_EQ(Post(spec, {0, 0}, 0), (Cells{{-1, -1}, {0, 0}, {1, 1}}));
  // A zero column: the image is the segment [-1/2, 1/2) x {0}.
  const Spec flat = HandSpec({{1, 0}, {0, 0}}, {{0}, {1}}, {{0}}, 1, Rational(7, 2));
  EXPECT_EQ(Post(flat, {0, 3}, 0), (Cells{{0, 0}}));
}

TEST(ImageShape, ClosedDisturbanceBoxReachesALowerFace) {
  // A = 0: the image is W itself. W = [0, 1/2] is closed, and 1/2 is the lower face of cell 1.
  Spec spec = HandSpec({{0}}, {{1}}, {{0}}, 1, Rational(7, 2));
  spec.disturbance = Box{{Rational(0)}, {Rational(1, 2)}};
  EXPECT_EQ(Post(spec, {3}, 0), (Cells{{0}, {1}}));
  // W = [-1/2, 0]: -1/2 belongs to cell 0, so no state reaches cell -1.
  spec.disturbance = Box{{Rational(-1, 2)}, {Rational(0)}};
  EXPECT_EQ(Post(spec, {3}, 0), (Cells{{0}}));
  // With A = 1 and W = [0, 1/2]: [-1/2, 1/2) + [0, 1/2] = [-1/2, 1).
  Spec shifted = HandSpec({{1}}, {{1}}, {{0}}, 1, Rational(7, 2));
  shifted.disturbance = Box{{Rational(0)}, {Rational(1, 2)}};
  EXPECT_EQ(Post(shifted, {0}, 0), (Cells{{0}, {1}}));
}

TEST(ImageShape, ShearTouchingACornerOnlyFromOutside) {
  // A = [[1,1],[0,1]] on cell (0,0) = [-1/2,1/2)^2: x' = x + y in [-1, 1), y' = y in [-1/2, 1/2).
  // Cell (1, 0) = [1/2, 3/2) x [-1/2, 1/2) is met (x = y = 0.4 gives x' = 0.8);
  // cell (-1, 0) is met too (x = y = -1/2 gives x' = -1). Cells with j2 != 0 are not.
  const Spec spec = HandSpec({{1, 1}, {0, 1}}, {{0}, {1}}, {{0}}, 1, Rational(7, 2));
  EXPECT_EQ(Post(spec, {0, 0}, 0), (Cells{{-1, 0}, {0, 0}, {1, 0}}));
}

TEST(ImageShape, LeavingKMakesThePairOut) {
  const Spec spec = HandSpec({{2}}, {{1}}, {{0}}, 1, Rational(7, 2));  // K cells -3..3
  bool out = false;
  Post(spec, {1}, 0, &out);
  EXPECT_FALSE(out);  // [1, 3)
  Post(spec, {2}, 0, &out);
  EXPECT_TRUE(out);  // [3, 5) reaches cell 4
}

TEST(ImageShape, CanonicalExampleUsesThreeNormals) {
  const Spec spec = ParseSpec(ReadTextFile(QSC_SOURCE_DIR "/specs/canon_unstable.json"));
  const ImageShape shape(spec, InnerCells(spec.K, spec.step, spec.offset));
  // e1, e2 and the normal of A·e2 = (1, 3) (A·e1 = (0, -2) is parallel to e2).
  EXPECT_EQ(shape.normal_count(), 3u);
  EXPECT_EQ(shape.arithmetic(), Arithmetic::kInt64);
}

// Meets (one target) and Successors (enumeration) agree, and both agree with the independent LP.
TEST(ImageShape, MeetsAgreesWithEnumerationAndExactLp) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 12; ++trial) {
    const Spec spec = testing::RandomSpec(rng, 1 + trial % 2);
    const Grid grid(InnerCells(spec.K, spec.step, spec.offset));
    const ImageShape shape(spec, grid.range());
    for (std::uint32_t c = 0; c < grid.size(); c += 3) {
      const CellIndex cell = grid.Index(c);
      for (std::size_t u = 0; u < spec.inputs.size(); u += 2) {
        std::vector<std::uint32_t> ids;
        if (!shape.Successors(cell, u, grid, ids)) continue;
        for (std::uint32_t t = 0; t < grid.size(); ++t) {
          const bool listed = std::binary_search(ids.begin(), ids.end(), t);
          ASSERT_EQ(listed, shape.Meets(cell, u, grid.Index(t)));
          ASSERT_EQ(listed, LpMeets(spec, cell, u, grid.Index(t))) << "trial " << trial;
        }
      }
    }
  }
}

}  // namespace
}  // namespace qsc::synth
