#pragma once
/// Closed intervals of doubles that enclose exact values, for the filters in front of exact
/// geometry (the node search's planar filter, the certificate's checked LP answers).
// Every operation rounds to nearest and then widens each end by
// |x|·2^-51 + 2^-1022, more than the half unit in the last place that rounding to nearest can
// lose (also for subnormal results, and whether or not the compiler fuses a product into the
// widening), so an interval computed from enclosures encloses the exact result. A decision is
// taken only when it is certain (CertainlyNegative, …); NaN and infinite ends make every
// certainty false, so overflow can only leave a question undecided, never answer it wrongly.

#include <algorithm>
#include <cmath>

#include "qsc/synth/model/exact.hpp"

namespace qsc::synth {

struct Interval {
  double lo = 0, hi = 0;

  static double Down(double x) { return x - (std::fabs(x) * 0x1p-51 + 0x1p-1022); }
  static double Up(double x) { return x + (std::fabs(x) * 0x1p-51 + 0x1p-1022); }
  /// An exact integer of at most 53 bits.
  static Interval Point(double x) { return {x, x}; }
  /// A point when x is a double (an exact zero of A stays one), else the double's neighbourhood.
  static Interval Enclose(const Rational& x) {
    const double d = ToDouble(x);
    if (Rational(d) == x) return {d, d};
    return {Down(d), Up(d)};
  }
  static Interval Hull(double a, double b) { return {std::min(a, b), std::max(a, b)}; }

  bool CertainlyNegative() const { return hi < 0; }
  bool CertainlyPositive() const { return lo > 0; }
  bool CertainlyNonzero() const { return CertainlyNegative() || CertainlyPositive(); }
  bool IsZero() const { return lo == 0 && hi == 0; }
};

inline Interval operator+(Interval a, Interval b) { return {Interval::Down(a.lo + b.lo), Interval::Up(a.hi + b.hi)}; }
inline Interval operator-(Interval a, Interval b) { return {Interval::Down(a.lo - b.hi), Interval::Up(a.hi - b.lo)}; }
inline Interval operator-(Interval a) { return {-a.hi, -a.lo}; }
inline Interval operator*(Interval a, Interval b) {
  if (a.IsZero() || b.IsZero()) return {0, 0};  // an exact zero stays one (0·inf would be NaN)
  const double p[] = {a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi};
  return {Interval::Down(*std::min_element(p, p + 4)), Interval::Up(*std::max_element(p, p + 4))};
}
/// b must be certainly non-zero (else the result is the whole line, as NaN ends).
inline Interval operator/(Interval a, Interval b) {
  if (!b.CertainlyNonzero()) return {NAN, NAN};
  const double q[] = {a.lo / b.lo, a.lo / b.hi, a.hi / b.lo, a.hi / b.hi};
  return {Interval::Down(*std::min_element(q, q + 4)), Interval::Up(*std::max_element(q, q + 4))};
}
inline Interval Abs(Interval a) {
  if (a.lo >= 0) return a;
  if (a.hi <= 0) return -a;
  return {0, std::max(-a.lo, a.hi)};
}
inline Interval Min(Interval a, Interval b) { return {std::min(a.lo, b.lo), std::min(a.hi, b.hi)}; }
inline Interval Max(Interval a, Interval b) { return {std::max(a.lo, b.lo), std::max(a.hi, b.hi)}; }

}  // namespace qsc::synth
