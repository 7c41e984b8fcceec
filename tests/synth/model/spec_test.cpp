#include "qsc/synth/model/spec.hpp"

#include <gtest/gtest.h>

namespace qsc::synth {
namespace {

const char* kCanon = R"({"qsc": 1, "name": "canon_unstable",
 "system": {"A": [[0, 1], [-2, 3]], "B": [[0], [1]]},
 "input": {"uniform": {"step": [0.5], "lower": [-6], "upper": [6]}},
 "output": {"step": [0.25, 0.25]},
 "sets": {"K": {"hypercube": 2.125}, "H": {"hypercube": 0.875}, "J": {"hypercube": 1.5}}})";

std::string ErrorPath(const std::string& text) {
  try {
    ParseSpec(text);
  } catch (const SpecError& e) {
    return e.json_path();
  }
  return "(accepted)";
}

TEST(ParseSpec, ReadsTheCanonicalExample) {
  const Spec spec = ParseSpec(kCanon);
  EXPECT_EQ(spec.name, "canon_unstable");
  EXPECT_EQ(spec.n(), 2u);
  EXPECT_EQ(spec.m(), 1u);
  EXPECT_EQ(spec.A[1][0], -2);
  ASSERT_EQ(spec.inputs.size(), 25u);  // -6, -5.5, ..., 6 in order
  EXPECT_EQ(spec.inputs.front()[0], -6);
  EXPECT_EQ(spec.inputs[1][0], Rational(-11, 2));
  EXPECT_EQ(spec.inputs.back()[0], 6);
  EXPECT_EQ(spec.step[0], Rational(1, 4));
  EXPECT_EQ(spec.offset[1], 0);
  EXPECT_EQ(spec.K.lower[0], Rational(-17, 8));
  EXPECT_EQ(spec.J.upper[1], Rational(3, 2));
  EXPECT_EQ(spec.objective, Objective::kPracticalStability);
  EXPECT_FALSE(spec.disturbance.has_value());
}

TEST(ParseSpec, NumbersAreExactLexemes) {
  const Spec spec = ParseSpec(R"({"qsc": 1,
   "system": {"A": [[0.1, "1/3"], ["2.5e-3", 1e2]], "B": [[0.3], [1]],
              "disturbance": {"lower": [-0.01, 0], "upper": [0.01, "1/100"]}},
   "input": {"values": [[0], [0.1], ["-1/3"]]},
   "output": {"step": [0.1, 0.1], "offset": ["1/30", 0.05]},
   "sets": {"K": {"lower": [-1, -1], "upper": [1, 1]}, "H": {"hypercube": 0.5}},
   "synthesis": {"objective": "reach"}})");
  EXPECT_EQ(spec.A[0][0], Rational(1, 10));
  EXPECT_EQ(spec.A[0][1], Rational(1, 3));
  EXPECT_EQ(spec.A[1][0], Rational(1, 400));
  EXPECT_EQ(spec.A[1][1], 100);
  EXPECT_EQ(spec.B[0][0], Rational(3, 10));  // not the double 0.299999...
  EXPECT_EQ(spec.inputs[2][0], Rational(-1, 3));
  EXPECT_EQ(spec.offset[0], Rational(1, 30));
  EXPECT_EQ(spec.disturbance->upper[1], Rational(1, 100));
  EXPECT_EQ(spec.objective, Objective::kReach);
  EXPECT_EQ(spec.J.lower, spec.H.lower);  // J defaults to H
}

TEST(ParseSpec, UniformAlphabetEnumeratesEveryGridPointInOrder) {
  const Spec spec = ParseSpec(R"({"qsc": 1, "system": {"A": [[1, 0], [0, 1]], "B": [[1, 0], [0, 1]]},
   "input": {"uniform": {"step": [0.5, 1], "lower": [-0.7, 0], "upper": [0.5, 1.9]}},
   "output": {"step": [1, 1]}, "sets": {"K": {"hypercube": 2.5}, "H": {"hypercube": 0.5}}})");
  // Axis 0: -0.5, 0, 0.5; axis 1: 0, 1 — last axis fastest.
  ASSERT_EQ(spec.inputs.size(), 6u);
  EXPECT_EQ(spec.inputs[0], (RationalVector{Rational(-1, 2), Rational(0)}));
  EXPECT_EQ(spec.inputs[1], (RationalVector{Rational(-1, 2), Rational(1)}));
  EXPECT_EQ(spec.inputs[5], (RationalVector{Rational(1, 2), Rational(1)}));
}

