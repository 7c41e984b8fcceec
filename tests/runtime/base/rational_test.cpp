#include "qsc/runtime/base/rational.hpp"

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>

namespace qsc::runtime {
namespace {

TEST(ParseRational, ReadsDecimalLexemesExactly) {
  EXPECT_EQ(*ParseRational("0.1"), Rational(1, 10));
  EXPECT_EQ(*ParseRational("-0.125"), Rational(-1, 8));
  EXPECT_EQ(*ParseRational("3"), Rational(3));
  EXPECT_EQ(*ParseRational("2.5e-3"), Rational(1, 400));
  EXPECT_EQ(*ParseRational("1E2"), Rational(100));
  EXPECT_EQ(*ParseRational("1.5e+1"), Rational(15));
  EXPECT_EQ(*ParseRational(".5"), Rational(1, 2));
  EXPECT_EQ(*ParseRational("0.30000000000000004"), *ParseRational("30000000000000004/100000000000000000"));
}

TEST(ParseRational, ReadsFractions) {
  EXPECT_EQ(*ParseRational("1/3"), Rational(1, 3));
  EXPECT_EQ(*ParseRational("-6/4"), Rational(-3, 2));
}

TEST(ParseRational, RejectsNonNumbers) {
  for (const char* text : {"", "nan", "NaN", "inf", "-inf", "1/0", "0x10", "1.2.3", "e5", "1e", " 1", "1 ", "--1",
                           "1/2/3", "1.5/2", "abc"})
    EXPECT_FALSE(ParseRational(text).has_value()) << text;
}

TEST(NearestDouble, RoundsSimpleFractions) {
  EXPECT_EQ(NearestDouble(Rational(1, 10)), 0.1);
  EXPECT_EQ(NearestDouble(Rational(-1, 10)), -0.1);
  EXPECT_EQ(NearestDouble(Rational(1, 3)), 1.0 / 3.0);
  EXPECT_EQ(NearestDouble(Rational(2, 3)), 2.0 / 3.0);
  EXPECT_EQ(NearestDouble(Rational(5, 4)), 1.25);
}

// glibc's strtod rounds decimal text correctly: random decimals of up to 25 significant digits
// over the whole exponent range, subnormals included, must give the same double.
TEST(NearestDouble, AgreesWithStrtodOnDecimalText) {
  std::mt19937_64 rng(42);
  std::uniform_int_distribution<int> digit(0, 9), length(1, 25), exponent(-340, 300);
  for (int i = 0; i < 20000; ++i) {
    std::string text = rng() % 2 ? "-" : "";
    text += std::to_string(1 + digit(rng) % 9) + ".";
    for (int k = length(rng); k > 0; --k) text += std::to_string(digit(rng));
    text += "e" + std::to_string(exponent(rng));
    const double expected = std::strtod(text.c_str(), nullptr);
    EXPECT_EQ(NearestDouble(*ParseRational(text)), expected) << text;
  }
}

// Halfway between two doubles the even one wins; just beside it, the nearer one.
TEST(NearestDouble, BreaksTiesToEven) {
  const Rational one(1), ulp(mpz_class(1), mpz_class(1) << 52);  // the spacing of doubles in [1, 2)
  EXPECT_EQ(NearestDouble(one + ulp / 2), 1.0);                    // 1 is even
  EXPECT_EQ(NearestDouble(one + ulp + ulp / 2), 1.0 + 2 * DBL_EPSILON);  // 1 + ulp is odd
  const Rational tiny(mpz_class(1), mpz_class(1) << 200);
  EXPECT_EQ(NearestDouble(one + ulp / 2 + tiny), 1.0 + DBL_EPSILON);
  EXPECT_EQ(NearestDouble(one + ulp / 2 - tiny), 1.0);
  EXPECT_EQ(NearestDouble(-(one + ulp / 2)), -1.0);
  // 2^53 + 1 is a tie between 2^53 and 2^53 + 2 (mpq_get_d would truncate 2^53 + 1.5 to 2^53).
  const Rational big(mpz_class(1) << 53);
  EXPECT_EQ(NearestDouble(big + 1), 9007199254740992.0);
  EXPECT_EQ(NearestDouble(big + Rational(3, 2)), 9007199254740994.0);
  EXPECT_EQ(NearestDouble(big + 3), 9007199254740996.0);
}

TEST(NearestDouble, RoundsSubnormalsAndOverflow) {
  const Rational min_subnormal(mpz_class(1), mpz_class(1) << 1074);
  EXPECT_EQ(NearestDouble(min_subnormal), std::nextafter(0.0, 1.0));
  EXPECT_EQ(NearestDouble(min_subnormal / 2), 0.0);                         // tie: 0 is even
  EXPECT_EQ(NearestDouble(min_subnormal * 3 / 2), 2 * std::nextafter(0.0, 1.0));  // tie: 2 is even
  EXPECT_EQ(NearestDouble(min_subnormal * Rational(2, 3)), std::nextafter(0.0, 1.0));
  EXPECT_EQ(NearestDouble(min_subnormal / 3), 0.0);
  EXPECT_EQ(NearestDouble(Rational(mpz_class(1), mpz_class(1) << 1022)), DBL_MIN);
  EXPECT_EQ(NearestDouble(Rational(DBL_MAX)), DBL_MAX);
  EXPECT_EQ(NearestDouble(Rational(mpz_class(1) << 1024)), HUGE_VAL);
  EXPECT_EQ(NearestDouble(-Rational(mpz_class(1) << 1100)), -HUGE_VAL);
  EXPECT_EQ(NearestDouble(Rational(0)), 0.0);
}

// Every double is a dyadic rational, and its own nearest double.
TEST(NearestDouble, IsExactOnDoubles) {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 5000; ++i) {
    std::uint64_t bits = rng();
    double x;
    std::memcpy(&x, &bits, sizeof x);
    if (!std::isfinite(x)) continue;
    EXPECT_EQ(NearestDouble(Rational(x)), x) << x;
  }
}

}  // namespace
}  // namespace qsc::runtime
