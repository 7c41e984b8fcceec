#include "qsc/runtime/system.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace qsc::runtime {
namespace {

std::string ErrorOf(const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("qsc_system_" + std::to_string(::getpid()) + ".json");
  std::ofstream(path) << text;
  try {
    ReadSystem(path);
  } catch (const SystemError& e) {
    std::filesystem::remove(path);
    return e.what();
  }
  std::filesystem::remove(path);
  return "(accepted)";
}

TEST(ReadSystem, ReadsTheShippedSpecsInDoubles) {
  const LinearSystem s = ReadSystem(std::string(QSC_SOURCE_DIR) + "/specs/two_input.json");
  EXPECT_EQ(s.n(), 2u);
  EXPECT_EQ(s.m(), 2u);
  EXPECT_DOUBLE_EQ(s.offset[0], 1.0 / 16);  // from the string "1/16"
  EXPECT_DOUBLE_EQ(s.K.upper[1], 1.5);
  EXPECT_EQ(s.Next({1, 0}, {0.5, 0}, {}), (std::vector<double>{1.75, -0.25}));
}

TEST(ReadSystem, NamesTheJsonPathOfWhatIsWrong) {
  EXPECT_NE(ErrorOf("{").find("$: malformed JSON"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"system": {"A": [[1]]}})").find("$.system.B"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"system": {"A": [[1, 2]], "B": [[1]]}})").find("$.system.A[0]"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"system": {"A": [["nan"]], "B": [[1]]}})").find("$.system.A[0][0]"), std::string::npos);
  EXPECT_THROW(ReadSystem("/nonexistent.json"), SystemError);
}

}  // namespace
}  // namespace qsc::runtime
