#include "qsc/synth/exact.hpp"

#include <gtest/gtest.h>

namespace qsc::synth {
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

TEST(ToDouble, RoundsToNearest) {
  EXPECT_EQ(ToDouble(Rational(1, 10)), 0.1);
  EXPECT_EQ(ToDouble(Rational(-1, 10)), -0.1);
  EXPECT_EQ(ToDouble(Rational(1, 3)), 1.0 / 3.0);
  EXPECT_EQ(ToDouble(Rational(2, 3)), 2.0 / 3.0);
  EXPECT_EQ(ToDouble(Rational(5, 4)), 1.25);
}

TEST(Rounding, FloorAndCeilAreExact) {
  EXPECT_EQ(Floor(Rational(-1, 2)), -1);
  EXPECT_EQ(Ceil(Rational(-1, 2)), 0);
  EXPECT_EQ(Floor(Rational(7, 7)), 1);
  EXPECT_EQ(Ceil(Rational(7, 7)), 1);
  EXPECT_EQ(CommonDenominator({Rational(1, 4), Rational(1, 6), Rational(3)}), 12);
  EXPECT_EQ(ToString(*ParseRational("2/8")), "1/4");
}

}  // namespace
}  // namespace qsc::synth
