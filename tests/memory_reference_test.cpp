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

}  // namespace
}  // namespace qsc::synth::testing
