// The memory-L reference (tests/support/memory_reference.hpp) against numbers computed independently of
// this project, against itself (intervals vs LPs), against hand cases, and at L = 1 against the
// trusted memoryless engine.

#include "memory_reference.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <random>

#include "qsc/synth/model/spec.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"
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
      if (a.nodes > 250) continue;  // keep the LP side fast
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

// ---------------------------------------------------------------- L = 1 against the memoryless engine

void ExpectMemorylessAgrees(const Spec& spec) {
  const MemoryReference r = ReferenceMemory(spec, 1);
  SynthesisOptions memoryless = WithoutCertificate();
  memoryless.memory = 1;
  const SynthesisResult e = Synthesize(spec, memoryless);
  ASSERT_EQ(r.k_cells, e.abstraction_summary.cells);
  EXPECT_EQ(r.nodes, e.abstraction_summary.cells);
  EXPECT_EQ(r.transitions, e.abstraction_summary.transitions);
  EXPECT_EQ(r.out_pairs, e.abstraction_summary.out_pairs);
  const Grid& grid = e.abstraction.grid();
  std::uint64_t safe = 0, inv = 0, basin = 0;
  for (std::uint32_t c = 0; c < grid.size(); ++c) {
    const NodeFacts& f = r.windows.at(grid.Index(c));
    EXPECT_EQ(f.safe, e.h[c] != 0);
    EXPECT_EQ(f.invariant, e.fixpoint.invariant[c] != 0);
    EXPECT_EQ(f.basin, e.fixpoint.basin[c] != 0);
    safe += e.h[c] != 0;
    inv += e.fixpoint.invariant[c] != 0;
    basin += e.fixpoint.basin[c] != 0;
  }
  EXPECT_EQ(r.safe_nodes, safe);
  EXPECT_EQ(r.invariant_nodes, inv);
  EXPECT_EQ(r.basin_nodes, basin);
  EXPECT_EQ(r.basin_start_cells, basin);
  EXPECT_EQ(r.j_cells, e.sets.j_cells);
  EXPECT_EQ(r.j_covered, e.realizable);
}

TEST(MemoryReferenceMemoryless, AgreesWithTheEngineAtMemoryOne) {
  ExpectMemorylessAgrees(MemoryScalar());
  ExpectMemorylessAgrees(MemoryScalarNegativeDisturbed());
  std::mt19937 rng(7);
  for (int trial = 0; trial < 10; ++trial) {
    SCOPED_TRACE(trial);
    ExpectMemorylessAgrees(RandomScalar(rng));
  }
  for (std::size_t n : {1u, 2u}) {
    std::mt19937 rng2(100 + n);
    for (int trial = 0; trial < (n == 1 ? 8 : 3); ++trial) {
      Spec spec = RandomSpec(rng2, n);
      if (n == 2 && spec.inputs.size() > 5) spec.inputs.resize(5);  // keep the LPs few
      SCOPED_TRACE(::testing::Message() << "n " << n << " trial " << trial);
      ExpectMemorylessAgrees(spec);
    }
  }
}

// ---------------------------------------------------------------- numerical corners

// Specs at the edges of the number range and of the geometry: the engine agrees with the
// reference at L = 1 (intervals in 1-D, exact LPs in 2-D, none of the engine's code), and its
// table passes the certificate with the reference's verdict.
void ExpectCornerAgrees(const std::string& json) {
  const Spec spec = ParseSpec(json);
  SCOPED_TRACE(spec.name);
  ExpectMemorylessAgrees(spec);
  const SynthesisResult certified = Synthesize(spec, SynthesisOptions{});
  ASSERT_TRUE(certified.certificate_checked);
  EXPECT_TRUE(certified.certificate.ok) << certified.certificate.failure;
  EXPECT_EQ(certified.certificate.j_covered, ReferenceMemory(spec, 1).j_covered);
}

