#include "qsc/runtime/table.hpp"

#include <gtest/gtest.h>

#include "qsc/runtime/quantizer.hpp"
#include "qsc/runtime/table_binary.hpp"

namespace qsc::runtime {
namespace {

ControllerTable Sample() {
  ControllerTable t;
  t.spec_name = "demo \"quoted\"";
  t.objective = "practical_stability";
  t.step = {0.25, 0.5};
  t.offset = {0, 0.1};
  t.step_exact = {"1/4", "1/2"};
  t.offset_exact = {"0", "1/10"};
  t.inputs = {{-1}, {0}, {1}};
  t.inputs_exact = {{"-1"}, {"0"}, {"1"}};
  t.entries = {{{-1, 2}, 0, 3}, {{0, 0}, 1, 0}, {{0, 1}, 2, std::nullopt}};
  return t;
}

TEST(ControllerJson, RoundTrips) {
  const ControllerTable t = Sample();
  const ControllerTable u = ParseControllerJson(ControllerJson(t));
  EXPECT_EQ(u.spec_name, t.spec_name);
  EXPECT_EQ(u.step, t.step);
  EXPECT_EQ(u.offset_exact, t.offset_exact);
  EXPECT_EQ(u.inputs_exact, t.inputs_exact);
  ASSERT_EQ(u.entries.size(), 3u);
  EXPECT_EQ(u.entries[0].cell, (std::vector<std::int64_t>{-1, 2}));
  EXPECT_EQ(u.entries[0].steps, 3u);
  EXPECT_FALSE(u.entries[2].steps.has_value());
}

TEST(ControllerTable, LooksUpCells) {
  const ControllerTable t = Sample();
  ASSERT_NE(t.Lookup({0, 1}), nullptr);
  EXPECT_EQ(t.Lookup({0, 1})->input, 2);
  EXPECT_EQ(t.Lookup({5, 5}), nullptr);
}

TEST(ParseControllerJson, RejectsBrokenTables) {
  const std::string good = ControllerJson(Sample());
  auto broken = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  EXPECT_THROW(ParseControllerJson(good.substr(0, good.size() / 2)), TableError);  // truncated
  EXPECT_THROW(ParseControllerJson("[]"), TableError);
  EXPECT_THROW(ParseControllerJson(broken("\"input\": 2", "\"input\": 3")), TableError);  // no such input
  EXPECT_THROW(ParseControllerJson(broken("[-1, 2]", "[-1]")), TableError);               // wrong dimension
  EXPECT_THROW(ParseControllerJson(broken("[-1, 2]", "[0, 0]")), TableError);             // duplicate cell
  EXPECT_THROW(ParseControllerJson(broken("\"steps\": 3", "\"steps\": -3")), TableError);
  EXPECT_THROW(ReadController("/nonexistent.json"), TableError);
}

TEST(Quantizer, RoundsHalfUpSoLowerFacesBelongToTheirCell) {
  const Quantizer q({0.25, 1.0}, {0.0, 0.5});
  EXPECT_EQ(q.Cell({0.125, 0.0}), (std::vector<std::int64_t>{1, 0}));  // lower faces of cells 1 and 0
  EXPECT_EQ(q.Cell({-0.125, 1.0}), (std::vector<std::int64_t>{0, 1}));  // 1.0 = lower face of cell 1
  EXPECT_EQ(q.Cell({0.1249, 0.99}), (std::vector<std::int64_t>{0, 0}));
  EXPECT_EQ(q.Centre({2, -1}), (std::vector<double>{0.5, -0.5}));
}

}  // namespace
}  // namespace qsc::runtime
