// The memory controller table: its controller.json writer and reader (round trip, errors naming the
// JSON path) and the machine's lookups (Start, Next).

#include "qsc/runtime/tables/memory_table.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <nlohmann/json.hpp>

#include "memory_table_builder.hpp"

namespace qsc::runtime {
namespace {

namespace testing = synth::testing;

const std::string kSpecs = std::string(QSC_SOURCE_DIR) + "/specs/";

TEST(MemoryTable, StartAndNextFollowTheWindows) {
  const MemoryTable table = testing::HandMemoryTable();
  const std::vector<std::int64_t> minus{-1}, zero{0}, one{1}, two{2};
  EXPECT_EQ(table.Start(zero), 0u);
  EXPECT_EQ(table.Start(minus), 1u);
  EXPECT_EQ(table.Start(one), 2u);
  EXPECT_EQ(table.Start(two), MemoryTable::kNone);  // no start node
  EXPECT_EQ(table.Next(0, minus), 1u);
  EXPECT_EQ(table.Next(0, zero), 0u);
  EXPECT_EQ(table.Next(0, one), 3u);  // the two-cell window, not the start node of cell 1
  EXPECT_EQ(table.Next(0, two), MemoryTable::kNone);
  EXPECT_EQ(table.Next(1, minus), MemoryTable::kNone);
  EXPECT_EQ(table.Next(3, zero), MemoryTable::kNone);  // a node without successors
  EXPECT_EQ(ControllerMemory(MemoryControllerJson(table)), 2u);
}

TEST(MemoryTable, JsonRoundTrip) {
  const MemoryTable hand = testing::HandMemoryTable();
  const std::string text = MemoryControllerJson(hand);
  const MemoryTable parsed = ParseMemoryControllerJson(text);
  testing::ExpectSameTable(parsed, hand);
  EXPECT_EQ(MemoryControllerJson(parsed), text);
  EXPECT_EQ(parsed.Start(std::vector<std::int64_t>{1}), 2u);
  // Tables from the reference at memory 2 and 3.
  for (const unsigned memory : {2u, 3u}) {
    SCOPED_TRACE(memory);
    const MemoryTable table = testing::ReferenceMemoryTable(synth::ReadSpec(kSpecs + "memory_scalar.json"), memory);
    ASSERT_GT(table.nodes.size(), 10u);
    const std::string json = MemoryControllerJson(table);
    EXPECT_EQ(ControllerMemory(json), memory);
    const MemoryTable back = ParseMemoryControllerJson(json);
    testing::ExpectSameTable(back, table);
    EXPECT_EQ(MemoryControllerJson(back), json);
    for (std::uint32_t v = 0; v < table.nodes.size(); ++v)
      if (table.nodes[v].cells.size() == 1) EXPECT_EQ(back.Start(table.nodes[v].cells), v);
  }
}

TEST(MemoryTable, ControllerMemoryOfTables) {
  EXPECT_EQ(ControllerMemory(R"({"qsc_controller": 1, "cells": []})"), 1u);
  EXPECT_EQ(ControllerMemory(R"({"qsc_controller": 1, "memory": 3})"), 3u);
  EXPECT_THROW(ControllerMemory(R"({"memory": 0})"), TableError);
  EXPECT_THROW(ControllerMemory(R"({"memory": "2"})"), TableError);
  EXPECT_THROW(ControllerMemory("{"), TableError);
}

// Each edit of the hand table's JSON is refused with a message naming its JSON path.
TEST(MemoryTable, ReaderErrorsNameTheJsonPath) {
  const nlohmann::json good = nlohmann::json::parse(MemoryControllerJson(testing::HandMemoryTable()));
  auto error = [&](const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = good;
    edit(j);
    try {
      ParseMemoryControllerJson(j.dump());
    } catch (const TableError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  struct Case {
    const char* name;
    std::function<void(nlohmann::json&)> edit;
    const char* message;
  };
  const std::vector<Case> cases = {
      {"window of even length", [](nlohmann::json& j) { j["nodes"][3]["window"] = {{0}, 6}; },
       "$.nodes[3].window: expected cell, input, cell, ... with at most 2 cells"},
      {"window longer than the memory", [](nlohmann::json& j) { j["nodes"][3]["window"] = {{0}, 6, {1}, 6, {1}}; },
       "$.nodes[3].window: expected cell, input, cell, ... with at most 2 cells"},
      {"window cell of another dimension", [](nlohmann::json& j) { j["nodes"][3]["window"][2] = {1, 0}; },
       "$.nodes[3].window[2]: expected a cell of 1 integers"},
      {"window input out of range", [](nlohmann::json& j) { j["nodes"][3]["window"][1] = 13; },
       "$.nodes[3].window[1]: expected an index into inputs"},
      {"input out of range", [](nlohmann::json& j) { j["nodes"][1]["input"] = 13; },
       "$.nodes[1].input: expected an index into inputs, or -1"},
      {"input below -1", [](nlohmann::json& j) { j["nodes"][1]["input"] = -2; }, "$.nodes[1].input: expected an index"},
      {"next node out of range", [](nlohmann::json& j) { j["nodes"][0]["next"][2][1] = 4; },
       "$.nodes[0].next[2]: expected [cell, node] with a node index below 4"},
      {"next not a pair", [](nlohmann::json& j) { j["nodes"][0]["next"][1] = {{0}}; }, "$.nodes[0].next[1]: expected [cell, node]"},
      {"next cell of another dimension", [](nlohmann::json& j) { j["nodes"][0]["next"][1][0] = {0, 0}; },
       "$.nodes[0].next[1][0]: expected a cell of 1 integers"},
      {"unsorted next",
       [](nlohmann::json& j) { std::swap(j["nodes"][0]["next"][0], j["nodes"][0]["next"][2]); },
       "$.nodes[0].next: cells must be sorted and distinct"},
      {"repeated next cell", [](nlohmann::json& j) { j["nodes"][0]["next"][1][0] = {-1}; },
       "$.nodes[0].next: cells must be sorted and distinct"},
      {"two start nodes for one cell", [](nlohmann::json& j) { j["nodes"][2]["window"] = {{0}}; },
       "$.nodes: two start nodes for one cell (nodes 0 and 2)"},
      {"two nodes for one window", [](nlohmann::json& j) { j["nodes"].push_back(j["nodes"][3]); },
       "$.nodes: two nodes for one window (nodes 3 and 4)"},
      {"bad steps", [](nlohmann::json& j) { j["nodes"][0]["steps"] = -1; }, "$.nodes[0].steps: expected a non-negative"},
      {"no nodes", [](nlohmann::json& j) { j.erase("nodes"); }, "$.nodes: expected an array"},
      {"a double not its exact value", [](nlohmann::json& j) { j["inputs"][6][0] = 0.5; },
       "$.inputs[6][0]: 0.5 is not the nearest double of its exact value 0"},
      {"a step not its exact value", [](nlohmann::json& j) { j["grid"]["step"][0] = 1.5; },
       "$.grid.step[0]: 1.5 is not the nearest double of its exact value 1"},
      {"not a table", [](nlohmann::json& j) { j["qsc_controller"] = 2; }, "$.qsc_controller"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string message = error(c.edit);
    EXPECT_NE(message.find(c.message), std::string::npos) << message;
  }
  EXPECT_EQ(error([](nlohmann::json&) {}), "(accepted)");
}

}  // namespace
}  // namespace qsc::runtime
