// The memory-L reference (tests/memory_reference.hpp) against numbers computed independently of
// this project, against itself (intervals vs LPs), against hand cases, and at L = 1 against the
// trusted memoryless engine.

#include "memory_reference.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <random>

#include "qsc/synth/spec.hpp"
#include "qsc/synth/synthesis.hpp"
#include "test_support.hpp"

namespace qsc::synth::testing {
namespace {

namespace d = memory_reference_detail;

Spec MemoryScalar() {
  return ParseSpec(R"({"qsc": 1, "name": "memory_scalar", "system": {"A": [[2]], "B": [[1]]},
    "input": {"uniform": {"step": [0.5], "lower": [-3], "upper": [3]}}, "output": {"step": [1]},
    "sets": {"K": {"hypercube": 2.5}, "H": {"hypercube": 1}, "J": {"hypercube": 0.5}}})");
}

Spec MemoryScalarNegativeDisturbed() {
  return ParseSpec(R"({"qsc": 1, "name": "memory_scalar_negative", "system": {"A": [[-2]], "B": [[1]],
    "disturbance": {"lower": [0], "upper": [0.25]}},
    "input": {"uniform": {"step": [0.5], "lower": [-3], "upper": [3]}}, "output": {"step": [1]},
    "sets": {"K": {"hypercube": 2.5}, "H": {"hypercube": 1.25}, "J": {"hypercube": 0.5}}})");
}

struct Expected {
  unsigned memory;
  std::uint64_t nodes, transitions, safe, invariant, basin;
  bool covered;
};

TEST(MemoryReference, MemoryScalar) {
  const Spec spec = MemoryScalar();
  for (const Expected& e : {Expected{1, 5, 57, 1, 0, 0, false}, Expected{2, 80, 878, 24, 24, 80, true},
                            Expected{3, 943, 10873, 361, 361, 943, true}}) {
    SCOPED_TRACE(e.memory);
    const MemoryReference r = ReferenceMemory(spec, e.memory);
    EXPECT_EQ(r.nodes, e.nodes);
    EXPECT_EQ(r.transitions, e.transitions);
    EXPECT_EQ(r.safe_nodes, e.safe);
    EXPECT_EQ(r.invariant_nodes, e.invariant);
    EXPECT_EQ(r.basin_nodes, e.basin);
    EXPECT_EQ(r.j_covered, e.covered);
    EXPECT_EQ(r.windows.size(), r.nodes);
    if (e.memory == 1) EXPECT_EQ(r.out_pairs, 42u);
  }
}

TEST(MemoryReference, MemoryScalarNegativeDisturbed) {
  const Spec spec = MemoryScalarNegativeDisturbed();
  const MemoryReference r1 = ReferenceMemory(spec, 1);
  EXPECT_EQ(r1.nodes, 5u);
  EXPECT_EQ(r1.transitions, 60u);
  EXPECT_FALSE(r1.j_covered);
  const MemoryReference r2 = ReferenceMemory(spec, 2);
  EXPECT_EQ(r2.nodes, 92u);
  EXPECT_EQ(r2.transitions, 1090u);
  EXPECT_EQ(r2.safe_nodes, 30u);
  EXPECT_EQ(r2.invariant_nodes, 30u);
  EXPECT_EQ(r2.basin_nodes, 92u);
  EXPECT_TRUE(r2.j_covered);
  const MemoryReference r3 = ReferenceMemory(spec, 3);
  EXPECT_EQ(r3.nodes, 1223u);
  EXPECT_EQ(r3.transitions, 15626u);
  EXPECT_EQ(r3.safe_nodes, 522u);
  EXPECT_EQ(r3.invariant_nodes, 522u);
  EXPECT_EQ(r3.basin_nodes, 1223u);
  EXPECT_TRUE(r3.j_covered);
}


// ---------------------------------------------------------------- helpers

Rational R(long p, long q = 1) { return Rational(p, q); }

