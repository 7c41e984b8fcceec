#pragma once
/// Exact numbers: GMP rationals (the number type under CGAL::Gmpq), parsed from text lexemes.

#include <gmpxx.h>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "qsc/runtime/base/rational.hpp"

namespace qsc::synth {

using runtime::ParseRational;
using runtime::Rational;
using Integer = mpz_class;
using RationalVector = std::vector<Rational>;
using RationalMatrix = std::vector<RationalVector>;  // row-major
using IntegerVector = std::vector<Integer>;

/// "p/q" in lowest terms, or "p" for integers.
std::string ToString(const Rational& value);

/// The nearest double (ties to even): what the tables and reports carry beside the exact text.
inline double ToDouble(const Rational& value) { return runtime::NearestDouble(value); }

/// Floor and ceiling of a rational as exact integers.
Integer Floor(const Rational& value);
Integer Ceil(const Rational& value);

/// Least common multiple of the denominators of `values` (1 for an empty list).
Integer CommonDenominator(const std::vector<Rational>& values);

/// Determinant of a square integer matrix (fraction-free Bareiss elimination); 1 when empty.
Integer Determinant(std::vector<IntegerVector> rows);

}  // namespace qsc::synth