TEST(ParseSpec, ErrorsNameTheJsonPath) {
  std::string text = kCanon;
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  EXPECT_EQ(ErrorPath(replaced("[-2, 3]", "[-2, 3, 4]")), "$.system.A[1]");
  EXPECT_EQ(ErrorPath(replaced("\"B\": [[0], [1]]", "\"B\": [[0], [1], [2]]")), "$.system.B");
  EXPECT_EQ(ErrorPath(replaced("[0.25, 0.25]", "[0.25, -0.25]")), "$.output.step[1]");
  EXPECT_EQ(ErrorPath(replaced("[0.25, 0.25]", "[0.25, \"inf\"]")), "$.output.step[1]");
  EXPECT_EQ(ErrorPath(replaced("\"J\": {\"hypercube\": 1.5}", "\"J\": {\"hypercube\": 2.5}")), "$.sets.J");
  EXPECT_EQ(ErrorPath(replaced("\"hypercube\": 0.875", "\"hypercube\": 0.875, \"lower\": [0, 0]")),
            "$.sets.H.lower");
  EXPECT_EQ(ErrorPath(replaced("\"upper\": [6]", "\"upper\": [6], \"extra\": 1")), "$.input.uniform.extra");
  EXPECT_EQ(ErrorPath(replaced("\"qsc\": 1", "\"qsc\": \"1\"")), "$.qsc");
  EXPECT_EQ(ErrorPath("{\"qsc\": 1"), "$");
  EXPECT_EQ(ErrorPath(text), "(accepted)");
}

// The version is a number compared by value: 1.0 and 1e0 are version 1; a string is not.
TEST(ParseSpec, VersionIsTheNumberOneHoweverWritten) {
  const std::string text = kCanon;
  auto with_version = [&](const std::string& version) {
    std::string t = text;
    t.replace(t.find("\"qsc\": 1"), 8, "\"qsc\": " + version);
    return t;
  };
  for (const char* one : {"1", "1.0", "1e0", "10E-1", "1.000"}) EXPECT_EQ(ErrorPath(with_version(one)), "(accepted)") << one;
  for (const char* other : {"2", "1.5", "0.1e1e", "\"1\"", "\"1/1\"", "true", "[1]"})
    EXPECT_NE(ErrorPath(with_version(other)), "(accepted)") << other;
  EXPECT_EQ(ErrorPath(with_version("2")), "$.qsc");
  EXPECT_EQ(ErrorPath(with_version("0.99")), "$.qsc");
}

TEST(ParseSpec, RefusesGridsThatCannotFit) {
  std::string text = kCanon;
  text.replace(text.find("[0.25, 0.25]"), 12, "[1e-5, 1e-5]");
  try {
    ParseSpec(text);
    FAIL() << "accepted a grid of 1.8e11 cells";
  } catch (const SpecError& e) {
    EXPECT_EQ(e.json_path(), "$.sets.K");
    EXPECT_NE(std::string(e.what()).find("GiB"), std::string::npos) << e.what();
  }
}

TEST(ReadSpec, MissingFileIsUnreadable) {
  EXPECT_THROW(ReadSpec("/nonexistent/spec.json"), UnreadableInput);
  EXPECT_THROW(ReadSpec("/tmp"), UnreadableInput);
}

}  // namespace
// An H box holding no complete cell is an error at the spec's own memory 1 only: a memory asked
// for on the command line is run (at memory 1 such a spec is then unrealizable).
TEST(ParseSpec, AnHWithoutCellsIsRefusedOnlyAtTheSpecsMemoryOne) {
  const std::string text = R"({"qsc": 1, "system": {"A": [[1, 1], [0, 1]], "B": [[0.5], [1]]},
    "input": {"values": [[-1], [0], [1]]}, "output": {"step": [1, 4]},
    "sets": {"K": {"lower": [-4.5, -2], "upper": [4.5, 2]}, "H": {"lower": [-1.5, -1], "upper": [1.5, 1]}}})";
  try {
    ParseSpec(text);
    ADD_FAILURE() << "accepted at memory 1";
  } catch (const SpecError& e) {
    EXPECT_EQ(e.json_path(), "$.sets.H");
  }
  EXPECT_EQ(ParseSpec(text, 2).memory, 2u);
  const std::string with_memory = text.substr(0, text.size() - 1) + R"(, "synthesis": {"memory": 2}})";
  EXPECT_EQ(ParseSpec(with_memory).memory, 2u);
  EXPECT_EQ(ParseSpec(with_memory, 1).memory, 1u);
  EXPECT_EQ(ParseSpec(text, 1).memory, 1u);
}

}  // namespace qsc::synth