std::string Scalar(const std::string& name, const std::string& a, const std::string& scale) {
  // memory_scalar's shape (x+ = a x + u) with every length multiplied by `scale`.
  return R"({"qsc": 1, "name": ")" + name + R"(", "system": {"A": [[)" + a + R"(]], "B": [[1]]},
    "input": {"uniform": {"step": ["0.5e)" + scale + R"("], "lower": ["-3e)" + scale + R"("], "upper": ["3e)" + scale +
         R"("]}},
    "output": {"step": ["1e)" + scale + R"("]},
    "sets": {"K": {"hypercube": "2.5e)" + scale + R"("}, "H": {"hypercube": "1e)" + scale + R"("},
             "J": {"hypercube": "0.5e)" + scale + R"("}}})";
}

std::string Planar(const std::string& name, const std::string& a, const std::string& b, const std::string& input,
                   const std::string& output, const std::string& sets) {
  return R"({"qsc": 1, "name": ")" + name + R"(", "system": {"A": )" + a + R"(, "B": )" + b + R"(},
    "input": )" + input + R"(, "output": )" + output + R"(, "sets": )" + sets + "}";
}

TEST(NumericalCorners, TinyAndHugeMagnitudes) {
  for (const char* scale : {"-12", "12"}) {
    ExpectCornerAgrees(Scalar(std::string("unstable_1e") + scale, "2", scale));   // unrealizable
    ExpectCornerAgrees(Scalar(std::string("stable_1e") + scale, "0.5", scale));   // realizable
    ExpectCornerAgrees(Scalar(std::string("flip_1e") + scale, "-1.5", scale));
  }
}

TEST(NumericalCorners, NearlySingularAndSingularA) {
  const std::string input = R"({"uniform": {"step": [0.5], "lower": [-1], "upper": [1]}})";
  const std::string output = R"({"step": [0.5, 0.5]})";
  const std::string sets = R"({"K": {"hypercube": 1.25}, "H": {"hypercube": 0.75}, "J": {"hypercube": 0.25}})";
  ExpectCornerAgrees(Planar("nearly_singular", R"([[0.5, 0.5], [0.5, "0.500000001"]])", "[[1], [0]]", input, output, sets));
  ExpectCornerAgrees(Planar("singular", "[[0.5, 0.5], [0.5, 0.5]]", "[[1], [0]]", input, output, sets));
  ExpectCornerAgrees(Planar("zero_A", "[[0, 0], [0, 0]]", "[[1], [1]]", input, output, sets));
}

TEST(NumericalCorners, ZeroRowsAndColumnsInB) {
  const std::string output = R"({"step": [0.5, 0.5]})";
  const std::string sets = R"({"K": {"hypercube": 1.25}, "H": {"hypercube": 0.75}, "J": {"hypercube": 0.25}})";
  const std::string a = "[[0.5, 0.25], [0, 0.5]]";
  ExpectCornerAgrees(Planar("zero_row", a, "[[0], [1]]", R"({"uniform": {"step": [0.5], "lower": [-1], "upper": [1]}})",
                            output, sets));
  ExpectCornerAgrees(Planar("zero_column", a, "[[1, 0], [0, 0]]",
                            R"({"values": [[-0.5, 0], [0, 0], [0.5, 0], [0, 1], [0, -1]]})", output, sets));
}

TEST(NumericalCorners, OneCellKAndAnAlphabetNoCellCanUse) {
  ExpectCornerAgrees(R"({"qsc": 1, "name": "one_cell", "system": {"A": [[0.5]], "B": [[1]]},
    "input": {"values": [[0]]}, "output": {"step": [1]},
    "sets": {"K": {"hypercube": 0.5}, "H": {"hypercube": 0.5}, "J": {"hypercube": 0.25}}})");
  ExpectCornerAgrees(R"({"qsc": 1, "name": "useless_alphabet", "system": {"A": [[0.5]], "B": [[1]]},
    "input": {"values": [[-100], [100]]}, "output": {"step": [1]},
    "sets": {"K": {"hypercube": 2.5}, "H": {"hypercube": 1.5}, "J": {"hypercube": 0.5}}})");
}

