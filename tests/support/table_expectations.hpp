#pragma once
// Two controller tables compared field by field, with the entry or node that differs named.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>

#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/runtime/tables/table.hpp"

namespace qsc::synth::testing {

/// Field by field: equal headers, cells, inputs and steps.
inline void ExpectSameTable(const runtime::ControllerTable& a, const runtime::ControllerTable& b) {
  EXPECT_TRUE(static_cast<const runtime::TableHeader&>(a) == static_cast<const runtime::TableHeader&>(b));
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_TRUE(std::ranges::equal(a.cell(i), b.cell(i))) << "entry " << i;
    EXPECT_EQ(a.input(i), b.input(i)) << "entry " << i;
    EXPECT_EQ(a.steps(i), b.steps(i)) << "entry " << i;
  }
}

/// Field by field: equal headers, windows, inputs, steps and next entries.
inline void ExpectSameTable(const runtime::MemoryTable& a, const runtime::MemoryTable& b) {
  EXPECT_TRUE(static_cast<const runtime::TableHeader&>(a) == static_cast<const runtime::TableHeader&>(b));
  EXPECT_EQ(a.memory, b.memory);
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  for (std::size_t v = 0; v < a.nodes.size(); ++v) {
    SCOPED_TRACE(v);
    EXPECT_EQ(a.nodes[v].cells, b.nodes[v].cells);
    EXPECT_EQ(a.nodes[v].inputs, b.nodes[v].inputs);
    EXPECT_EQ(a.nodes[v].input, b.nodes[v].input);
    EXPECT_EQ(a.nodes[v].steps, b.nodes[v].steps);
    EXPECT_EQ(a.nodes[v].next, b.nodes[v].next);
  }
}

}  // namespace qsc::synth::testing