/// A 1-D spec x+ = a x + u (+ w), cells of width `step` around `offset`; K, H, J given as boxes.
Spec Scalar(Rational a, Rational step, Rational offset, std::vector<Rational> inputs, std::optional<Box> w = std::nullopt) {
  Spec spec;
  spec.name = "scalar";
  spec.A = {{a}};
  spec.B = {{Rational(1)}};
  for (const Rational& u : inputs) spec.inputs.push_back({u});
  spec.step = {step};
  spec.offset = {offset};
  spec.disturbance = std::move(w);
  spec.K = Box{{offset - 5 * step / 2}, {offset + 5 * step / 2}};
  spec.H = Box{{offset - step / 2}, {offset + step / 2}};
  spec.J = spec.H;
  return spec;
}

void ExpectSame(const MemoryReference& a, const MemoryReference& b) {
  EXPECT_EQ(a.nodes, b.nodes);
  EXPECT_EQ(a.transitions, b.transitions);
  EXPECT_EQ(a.out_pairs, b.out_pairs);
  EXPECT_EQ(a.safe_nodes, b.safe_nodes);
  EXPECT_EQ(a.invariant_nodes, b.invariant_nodes);
  EXPECT_EQ(a.basin_nodes, b.basin_nodes);
  EXPECT_EQ(a.basin_start_cells, b.basin_start_cells);
  EXPECT_EQ(a.j_covered, b.j_covered);
  EXPECT_TRUE(a.windows == b.windows);
  EXPECT_TRUE(a.successors == b.successors);
  EXPECT_TRUE(a.out == b.out);
}

WindowKey Key(std::initializer_list<std::int64_t> k) { return WindowKey(k); }

// ---------------------------------------------------------------- hand cases

// The cells an LP says the window's image meets, among cells lo..hi.
std::vector<d::Cell> MetByLp(const Spec& spec, const d::Window& w, std::uint32_t u, std::int64_t lo, std::int64_t hi) {
  std::vector<d::Cell> met;
  for (std::int64_t k = lo; k <= hi; ++k)
    if (d::MeetsLp(spec, w, u, {k})) met.push_back({k});
  return met;
}

std::vector<d::Cell> Cells(std::initializer_list<std::int64_t> ks) {
  std::vector<d::Cell> cells;
  for (auto k : ks) cells.push_back({k});
  return cells;
}

TEST(MemoryReferenceKnowledge, ImageEndingOnAFace) {
  // x+ = x + u, cells [k - 1/2, k + 1/2): cell 0's image under u = 0 is [-1/2, 1/2), which ends on
  // cell 1's (closed) lower face without including it: only cell 0 is met.
  const Spec spec = Scalar(R(1), R(1), R(0), {R(0), R(1, 2), R(-1, 2)});
  const d::Window cell0{{{0}}, {}};
  const d::Interval k = d::KnowledgeInterval(spec, cell0);
  EXPECT_EQ(k.lo, R(-1, 2));
  EXPECT_TRUE(k.lo_closed);
  EXPECT_EQ(k.hi, R(1, 2));
  EXPECT_FALSE(k.hi_closed);
  EXPECT_EQ(d::MetCells(spec, d::ImageInterval(spec, k, 0)), Cells({0}));
  EXPECT_EQ(MetByLp(spec, cell0, 0, -3, 3), Cells({0}));
  // u = 1/2: [0, 1) meets cells 0 and 1 (not 2: its face 3/2 is far); u = -1/2: [-1, 0) meets -1, 0.
  EXPECT_EQ(d::MetCells(spec, d::ImageInterval(spec, k, 1)), Cells({0, 1}));
  EXPECT_EQ(MetByLp(spec, cell0, 1, -3, 3), Cells({0, 1}));
  EXPECT_EQ(d::MetCells(spec, d::ImageInterval(spec, k, 2)), Cells({-1, 0}));
  EXPECT_EQ(MetByLp(spec, cell0, 2, -3, 3), Cells({-1, 0}));
}

