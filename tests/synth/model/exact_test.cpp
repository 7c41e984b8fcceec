#include "qsc/synth/model/exact.hpp"

#include <gtest/gtest.h>

namespace qsc::synth {
namespace {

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
