#include "qsc/runtime/base/json_tree.hpp"

#include <gtest/gtest.h>

namespace qsc::runtime {
namespace {

TEST(ParseJsonTree, KeepsNumberLexemes) {
  const JsonNode root = ParseJsonTree(R"({"a": [0.1, -3, 2.5e-3, "1/3"], "b": {"c": true}})");
  ASSERT_EQ(root.kind, JsonNode::Kind::kObject);
  const JsonNode* a = root.Find("a");
  ASSERT_NE(a, nullptr);
  ASSERT_EQ(a->items.size(), 4u);
  EXPECT_EQ(a->items[0].text, "0.1");  // not 0.1000000000000000055…
  EXPECT_EQ(a->items[1].text, "-3");
  EXPECT_EQ(a->items[2].text, "2.5e-3");
  EXPECT_EQ(a->items[3].kind, JsonNode::Kind::kString);
  EXPECT_EQ(root.Find("b")->Find("c")->text, "true");
  EXPECT_EQ(root.Find("missing"), nullptr);
}

TEST(ParseJsonTree, NamesWhereItFails) {
  try {
    ParseJsonTree(R"({"a": [1, 1e999]})");
    FAIL() << "accepted an out-of-range number";
  } catch (const JsonSyntaxError& e) {
    EXPECT_EQ(e.json_path(), "$.a[1]");
  }
  EXPECT_THROW(ParseJsonTree("{"), JsonSyntaxError);
}

}  // namespace
}  // namespace qsc::runtime
