// The memory budget: sizes as a user writes them, and refusals that name the spec's part and both
// figures; the estimates grow with what they count.

#include "qsc/synth/model/memory_budget.hpp"

#include <gtest/gtest.h>

namespace qsc::synth {
namespace {

TEST(ParseByteCount, ReadsSuffixesAsPowersOf1024) {
  EXPECT_EQ(ParseByteCount("1000000"), 1000000u);
  EXPECT_EQ(ParseByteCount("64K"), 64u << 10);
  EXPECT_EQ(ParseByteCount("512m"), 512u << 20);
  EXPECT_EQ(ParseByteCount("8G"), std::uint64_t{8} << 30);
  EXPECT_EQ(ParseByteCount("1.5G"), std::uint64_t{3} << 29);
  EXPECT_EQ(ParseByteCount("2T"), std::uint64_t{2} << 40);
  for (const char* bad : {"", "G", "-1G", "0", "0.1", "1.2.3G", "8GB", "1e9", ".5G", "5.G", "9999999999T"})
    EXPECT_THROW(ParseByteCount(bad), std::invalid_argument) << bad;
}

TEST(CheckMemoryBudget, RefusesBeyondTheBudgetNamingThePath) {
  EXPECT_NO_THROW(CheckMemoryBudget("$.sets.K", Integer(1000), 1000, "this"));
  try {
    CheckMemoryBudget("$.sets.K", Integer(3) << 30, std::uint64_t{1} << 30, "the synthesis");
    FAIL() << "accepted 3 GiB within 1 GiB";
  } catch (const BudgetExceeded& e) {
    EXPECT_EQ(e.json_path(), "$.sets.K");
    const std::string what = e.what();
    EXPECT_NE(what.find("the synthesis needs about 3 GiB, more than the memory budget of 1 GiB (--max-memory)"),
              std::string::npos)
        << what;
  }
  // The default budget is three quarters of the machine, and says so.
  try {
    CheckMemoryBudget("$", Integer(std::to_string(PhysicalMemoryBytes())), 0, "all of it");
    FAIL() << "accepted all physical memory";
  } catch (const BudgetExceeded& e) {
    EXPECT_NE(std::string(e.what()).find("75 % of this machine's"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(CheckMemoryBudget("$", Integer(std::to_string(PhysicalMemoryBytes() / 2)), 0, "half"));
}

TEST(SynthesisBytes, GrowWithWhatTheyCount) {
  EXPECT_LT(PatternedSynthesisBytes(1000, 9), PatternedSynthesisBytes(2000, 9));
  EXPECT_LT(PatternedSynthesisBytes(1000, 9), PatternedSynthesisBytes(1000, 10));
  EXPECT_LT(PatternedSynthesisBytes(1000, 9), ExplicitSynthesisBytes(1000, 9, Integer(0)));
  EXPECT_LT(ExplicitSynthesisBytes(1000, 9, Integer(10)), ExplicitSynthesisBytes(1000, 9, Integer(11)));
  EXPECT_LT(WindowSynthesisBytes(10, 5), WindowSynthesisBytes(11, 5));
  EXPECT_LT(WindowSynthesisBytes(10, 5), WindowSynthesisBytes(10, 6));
}

}  // namespace
}  // namespace qsc::synth
