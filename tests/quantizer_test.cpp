#include "qsc/runtime/quantizer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "qsc/runtime/table.hpp"
#include "qsc/synth/exact.hpp"

namespace qsc::runtime {
namespace {

using synth::Rational;

// The exact cell of a double (a dyadic rational) by GMP: floor((x − o)/Δ + 1/2).
std::int64_t ExactCell(double x, const Rational& step, const Rational& offset) {
  return synth::Floor((Rational(x) - offset) / step + Rational(1, 2)).get_si();
}

ControllerTable Grid(const std::string& step, const std::string& offset) {
  ControllerTable t;
  t.step_exact = {step};
  t.offset_exact = {offset};
  t.step = {synth::ToDouble(*synth::ParseRational(step))};
  t.offset = {synth::ToDouble(*synth::ParseRational(offset))};
  return t;
}

// Faces of non-dyadic grids, and the doubles just around them, land in the exact cell.
TEST(Quantizer, FromTableDecidesFacesExactly) {
  for (const auto& [step, offset] : std::vector<std::pair<std::string, std::string>>{
           {"1/10", "0"}, {"1/3", "1/7"}, {"1/20", "-3/100"}, {"1/4", "0"}}) {
    SCOPED_TRACE(step + " " + offset);
    const ControllerTable table = Grid(step, offset);
    const Quantizer exact = Quantizer::FromTable(table), plain(table.step, table.offset);
    const Rational s = *synth::ParseRational(step), o = *synth::ParseRational(offset);
    int disagreements_of_plain = 0;
    for (int k = -60; k <= 60; ++k) {
      const double face = synth::ToDouble(o + (Rational(k) - Rational(1, 2)) * s);
      for (double x : {std::nextafter(face, -1e9), face, std::nextafter(face, 1e9)}) {
        ASSERT_EQ(exact.Cell({x})[0], ExactCell(x, s, o)) << x;
        disagreements_of_plain += plain.Cell({x})[0] != ExactCell(x, s, o);
      }
    }
    // The plain double formula does misplace some of these states: the exact path is needed.
    if (step == "1/10") EXPECT_GT(disagreements_of_plain, 0);
  }
}

TEST(Quantizer, RandomStatesAgreeWithGmp) {
  const ControllerTable table = Grid("3/7", "1/11");
  const Quantizer q = Quantizer::FromTable(table);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> x(-1e3, 1e3);
  for (int i = 0; i < 20000; ++i) {
    const double v = x(rng);
    ASSERT_EQ(q.Cell({v})[0], ExactCell(v, Rational(3, 7), Rational(1, 11))) << v;
  }
}

}  // namespace
}  // namespace qsc::runtime