TEST(MemoryReferenceKnowledge, NegativeASwapsEndsAndFlags) {
  // x+ = -x: cell 0 = [-1/2, 1/2) maps to (-1/2, 1/2]: the closed end is now on top, at cell 1's
  // lower face, so cells 0 and 1 are met; -1/2 is excluded, so cell -1 is not.
  const Spec spec = Scalar(R(-1), R(1), R(0), {R(0)});
  const d::Window cell0{{{0}}, {}};
  const d::Interval image = d::ImageInterval(spec, d::KnowledgeInterval(spec, cell0), 0);
  EXPECT_EQ(image.lo, R(-1, 2));
  EXPECT_FALSE(image.lo_closed);
  EXPECT_EQ(image.hi, R(1, 2));
  EXPECT_TRUE(image.hi_closed);
  EXPECT_EQ(d::MetCells(spec, image), Cells({0, 1}));
  EXPECT_EQ(MetByLp(spec, cell0, 0, -3, 3), Cells({0, 1}));
  // The window (0, u0, 1) knows x = 1/2 exactly (a closed point); its image -1/2 is cell 0's
  // lower face: cell 0 only, and the point is within H = [-1/2, 1/2].
  const d::Window w{{{0}, {1}}, {0}};
  const d::Interval k = d::KnowledgeInterval(spec, w);
  EXPECT_EQ(k.lo, R(1, 2));
  EXPECT_EQ(k.hi, R(1, 2));
  EXPECT_TRUE(k.lo_closed && k.hi_closed && !k.empty);
  EXPECT_EQ(d::MetCells(spec, d::ImageInterval(spec, k, 0)), Cells({0}));
  EXPECT_EQ(MetByLp(spec, w, 0, -3, 3), Cells({0}));
  EXPECT_TRUE(d::SafeLp(spec, w));
  // Node counts at L = 2: start nodes (0) has succ {(0,u,0), (0,u,1)}; the reference agrees with
  // itself by both methods.
  const MemoryReference r = ReferenceMemory(spec, 2);
  EXPECT_EQ(r.successors.at({Key({0}), 0}), (std::vector<WindowKey>{Key({0, 0, 0}), Key({0, 0, 1})}));
  EXPECT_EQ(r.successors.at({Key({0, 0, 1}), 0}), (std::vector<WindowKey>{Key({1, 0, 0})}));
  EXPECT_TRUE(r.windows.at(Key({0, 0, 1})).safe);
  EXPECT_FALSE(r.windows.at(Key({1})).safe);
  ExpectSame(r, ReferenceMemory(spec, 2, ReferenceMethod::kLinearPrograms));
}

TEST(MemoryReferenceKnowledge, StrictVersusClosedEnds) {
  // x+ = 2x: cell 0 = [-1/2, 1/2) maps to [-1, 1); the window (0, u0, 1) knows [1/2, 1) (the open
  // end stays open): its image [1, 2) meets cells 1 and 2 (not 3, whose face 5/2 is beyond).
  // The window (0, u0, -1) knows [-1, -1/2): image [-2, -1) meets cells -2 and -1.
  const Spec spec = Scalar(R(2), R(1), R(0), {R(0)});
  const d::Window up{{{0}, {1}}, {0}}, down{{{0}, {-1}}, {0}};
  const d::Interval ku = d::KnowledgeInterval(spec, up), kd = d::KnowledgeInterval(spec, down);
  EXPECT_EQ(ku.lo, R(1, 2));
  EXPECT_TRUE(ku.lo_closed);
  EXPECT_EQ(ku.hi, R(1));
  EXPECT_FALSE(ku.hi_closed);
  EXPECT_EQ(kd.lo, R(-1));
  EXPECT_TRUE(kd.lo_closed);
  EXPECT_EQ(kd.hi, R(-1, 2));
  EXPECT_FALSE(kd.hi_closed);
  EXPECT_EQ(d::MetCells(spec, d::ImageInterval(spec, ku, 0)), Cells({1, 2}));
  EXPECT_EQ(MetByLp(spec, up, 0, -4, 4), Cells({1, 2}));
  EXPECT_EQ(d::MetCells(spec, d::ImageInterval(spec, kd, 0)), Cells({-2, -1}));
  EXPECT_EQ(MetByLp(spec, down, 0, -4, 4), Cells({-2, -1}));
  // Safety against H = [-1, 1]: [1/2, 1)'s closure reaches 1 = H's upper bound: safe; against
  // H = [-1, 3/4]: not.
  Spec h = spec;
  h.H = Box{{R(-1)}, {R(1)}};
  EXPECT_TRUE(d::SafeLp(h, up));
  EXPECT_TRUE(d::SafeLp(h, down));
  h.H = Box{{R(-1)}, {R(3, 4)}};
  EXPECT_FALSE(d::SafeLp(h, up));
  h.H = Box{{R(-3, 4)}, {R(1)}};
  EXPECT_FALSE(d::SafeLp(h, down));
  // A = 0: the image is the closed point u; on a face it meets the cell above only.
  const Spec zero = Scalar(R(0), R(1), R(0), {R(1, 2), R(1, 3)});
  const d::Window c2{{{2}}, {}};
  EXPECT_EQ(d::MetCells(zero, d::ImageInterval(zero, d::KnowledgeInterval(zero, c2), 0)), Cells({1}));
  EXPECT_EQ(MetByLp(zero, c2, 0, -3, 3), Cells({1}));
  EXPECT_EQ(d::MetCells(zero, d::ImageInterval(zero, d::KnowledgeInterval(zero, c2), 1)), Cells({0}));
  EXPECT_EQ(MetByLp(zero, c2, 1, -3, 3), Cells({0}));
}

