#pragma once
/// Exact numbers shared by the engine and the runtime: GMP rationals parsed from text lexemes, and
/// the double nearest to a rational.

#include <gmpxx.h>

#include <optional>
#include <string_view>

namespace qsc::runtime {

using Rational = mpq_class;

/// Parses "3", "-0.125", "2.5e-3", "1/3" exactly; rejects anything else (nan, inf, hex, blanks).
std::optional<Rational> ParseRational(std::string_view text);

/// The double nearest to `value`, ties to even (subnormals included; ±inf beyond the largest
/// double's rounding range), as a correctly rounded decimal-to-double conversion would give.
double NearestDouble(const Rational& value);

}  // namespace qsc::runtime
