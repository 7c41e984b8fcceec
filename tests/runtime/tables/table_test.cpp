#include "qsc/runtime/tables/table.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "qsc/runtime/quantizer/quantizer.hpp"
#include "qsc/runtime/tables/table_binary.hpp"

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
  t.Add(std::vector<std::int64_t>{-1, 2}, 0, 3);
  t.Add(std::vector<std::int64_t>{0, 0}, 1, 0);
  t.Add(std::vector<std::int64_t>{0, 1}, 2, std::nullopt);
  return t;
}

TEST(ControllerJson, RoundTrips) {
  const ControllerTable t = Sample();
  const ControllerTable u = ParseControllerJson(ControllerJson(t));
  EXPECT_EQ(u.spec_name, t.spec_name);
  EXPECT_EQ(u.step, t.step);
  EXPECT_EQ(u.offset_exact, t.offset_exact);
  EXPECT_EQ(u.inputs_exact, t.inputs_exact);
  ASSERT_EQ(u.size(), 3u);
  EXPECT_EQ(u.entry(0).cell, (std::vector<std::int64_t>{-1, 2}));
  EXPECT_EQ(u.steps(0), 3u);
  EXPECT_FALSE(u.steps(2).has_value());
}

TEST(ControllerTable, LooksUpCells) {
  const ControllerTable t = Sample();
  const std::size_t found = t.Find(std::vector<std::int64_t>{0, 1});
  ASSERT_NE(found, ControllerTable::kNotFound);
  EXPECT_EQ(t.input(found), 2);
  EXPECT_EQ(t.Find(std::vector<std::int64_t>{5, 5}), ControllerTable::kNotFound);
  EXPECT_EQ(t.Find(std::vector<std::int64_t>{-2, 0}), ControllerTable::kNotFound);
  EXPECT_EQ(t.Find(std::vector<std::int64_t>{0}), ControllerTable::kNotFound);  // wrong dimension
}

TEST(ControllerTable, SortsCellsAndRejectsDuplicates) {
  ControllerTable t = Sample();
  t.Add(std::vector<std::int64_t>{-3, 7}, 1, 9);
  ASSERT_TRUE(t.SortCells());
  EXPECT_EQ(t.entry(0).cell, (std::vector<std::int64_t>{-3, 7}));
  EXPECT_EQ(t.steps(0), 9u);
  EXPECT_EQ(t.input(3), 2);
  t.Add(std::vector<std::int64_t>{0, 0}, 2, 1);
  EXPECT_FALSE(t.SortCells());
  EXPECT_THROW(t.Add(std::vector<std::int64_t>{1}, 0, 0), std::invalid_argument);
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
  // 2^64 − 1 would wrap to the input −1 ("none required"), 2^64 − 2 to the cell index −2.
  EXPECT_THROW(ParseControllerJson(broken("\"input\": 2", "\"input\": 18446744073709551615")), TableError);
  EXPECT_THROW(ParseControllerJson(broken("[-1, 2]", "[18446744073709551614, 2]")), TableError);
  EXPECT_THROW(ReadController("/nonexistent.json"), TableError);
}

std::string CheckError(const ControllerTable& t) {
  try {
    CheckExactFields(t);
  } catch (const TableError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(CheckExactFields, AcceptsNearestDoublesOnly) {
  EXPECT_EQ(CheckError(Sample()), "(accepted)");  // 0.1 is the nearest double of 1/10
  ControllerTable t = Sample();
  t.inputs[1][0] = 0.5;
  EXPECT_EQ(CheckError(t), "$.inputs[1][0]: 0.5 is not the nearest double of its exact value 0 (inputs_exact[1][0])");
  t = Sample();
  t.step[1] = 0.25;
  EXPECT_EQ(CheckError(t), "$.grid.step[1]: 0.25 is not the nearest double of its exact value 1/2 (grid.step_exact[1])");
  t = Sample();
  t.offset[1] = std::nextafter(0.1, 1.0);  // one ulp off: not the nearest of 1/10
  EXPECT_NE(CheckError(t).find("$.grid.offset[1]: "), std::string::npos) << CheckError(t);
  t = Sample();
  t.offset[0] = -0.0;
  EXPECT_EQ(CheckError(t), "(accepted)");
}

TEST(CheckExactFields, RejectsTextThatIsNotARational) {
  for (const char* garbage : {"", "abc", "1/0", "0x10", "nan", "1/4 "}) {
    ControllerTable t = Sample();
    t.step_exact[0] = garbage;
    EXPECT_NE(CheckError(t).find("$.grid.step_exact[0]: "), std::string::npos) << garbage << ": " << CheckError(t);
  }
  ControllerTable t = Sample();
  t.step_exact[0] = "-1/4";
  t.step[0] = -0.25;
  EXPECT_NE(CheckError(t).find("$.grid.step_exact[0]: must be positive"), std::string::npos);
  t = Sample();
  t.inputs_exact[2] = {"1", "2"};  // a component too many
  EXPECT_NE(CheckError(t).find("$.inputs[2]"), std::string::npos) << CheckError(t);
  t = Sample();
  t.inputs_exact[2][0] = "2.5e-3";  // decimals are exact numbers too: 1/400, whose double is 0.0025
  t.inputs[2][0] = 0.0025;
  EXPECT_EQ(CheckError(t), "(accepted)");
}

TEST(ParseControllerJson, RejectsDoublesThatDisagreeWithTheirExactText) {
  std::string text = ControllerJson(Sample());
  const std::string from = "\"inputs\": [[-1], [0], [1]]";
  ASSERT_NE(text.find(from), std::string::npos) << text;
  text.replace(text.find(from), from.size(), "\"inputs\": [[-1], [0.5], [1]]");
  try {
    ParseControllerJson(text);
    FAIL() << "accepted";
  } catch (const TableError& e) {
    EXPECT_STREQ(e.what(), "$.inputs[1][0]: 0.5 is not the nearest double of its exact value 0 (inputs_exact[1][0])");
  }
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
