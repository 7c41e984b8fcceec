// Interval arithmetic against exact rationals: every result encloses the exact result of the
// same operation on any exact values the operands enclose.
#include "qsc/synth/model/interval.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

namespace qsc::synth {
namespace {

bool Encloses(const Interval& x, const Rational& exact) {
  return Rational(x.lo) <= exact && exact <= Rational(x.hi);
}

// A rational that is rarely a double (a decimal with up to 17 digits, or p/q), of either sign and
// a wide range of sizes.
Rational RandomRational(std::mt19937_64& rng) {
  std::uniform_int_distribution<long> digits(-99999999999LL, 99999999999LL), small(1, 999);
  std::uniform_int_distribution<int> shift(-30, 30), kind(0, 2);
  Rational x(digits(rng), small(rng));
  const int s = shift(rng);
  if (kind(rng) == 0) x = Rational(digits(rng));
  Rational scale = 1;
  for (int k = 0; k < std::abs(s); ++k) scale *= 2;
  return s >= 0 ? Rational(x * scale) : Rational(x / scale);
}

TEST(Interval, EnclosesTheExactResultsOfItsOperations) {
  std::mt19937_64 rng(2026);
  for (int trial = 0; trial < 20000; ++trial) {
    const Rational p = RandomRational(rng), q = RandomRational(rng);
    const Interval x = Interval::Enclose(p), y = Interval::Enclose(q);
    SCOPED_TRACE(p.get_str() + " and " + q.get_str());
    ASSERT_TRUE(Encloses(x, p));
    ASSERT_TRUE(Encloses(x + y, p + q));
    ASSERT_TRUE(Encloses(x - y, p - q));
    ASSERT_TRUE(Encloses(-x, -p));
    ASSERT_TRUE(Encloses(x * y, p * q));
    ASSERT_TRUE(Encloses(Abs(x), abs(p)));
    if (q != 0) {
      ASSERT_TRUE(y.CertainlyNonzero());
      ASSERT_TRUE(Encloses(x / y, p / q));
    }
    // A chain of operations stays an enclosure, and stays narrow.
    const Interval chain = (x * y + x) * (y - x) - x * x;
    const Rational exact = (p * q + p) * (q - p) - p * p;
    ASSERT_TRUE(Encloses(chain, exact));
    if (chain.CertainlyPositive()) ASSERT_GT(exact, 0);
    if (chain.CertainlyNegative()) ASSERT_LT(exact, 0);
  }
}

TEST(Interval, KeepsExactPointsAndZeros) {
  EXPECT_EQ(Interval::Enclose(Rational(3, 4)).lo, 0.75);
  EXPECT_EQ(Interval::Enclose(Rational(3, 4)).hi, 0.75);
  const Interval tenth = Interval::Enclose(Rational(1, 10));
  EXPECT_LT(tenth.lo, tenth.hi);  // 1/10 is not a double
  EXPECT_TRUE((Interval::Point(0) * Interval{-INFINITY, INFINITY}).IsZero());
  EXPECT_FALSE(Interval::Enclose(Rational(0)).CertainlyNonzero());
  const Interval undecided = Interval::Point(1) / Interval::Point(0);  // no certainty survives
  EXPECT_FALSE(undecided.CertainlyPositive());
  EXPECT_FALSE(undecided.CertainlyNegative());
}

}  // namespace
}  // namespace qsc::synth
