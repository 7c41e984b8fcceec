#include "qsc/synth/memory/knowledge.hpp"

#include <gtest/gtest.h>

#include "test_support.hpp"

namespace qsc::synth {
namespace {

// x+ = [[1, 1], [0, 1]] x + [0, 1]ᵀ u, u in {0, 1/2}, unit cells centred on the integers.
Spec DoubleIntegrator() {
  Spec spec;
  spec.A = {{Rational(1), Rational(1)}, {Rational(0), Rational(1)}};
  spec.B = {{Rational(0)}, {Rational(1)}};
  spec.inputs = {{Rational(0)}, {Rational(1, 2)}};
  spec.step = {Rational(1), Rational(1)};
  spec.offset = {Rational(0), Rational(0)};
  const Box box{{Rational(-5), Rational(-5)}, {Rational(5), Rational(5)}};
  spec.K = spec.H = spec.J = box;
  return spec;
}

// By hand: from x in [-1/2, 1/2)², u = 1/2 gives y = (x1 + x2, x2 + 1/2), so y2 in [0, 1) and
// y1 − y2 + 1/2 = x1 in [-1/2, 1/2). Observing cell [1, 1] = [1/2, 3/2)² leaves y2 ≥ 1/2,
// y1 ≥ 1/2 and y1 < y2 (y1 ≥ y2 − 1 holds there): the triangle (1/2, 1/2), (1, 1), (1/2, 1)
// (its closure), of area 1/8.
TEST(WindowKnowledge, IsTheHandComputedTriangle) {
  const Spec spec = DoubleIntegrator();
  const Polyhedron knowledge = WindowKnowledge(spec, {0, 0, 1, 1, 1});
  const std::vector<RationalVector> vertices = PolygonVertices(knowledge);
  const std::vector<RationalVector> expected = {
      {Rational(1), Rational(1)}, {Rational(1, 2), Rational(1)}, {Rational(1, 2), Rational(1, 2)}};
  EXPECT_EQ(vertices, expected);  // counter-clockwise from the direction of +x
  EXPECT_EQ(PolygonArea(vertices), Rational(1, 8));
  // The face y1 < y2 is strict: its points are not in the knowledge, those just inside are.
  const CoordinateRange x1 = knowledge.Range(0);
  EXPECT_EQ(*x1.lower, Rational(1, 2));
  EXPECT_EQ(*x1.upper, Rational(1));
  EXPECT_FALSE(x1.upper_attained);
}

TEST(PolygonVertices, OfAOneCellWindowAreTheCellsCorners) {
  const std::vector<RationalVector> vertices = PolygonVertices(WindowKnowledge(DoubleIntegrator(), {2, -1}));
  const std::vector<RationalVector> expected = {{Rational(5, 2), Rational(-1, 2)},
                                                {Rational(3, 2), Rational(-1, 2)},
                                                {Rational(3, 2), Rational(-3, 2)},
                                                {Rational(5, 2), Rational(-3, 2)}};
  EXPECT_EQ(vertices, expected);
  EXPECT_EQ(PolygonArea(vertices), Rational(1));
}

// A window the system cannot produce (no state of cell [0, 0] reaches cell [3, 0]) knows nothing.
TEST(PolygonVertices, OfAnImpossibleWindowAreNone) {
  EXPECT_TRUE(PolygonVertices(WindowKnowledge(DoubleIntegrator(), {0, 0, 0, 3, 0})).empty());
  EXPECT_THROW(PolygonVertices(Polyhedron(3)), std::invalid_argument);
}

// Recomputed from the window alone, the knowledge gives the window abstraction's Safe flags
// (knowledge inside the closed H box) on every node of the shipped memory specs.
TEST(WindowKnowledge, GivesTheWindowAbstractionsSafeFlags) {
  for (const char* name : {"memory_scalar", "memory_coarse_velocity"}) {
    const Spec spec = ReadSpec(QSC_SOURCE_DIR "/specs/" + std::string(name) + ".json");
    const WindowAbstraction windows = BuildWindowAbstraction(spec, 2);
    for (std::uint32_t v = 0; v < windows.node_count(); ++v) {
      const Polyhedron knowledge = WindowKnowledge(spec, windows.WindowOf(v));
      bool inside = true;
      for (std::size_t i = 0; i < spec.n(); ++i) {
        const CoordinateRange r = knowledge.Range(i);
        inside = inside && *r.lower >= spec.H.lower[i] && *r.upper <= spec.H.upper[i];
      }
      EXPECT_EQ(inside, windows.safe[v] != 0) << name << " node " << v;
    }
  }
}

}  // namespace
}  // namespace qsc::synth
