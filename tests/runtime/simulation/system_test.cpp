#include "qsc/runtime/simulation/system.hpp"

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

std::filesystem::path Written(const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("qsc_system_exact_" + std::to_string(::getpid()) + ".json");
  std::ofstream(path) << text;
  return path;
}

// The lexeme 0.1 is 1/10 (not the double 0.1000000000000000055…); strings are numbers too.
TEST(ReadSystem, ReadsNumberLexemesExactly) {
  const auto path = Written(R"({"name": "exact", "system": {"A": [[0.1, "1/3"], [-2, 2.5e-3]], "B": [[0], ["0.3"]],
      "disturbance": {"lower": [-0.01, -0.01], "upper": [0.01, 0.01]}},
    "input": {"values": [[-0.7], [0.7]]}, "output": {"step": [0.05, "1/7"], "offset": [0.025, 0]},
    "sets": {"K": {"hypercube": 1.1}, "H": {"hypercube": 0.3}}})");
  const LinearSystem s = ReadSystem(path);
  std::filesystem::remove(path);
  const ExactSystem& e = s.exact;
  EXPECT_EQ(e.A[0][0], Rational(1, 10));
  EXPECT_EQ(e.A[0][1], Rational(1, 3));
  EXPECT_EQ(e.A[1][1], Rational(1, 400));
  EXPECT_EQ(e.B[1][0], Rational(3, 10));
  EXPECT_EQ(e.W->lower[0], Rational(-1, 100));
  EXPECT_EQ(e.inputs, (RationalMatrix{{Rational(-7, 10)}, {Rational(7, 10)}}));
  EXPECT_EQ(e.step[1], Rational(1, 7));
  EXPECT_EQ(e.offset[0], Rational(1, 40));
  EXPECT_EQ(e.K.upper[1], Rational(11, 10));
  EXPECT_EQ(e.J.lower[0], Rational(-3, 10));  // J defaults to H
  // The doubles are the nearest doubles, as strtod gives them for the decimal text.
  EXPECT_EQ(s.A[0][0], 0.1);
  EXPECT_EQ(s.step[1], 1.0 / 7);
  EXPECT_EQ(s.B[1][0], 0.3);
  EXPECT_EQ(s.inputs[0][0], -0.7);
}

// The engine's order: every k*step in [lower, upper], the last component fastest.
TEST(ReadSystem, EnumeratesAUniformAlphabetInTheEnginesOrder) {
  const auto path = Written(R"({"system": {"A": [[1, 0], [0, 1]], "B": [[1, 0], [0, 1]]},
    "input": {"uniform": {"step": [0.5, "1/3"], "lower": [-0.6, -0.4], "upper": [0.5, 0.34]}},
    "output": {"step": [1, 1]}, "sets": {"K": {"hypercube": 4}, "H": {"hypercube": 2}}})");
  const LinearSystem s = ReadSystem(path);
  std::filesystem::remove(path);
  RationalMatrix expected;
  for (const Rational& a : {Rational(-1, 2), Rational(0), Rational(1, 2)})
    for (const Rational& b : {Rational(-1, 3), Rational(0), Rational(1, 3)}) expected.push_back({a, b});
  EXPECT_EQ(s.exact.inputs, expected);
  EXPECT_EQ(UniformAlphabet({Rational(1)}, {Rational(1, 3)}, {Rational(2, 3)}), RationalMatrix{});
  EXPECT_THROW(UniformAlphabet({Rational(1)}, {Rational(-10)}, {Rational(10)}, 20), std::length_error);
}

TEST(ReadSystem, NamesTheJsonPathOfWhatIsWrong) {
  EXPECT_NE(ErrorOf("{").find("$: malformed JSON"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"system": {"A": [[1]]}})").find("$.system.B"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"system": {"A": [[1, 2]], "B": [[1]]}})").find("$.system.A[0]"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"system": {"A": [["nan"]], "B": [[1]]}})").find("$.system.A[0][0]"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"system": {"A": [[1]], "B": [[1]]}, "input": {"uniform": {"step": [1], "lower": [0.2], "upper": [0.8]}}})")
                .find("$.input.uniform: empty alphabet"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"system": {"A": [[1]], "B": [[1]]}, "input": {"values": [["1/0"]]}})").find("$.input.values[0][0]"),
            std::string::npos);
  EXPECT_THROW(ReadSystem("/nonexistent.json"), SystemError);
}

}  // namespace
}  // namespace qsc::runtime
