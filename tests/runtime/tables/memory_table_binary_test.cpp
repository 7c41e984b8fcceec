// The memory table's .qsct file: round trip of tables built from the independent reference, every
// truncation and corruption refused, every invalid table refused with a message naming what is
// wrong, and ReadAnyController on it.

#include "qsc/runtime/tables/memory_table_binary.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

#include "memory_table_builder.hpp"
#include "qsc/runtime/tables/table_binary.hpp"
#include "test_support.hpp"

namespace qsc::runtime {
namespace {

namespace testing = synth::testing;

const std::string kSpecs = std::string(QSC_SOURCE_DIR) + "/specs/";

using testing::Resealed;

std::string Error(const std::function<void()>& parse) {
  try {
    parse();
  } catch (const TableError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(MemoryControllerBinary, ReferenceTablesRoundTrip) {
  const std::vector<std::pair<synth::Spec, unsigned>> specs = {{synth::ReadSpec(kSpecs + "memory_scalar.json"), 2},
                                                               {synth::ReadSpec(kSpecs + "memory_scalar.json"), 3},
                                                               {synth::ReadSpec(kSpecs + "memory_coarse_velocity.json"), 2},
                                                               {testing::MemoryScalarReach(), 2}};
  std::size_t no_input = 0;
  for (const auto& [spec, memory] : specs) {
    SCOPED_TRACE(spec.name + " at memory " + std::to_string(memory));
    const MemoryTable table = testing::ReferenceMemoryTable(spec, memory);
    ASSERT_GT(table.nodes.size(), 10u);
    const std::string bytes = MemoryControllerBinary(table);
    const MemoryTable back = ParseMemoryControllerBinary(bytes);
    testing::ExpectSameTable(back, table);
    EXPECT_EQ(MemoryControllerBinary(back), bytes);
    for (std::uint32_t v = 0; v < table.nodes.size(); ++v) {
      if (table.nodes[v].cells.size() == spec.n()) EXPECT_EQ(back.Start(table.nodes[v].cells), v);
      no_input += table.nodes[v].input < 0;
    }
  }
  EXPECT_GT(no_input, 0u);  // the reach table's target nodes
}

// No step bound, no input, cells at the ends of the int64 range, a node without next nodes, and
// the empty table.
TEST(MemoryControllerBinary, SentinelsAndExtremesRoundTrip) {
  MemoryTable table = testing::HandMemoryTable();
  constexpr std::int64_t kMin = std::numeric_limits<std::int64_t>::min(), kMax = std::numeric_limits<std::int64_t>::max();
  table.nodes.push_back({{kMin}, {}, -1, std::nullopt, {{{kMin}, 4}, {{kMax}, 5}}});
  table.nodes.push_back({{kMin, kMax}, {12}, 0, 0xFFFFFFFEu, {}});
  table.nodes.push_back({{kMin, 0, kMax}, {0, 12}, 3, 7, {{{0}, 0}}});
  table.memory = 3;
  ASSERT_TRUE(table.Index());
  testing::ExpectSameTable(ParseMemoryControllerBinary(MemoryControllerBinary(table)), table);
  table.nodes.clear();
  ASSERT_TRUE(table.Index());
  const MemoryTable empty = ParseMemoryControllerBinary(MemoryControllerBinary(table));
  testing::ExpectSameTable(empty, table);
  EXPECT_EQ(empty.Start(std::vector<std::int64_t>{0}), MemoryTable::kNone);
}

// The checksum covers every byte: each prefix of the file and each flipped bit is refused.
TEST(MemoryControllerBinary, RefusesEveryTruncationAndCorruption) {
  const std::string bytes = MemoryControllerBinary(testing::ReferenceMemoryTable(synth::ReadSpec(kSpecs + "memory_scalar.json"), 2));
  ASSERT_NO_THROW(ParseMemoryControllerBinary(bytes));
  std::size_t refused = 0;
  for (std::size_t size = 0; size < bytes.size(); ++size)
    refused += Error([&] { ParseMemoryControllerBinary(std::string_view(bytes).substr(0, size)); }) != "(accepted)";
  EXPECT_EQ(refused, bytes.size());
  refused = 0;
  for (std::size_t at = 0; at < bytes.size(); ++at) {
    std::string corrupted = bytes;
    corrupted[at] = static_cast<char>(corrupted[at] ^ (1 << (at % 8)));
    refused += Error([&] { ParseMemoryControllerBinary(corrupted); }) != "(accepted)";
  }
  EXPECT_EQ(refused, bytes.size());
  EXPECT_NE(Error([&] { ParseMemoryControllerBinary(bytes.substr(0, bytes.size() - 1)); }).find("qsct: checksum mismatch"),
            std::string::npos);
  EXPECT_NE(Error([] { ParseMemoryControllerBinary(""); }).find("qsct: not a .qsct file (bad magic)"), std::string::npos);
}

// Edits of the layout under a valid checksum, each refused with its message. The hand table's
// file ends, before its checksum, with 8 bytes of memory and node count, 80 of nodes (three of
// one cell, 17 bytes each, and one of two cells, 29), 40 of next_begin and 60 of 5 next entries.
TEST(MemoryControllerBinary, RefusesLayoutErrors) {
  const std::string good = MemoryControllerBinary(testing::HandMemoryTable());
  const std::size_t memory_at = good.size() - 8 - 188, begin_at = memory_at + 8 + 80;
  std::uint32_t memory;
  std::memcpy(&memory, &good[memory_at], 4);
  ASSERT_EQ(memory, 2u);
  auto edited = [&](std::size_t at, auto value) {
    std::string bytes = good;
    std::memcpy(&bytes[at], &value, sizeof value);
    return Error([&] { ParseMemoryControllerBinary(Resealed(bytes)); });
  };
  struct Case {
    const char* name;
    std::string error;
    const char* message;
  };
  std::string longer = good;
  longer.insert(longer.size() - 8, 1, '\0');
  const std::vector<Case> cases = {
      {"magic", edited(0, 'X'), "qsct: not a .qsct file (bad magic)"},
      {"unknown version", edited(4, std::uint32_t{3}), "qsct: unsupported version 3"},
      {"a table of cells' version", edited(4, std::uint32_t{1}),
       "qsct: a table of cells (version 1), not a memory table (version 2)"},
      {"no dimension", edited(8, std::uint32_t{0}), "qsct: implausible dimensions"},
      {"memory 0", edited(memory_at, std::uint32_t{0}), "qsct: memory 0, expected 1 to 8"},
      {"memory 9", edited(memory_at, std::uint32_t{9}), "qsct: memory 9, expected 1 to 8"},
      {"more nodes than bytes", edited(memory_at + 4, std::uint32_t{0xFFFFFFFF}),
       "qsct: truncated (fewer bytes than 4294967295 nodes need)"},
      {"window of no cell", edited(memory_at + 8, std::uint8_t{0}), "qsct: node 0: a window of 0 cells, expected 1 to 2"},
      {"window beyond the memory", edited(memory_at + 8, std::uint8_t{3}), "qsct: node 0: a window of 3 cells, expected 1 to 2"},
      {"input out of range", edited(memory_at + 9, std::int32_t{13}), "qsct: node 0: input index out of range"},
      {"input below -1", edited(memory_at + 9, std::int32_t{-2}), "qsct: node 0: input index out of range"},
      {"window input out of range", edited(memory_at + 8 + 3 * 17 + 25, std::uint32_t{13}),
       "qsct: node 3: window input index out of range"},
      {"next_begin not from 0", edited(begin_at, std::uint64_t{1}), "qsct: next_begin does not ascend from 0"},
      {"next_begin descending", edited(begin_at + 8, std::uint64_t{5}), "qsct: next_begin does not ascend from 0"},
      {"more next entries than bytes", edited(begin_at + 32, std::uint64_t{6}), "qsct: wrong size for 6 next entries"},
      {"a byte too many", Error([&] { ParseMemoryControllerBinary(Resealed(longer)); }), "qsct: wrong size for 5 next entries"},
      {"next node out of range", edited(begin_at + 40 + 8, std::uint32_t{4}), "qsct: node 0: next node 4 out of range"},
      {"repeated next cell", edited(begin_at + 40 + 12, std::int64_t{-1}), "qsct: node 0: next cells must be sorted and distinct"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    EXPECT_NE(c.error.find(c.message), std::string::npos) << c.error;
  }
  EXPECT_EQ(Error([&] { ParseMemoryControllerBinary(good); }), "(accepted)");
  EXPECT_NE(Error([&] { ParseControllerBinary(good); }).find("qsct: a memory table (version 2), not a table of cells (version 1)"),
            std::string::npos);
}

// Tables the writer writes as given, refused by the reader as the JSON reader refuses them.
TEST(MemoryControllerBinary, RefusesInvalidTables) {
  struct Case {
    const char* name;
    std::function<void(MemoryTable&)> edit;
    const char* message;
  };
  const std::vector<Case> cases = {
      {"unsorted next", [](MemoryTable& t) { std::swap(t.nodes[0].next[0], t.nodes[0].next[2]); },
       "qsct: node 0: next cells must be sorted and distinct"},
      {"two start nodes for one cell", [](MemoryTable& t) { t.nodes[2].cells = {0}; },
       "qsct: nodes: two start nodes for one cell (nodes 0 and 2)"},
      {"two nodes for one window", [](MemoryTable& t) { t.nodes.push_back(t.nodes[3]); },
       "qsct: nodes: two nodes for one window (nodes 3 and 4)"},
      {"a double not its exact value", [](MemoryTable& t) { t.inputs[6][0] = 0.5; },
       "$.inputs[6][0]: 0.5 is not the nearest double of its exact value 0"},
      {"an exact step that is no number", [](MemoryTable& t) { t.step_exact[0] = "one"; },
       "$.grid.step_exact[0]: \"one\" is not an exact number"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    MemoryTable table = testing::HandMemoryTable();
    c.edit(table);
    const std::string error = Error([&] { ParseMemoryControllerBinary(MemoryControllerBinary(table)); });
    EXPECT_NE(error.find(c.message), std::string::npos) << error;
  }
}

// ReadAnyController reads memory tables from .qsct files as from controller.json, and
// ReadController (tables of cells only) refuses them.
TEST(MemoryControllerBinary, ReadAnyControllerReadsMemoryFiles) {
  const MemoryTable table = testing::ReferenceMemoryTable(synth::ReadSpec(kSpecs + "memory_scalar.json"), 2);
  const auto dir = std::filesystem::temp_directory_path();
  const auto json = dir / ("qsc_memory_" + std::to_string(::getpid()) + ".json");
  const auto binary = dir / ("qsc_memory_" + std::to_string(::getpid()) + ".qsct");
  std::ofstream(json) << MemoryControllerJson(table);
  std::ofstream(binary, std::ios::binary) << MemoryControllerBinary(table);
  const auto from_json = ReadAnyController(json), from_binary = ReadAnyController(binary);
  ASSERT_TRUE(std::holds_alternative<MemoryTable>(from_binary));
  ASSERT_TRUE(std::holds_alternative<MemoryTable>(from_json));
  testing::ExpectSameTable(std::get<MemoryTable>(from_binary), table);
  testing::ExpectSameTable(std::get<MemoryTable>(from_json), std::get<MemoryTable>(from_binary));
  EXPECT_NE(Error([&] { ReadController(binary); }).find("$.memory: a controller with memory 2"), std::string::npos);
  std::filesystem::remove(json);
  std::filesystem::remove(binary);
}

}  // namespace
}  // namespace qsc::runtime