TEST(NumericalCorners, StepsNotDividingTheBoxesAndAHalfCellOffset) {
  const std::string a = "[[0, 1], [-0.5, 1]]";
  const std::string input = R"({"uniform": {"step": [0.5], "lower": [-1], "upper": [1]}})";
  ExpectCornerAgrees(Planar("ragged_boxes", a, "[[0], [1]]", input, R"({"step": [0.5, 0.5]})",
                            R"({"K": {"hypercube": 1.3}, "H": {"lower": [-0.7, -0.6], "upper": [0.8, 0.55]},
                                "J": {"hypercube": 0.3}})"));
  ExpectCornerAgrees(Planar("half_cell_offset", a, "[[0], [1]]", input, R"({"step": [0.5, 0.5], "offset": [0.25, 0.25]})",
                            R"({"K": {"hypercube": 1.5}, "H": {"hypercube": 0.5}, "J": {"hypercube": 0.25}})"));
}

// ---------------------------------------------------------------- 2-D at L = 2

/// A double integrator sampled at τ = 1/2 with a coarse velocity grid: 7 × 3 = 21 cells. Without
/// memory no J cell is controllable; with the last cell and input (L = 2) every J cell is.
Spec DoubleIntegrator() { return ReadSpec(QSC_SOURCE_DIR "/specs/memory_coarse_velocity.json"); }

// Concrete runs: from sample states of each K cell, random inputs and disturbances (W's vertices
// and its centre), every window met is a node, every concrete next cell is a successor of the
// window's pair or the pair is out (next cell outside K), and a safe node's state lies in H.
void ExpectSoundOnSamples(const Spec& spec, const MemoryReference& r, unsigned memory, std::mt19937& rng, int runs) {
  const d::Range k = d::InnerRange(spec, spec.K);
  std::vector<RationalVector> ws = DisturbanceSamples(spec);
  if (spec.disturbance) {
    RationalVector centre;
    for (std::size_t i = 0; i < spec.n(); ++i) centre.push_back((spec.disturbance->lower[i] + spec.disturbance->upper[i]) / 2);
    ws.push_back(centre);
  }
  std::uniform_int_distribution<std::uint32_t> input(0, static_cast<std::uint32_t>(spec.inputs.size()) - 1);
  std::uniform_int_distribution<std::size_t> wpick(0, ws.size() - 1);
  int steps = 0;
  for (const d::Cell& c : k.Cells())
    for (const RationalVector& start : CellSamples(spec, c)) {
      if (spec.n() > 1 && std::uniform_int_distribution<int>(0, 3)(rng) != 0) continue;
      for (int run = 0; run < runs; ++run) {
        RationalVector x = start;
        d::Window window{{c}, {}};
        for (int t = 0; t < 6; ++t) {
          const WindowKey key = window.Key();
          ASSERT_TRUE(r.windows.count(key));
          if (r.windows.at(key).safe)
            for (std::size_t i = 0; i < spec.n(); ++i) {
              EXPECT_GE(x[i], spec.H.lower[i]);
              EXPECT_LE(x[i], spec.H.upper[i]);
            }
          const std::uint32_t u = input(rng);
          x = Image(spec, x, u, ws[wpick(rng)]);
          const CellIndex next = ExactCell(spec, x);
          ++steps;
          if (r.out.count({key, u})) break;
          ASSERT_TRUE(k.Contains(next)) << "a pair that is not out left K";
          const d::Window after = window.Extended(u, next, memory);
          const auto& succ = r.successors.at({key, u});
          ASSERT_TRUE(std::binary_search(succ.begin(), succ.end(), after.Key()));
          window = after;
        }
      }
    }
  EXPECT_GT(steps, 20);
}