TEST(MemoryReferenceKnowledge, DisturbanceWidensBothEnds) {
  // x+ = x + w, w in [-1/4, 1/2]: cell 0 maps to [-3/4, 1): cells -1, 0, 1. With w in [0, 1/2]:
  // [-1/2, 1): cells 0 and 1. With w in [-1/2, 0]: [-1, 1/2): cells -1, 0 (1/2 stays open).
  for (const auto& [w, met] : std::vector<std::pair<Box, std::vector<d::Cell>>>{
           {Box{{R(-1, 4)}, {R(1, 2)}}, Cells({-1, 0, 1})},
           {Box{{R(0)}, {R(1, 2)}}, Cells({0, 1})},
           {Box{{R(-1, 2)}, {R(0)}}, Cells({-1, 0})},
           {Box{{R(0)}, {R(0)}}, Cells({0})}}) {
    const Spec spec = Scalar(R(1), R(1), R(0), {R(0)}, w);
    const d::Window cell0{{{0}}, {}};
    const d::Interval image = d::ImageInterval(spec, d::KnowledgeInterval(spec, cell0), 0);
    EXPECT_EQ(image.lo, R(-1, 2) + w.lower[0]);
    EXPECT_TRUE(image.lo_closed);
    EXPECT_EQ(image.hi, R(1, 2) + w.upper[0]);
    EXPECT_FALSE(image.hi_closed);
    EXPECT_EQ(d::MetCells(spec, image), met);
    EXPECT_EQ(MetByLp(spec, cell0, 0, -3, 3), met);
  }
  // A window's knowledge with a disturbance: x+ = -2x + w, w in [0, 1/4]; (0, u0, 0): cell 0 ∩
  // (-1 + 0, 1 + 1/4] = [-1/2, 1/2).  (1, u0, -2): -2·[1/2, 3/2) = (-3, -1], + W: (-3, -3/4];
  // ∩ [-5/2, -3/2) = [-5/2, -3/2).  (0, u0, 1): [1/2, 5/4] ∩ [1/2, 3/2) = [1/2, 5/4] closed.
  const Spec spec = Scalar(R(-2), R(1), R(0), {R(0)}, Box{{R(0)}, {R(1, 4)}});
  const d::Interval k = d::KnowledgeInterval(spec, d::Window{{{0}, {1}}, {0}});
  EXPECT_EQ(k.lo, R(1, 2));
  EXPECT_TRUE(k.lo_closed);
  EXPECT_EQ(k.hi, R(5, 4));
  EXPECT_TRUE(k.hi_closed);
  // Its image: -2·[1/2, 5/4] + [0, 1/4] = [-5/2, -3/4]: cells -2, -1.
  EXPECT_EQ(d::MetCells(spec, d::ImageInterval(spec, k, 0)), Cells({-2, -1}));
  EXPECT_EQ(MetByLp(spec, d::Window{{{0}, {1}}, {0}}, 0, -4, 4), Cells({-2, -1}));
}

