#include "qsc/runtime/quantizer/quantizer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "qsc/runtime/tables/table.hpp"
#include "qsc/synth/model/exact.hpp"

namespace qsc::runtime {
namespace {

using synth::Rational;

// The exact cell of a double (a dyadic rational) by GMP: floor((x − o)/Δ + 1/2), saturated.
std::int64_t ExactCell(double x, const Rational& step, const Rational& offset) {
  const synth::Integer k = synth::Floor((Rational(x) - offset) / step + Rational(1, 2));
  if (k.fits_slong_p()) return k.get_si();
  return k > 0 ? std::numeric_limits<std::int64_t>::max() : std::numeric_limits<std::int64_t>::min();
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
           {"1/10", "0"}, {"1/3", "1/7"}, {"1/20", "-3/100"}, {"1/4", "0"}, {"1/3", "1/6"}}) {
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

// Where 128-bit integers do not hold the comparison: subnormal states next to a face at 0 (the
// grid 1/3, 1/6 has one), huge states, and exact texts beyond 64 bits.
TEST(Quantizer, ExtremeStatesAndLargeTextsStayExact) {
  const double tiny = std::numeric_limits<double>::denorm_min();
  for (const auto& [step, offset] : std::vector<std::pair<std::string, std::string>>{
           {"1/3", "1/6"}, {"1/3000000000000000000001", "1/6000000000000000000002"}, {"7/3", "-1/3"}}) {
    SCOPED_TRACE(step + " " + offset);
    const Quantizer q = Quantizer::FromTable(Grid(step, offset));
    const Rational s = *synth::ParseRational(step), o = *synth::ParseRational(offset);
    for (double x : {tiny, -tiny, 4 * tiny, -1e-300, 1e-310, 1e15, -3e17}) {
      ASSERT_EQ(q.Cell({x})[0], ExactCell(x, s, o)) << x;
    }
    EXPECT_EQ(q.Cell({1e300})[0], std::numeric_limits<std::int64_t>::max());
    EXPECT_EQ(q.Cell({-1e300})[0], std::numeric_limits<std::int64_t>::min());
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