// Knowledge only shrinks with a longer window: a node whose last L - 1 cells form a node of the
// memory-(L-1) abstraction in its invariant (basin) is in the invariant (basin) at L; at L = 1,
// the last cell alone.
void ExpectRefines(const MemoryReference& longer, const MemoryReference& shorter, std::size_t n, unsigned shorter_memory) {
  int checked = 0;
  for (const auto& [key, facts] : longer.windows) {
    const std::size_t cells = (key.size() + 1) / (n + 1);
    const std::size_t keep = std::min<std::size_t>(cells, shorter_memory);
    const WindowKey suffix(key.end() - static_cast<std::ptrdiff_t>(keep * (n + 1) - 1), key.end());
    const auto it = shorter.windows.find(suffix);
    if (it == shorter.windows.end()) continue;
    ++checked;
    if (it->second.safe) EXPECT_TRUE(facts.safe);
    if (it->second.invariant) EXPECT_TRUE(facts.invariant);
    if (it->second.basin) EXPECT_TRUE(facts.basin);
  }
  EXPECT_GT(checked, 0);
}

TEST(MemoryReferenceTwoDimensional, DoubleIntegratorAtMemoryTwo) {
  const Spec spec = DoubleIntegrator();
  const MemoryReference r1 = ReferenceMemory(spec, 1);
  const MemoryReference r2 = ReferenceMemory(spec, 2);
  EXPECT_EQ(r1.k_cells, 21u);
  EXPECT_EQ(r1.nodes, 21u);
  EXPECT_EQ(r1.j_cells, 3u);
  EXPECT_EQ(r1.basin_nodes, 0u);
  EXPECT_FALSE(r1.j_covered);
  EXPECT_TRUE(r2.j_covered);
  // This reference's own values (regression, not computed independently): the memoryless ones
  // are checked against the engine below.
  EXPECT_EQ(r1.transitions, 145u);
  EXPECT_EQ(r1.out_pairs, 28u);
  EXPECT_EQ(r1.safe_nodes, 9u);
  EXPECT_EQ(r2.nodes, 230u);
  EXPECT_EQ(r2.transitions, 1052u);
  EXPECT_EQ(r2.out_pairs, 162u);
  EXPECT_EQ(r2.safe_nodes, 114u);
  EXPECT_EQ(r2.invariant_nodes, 64u);
  EXPECT_EQ(r2.basin_nodes, 186u);
  EXPECT_EQ(r2.basin_start_cells, 13u);
  ExpectMemorylessAgrees(spec);
  ExpectRefines(r2, r1, 2, 1);
  std::mt19937 rng(5);
  ExpectSoundOnSamples(spec, r1, 1, rng, 2);
  ExpectSoundOnSamples(spec, r2, 2, rng, 2);
  for (const auto& [pair, succ] : r2.successors)
    for (const WindowKey& t : succ) EXPECT_TRUE(r2.windows.count(t));
  EXPECT_EQ(r2.successors.size() + r2.out.size(), r2.nodes * spec.inputs.size());
}