// ---------------------------------------------------------------- intervals vs LPs, random 1-D

Spec RandomScalar(std::mt19937& rng) {
  auto pick = [&](const std::vector<Rational>& values) {
    return values[std::uniform_int_distribution<std::size_t>(0, values.size() - 1)(rng)];
  };
  Spec spec;
  spec.name = "random_scalar";
  spec.A = {{pick({R(-2), R(-3, 2), R(-1), R(-2, 3), R(0), R(1, 2), R(1), R(4, 3), R(2), R(5, 2)})}};
  spec.B = {{pick({R(1), R(1, 2), R(-1), R(2, 3)})}};
  const Rational step = pick({R(1), R(1, 3), R(1, 2), R(2, 5)});
  spec.step = {step};
  spec.offset = {pick({R(0), R(1, 7), R(-2, 9), step / 2})};
  const Rational input_step = step * pick({R(1), R(1, 2), R(1, 3), R(3, 4)});
  const int inputs = std::uniform_int_distribution<int>(1, 2)(rng);
  for (int k = -inputs; k <= inputs; ++k) spec.inputs.push_back({input_step * k});
  const int w_kind = std::uniform_int_distribution<int>(0, 3)(rng);
  if (w_kind == 1) spec.disturbance = Box{{R(0)}, {step / 4}};
  if (w_kind == 2) spec.disturbance = Box{{-step / 5}, {step / 3}};
  if (w_kind == 3) spec.disturbance = Box{{-step / 2}, {R(0)}};
  const Rational o = spec.offset[0];
  // K: 5 cells, its bounds sometimes inside a cell (inner cells: still 5 or fewer).
  spec.K = Box{{o - step * 5 / 2 - pick({R(0), step / 3})}, {o + step * 5 / 2 + pick({R(0), step / 4})}};
  spec.H = Box{{o - step * pick({R(1, 2), R(3, 2), R(1)})}, {o + step * pick({R(1, 2), R(3, 2), R(2, 3)})}};
  spec.J = Box{{o - step * pick({R(1, 2), R(1, 4), R(1)})}, {o + step * pick({R(1, 2), R(1, 3)})}};
  spec.objective = pick({R(0), R(0), R(1), R(2)}) == 0 ? Objective::kPracticalStability
                   : spec.A[0][0] > 0                 ? Objective::kInvariance
                                                      : Objective::kReach;
  return spec;
}

TEST(MemoryReferenceMethods, IntervalsAndLinearProgramsAgreeOnRandomScalars) {
  std::mt19937 rng(20240611);
  int nontrivial = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const Spec spec = RandomScalar(rng);
    for (unsigned memory : {1u, 2u, 3u}) {
      SCOPED_TRACE(::testing::Message() << "trial " << trial << " memory " << memory << " A " << spec.A[0][0]);
      const MemoryReference a = ReferenceMemory(spec, memory, ReferenceMethod::kIntervals);
      if (a.nodes > 400) continue;  // keep the LP side fast
      const MemoryReference b = ReferenceMemory(spec, memory, ReferenceMethod::kLinearPrograms);
      ExpectSame(a, b);
      nontrivial += memory > 1 && a.nodes > a.k_cells;
    }
  }
  EXPECT_GT(nontrivial, 8);
}

TEST(MemoryReferenceMethods, LinearProgramsReproduceMemoryScalar) {
  ExpectSame(ReferenceMemory(MemoryScalar(), 2), ReferenceMemory(MemoryScalar(), 2, ReferenceMethod::kLinearPrograms));
  ExpectSame(ReferenceMemory(MemoryScalarNegativeDisturbed(), 2),
             ReferenceMemory(MemoryScalarNegativeDisturbed(), 2, ReferenceMethod::kLinearPrograms));
}

}  // namespace
}  // namespace qsc::synth::testing