// A diagonal A with a box W decouples: a window's knowledge is the product of its projections'
// knowledges, so the LP method in 2-D must give, for every node, the product of the 1-D interval
// method's met cells per axis, and safety as the conjunction of the axes'.
TEST(MemoryReferenceTwoDimensional, DecoupledSystemMatchesIntervalsPerAxis) {
  const Spec spec = ParseSpec(R"({"qsc": 1, "name": "decoupled",
    "system": {"A": [[-1.5, 0], [0, 0.5]], "B": [[1, 0], [0.5, 1]],
               "disturbance": {"lower": [0, -0.125], "upper": [0.125, 0.25]}},
    "input": {"values": [[0, 0], [0.5, -0.5], [-0.5, 0.25], [0.25, 0.5]]},
    "output": {"step": [0.5, 1], "offset": [0.125, 0]},
    "sets": {"K": {"lower": [-1.125, -1.5], "upper": [1.375, 1.5]},
             "H": {"lower": [-0.625, -0.5], "upper": [0.875, 0.5]},
             "J": {"hypercube": 0.25}}})");
  const MemoryReference r = ReferenceMemory(spec, 2);
  const d::Range k = d::InnerRange(spec, spec.K);
  // The 1-D system of axis i: x+ = A_ii x + v + w_i, with v the input's (B u)_i, same indices.
  std::vector<Spec> axis(2);
  for (std::size_t i = 0; i < 2; ++i) {
    Spec& a = axis[i];
    a.A = {{spec.A[i][i]}};
    a.B = {{Rational(1)}};
    for (std::uint32_t u = 0; u < spec.inputs.size(); ++u) a.inputs.push_back({d::InputImage(spec, u)[i]});
    a.step = {spec.step[i]};
    a.offset = {spec.offset[i]};
    a.disturbance = Box{{spec.disturbance->lower[i]}, {spec.disturbance->upper[i]}};
    a.K = Box{{spec.K.lower[i]}, {spec.K.upper[i]}};
    a.H = Box{{spec.H.lower[i]}, {spec.H.upper[i]}};
    a.J = a.H;
  }
  int compared = 0;
  for (const auto& [key, facts] : r.windows) {
    d::Window w;
    for (std::size_t p = 0; p < key.size(); p += 3) {
      w.cells.push_back({key[p], key[p + 1]});
      if (p + 2 < key.size()) w.inputs.push_back(static_cast<std::uint32_t>(key[p + 2]));
    }
    bool safe = true;
    std::vector<d::Interval> know;
    for (std::size_t i = 0; i < 2; ++i) {
      d::Window wi;
      for (const d::Cell& c : w.cells) wi.cells.push_back({c[i]});
      wi.inputs = w.inputs;
      know.push_back(d::KnowledgeInterval(axis[i], wi));
      ASSERT_FALSE(know.back().empty);
      safe = safe && know.back().lo >= axis[i].H.lower[0] && know.back().hi <= axis[i].H.upper[0];
    }
    EXPECT_EQ(facts.safe, safe);
    for (std::uint32_t u = 0; u < spec.inputs.size(); ++u) {
      std::vector<d::Cell> met;
      for (const d::Cell& a : d::MetCells(axis[0], d::ImageInterval(axis[0], know[0], u)))
        for (const d::Cell& b : d::MetCells(axis[1], d::ImageInterval(axis[1], know[1], u))) met.push_back({a[0], b[0]});
      bool out = false;
      std::vector<WindowKey> succ;
      for (const d::Cell& c : met) {
        out = out || !k.Contains(c);
        succ.push_back(w.Extended(u, c, 2).Key());
      }
      std::sort(succ.begin(), succ.end());
      EXPECT_EQ(r.out.count({key, u}) == 1, out);
      if (!out) EXPECT_EQ(r.successors.at({key, u}), succ);
      ++compared;
    }
  }
  EXPECT_GT(r.nodes, r.k_cells);
  EXPECT_GT(compared, 100);
}

TEST(MemoryReferenceScalar, SoundOnSamplesAndRefinesWithMemory) {
  for (const Spec& spec : {MemoryScalar(), MemoryScalarNegativeDisturbed()}) {
    const MemoryReference r1 = ReferenceMemory(spec, 1), r2 = ReferenceMemory(spec, 2), r3 = ReferenceMemory(spec, 3);
    ExpectRefines(r2, r1, 1, 1);
    ExpectRefines(r3, r2, 1, 2);
    std::mt19937 rng(11);
    ExpectSoundOnSamples(spec, r2, 2, rng, 3);
    ExpectSoundOnSamples(spec, r3, 3, rng, 3);
  }
  std::mt19937 rng(3);
  for (int trial = 0; trial < 6; ++trial) {
    const Spec spec = RandomScalar(rng);
    const MemoryReference r1 = ReferenceMemory(spec, 1), r2 = ReferenceMemory(spec, 2), r3 = ReferenceMemory(spec, 3);
    ExpectRefines(r2, r1, 1, 1);
    ExpectRefines(r3, r2, 1, 2);
    ExpectSoundOnSamples(spec, r3, 3, rng, 2);
  }
}

}  // namespace
}  // namespace qsc::synth::testing
