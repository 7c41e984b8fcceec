#include "qsc/synth/exact.hpp"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace qsc::synth {
namespace {

bool AllDigits(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

std::optional<Integer> ParseInteger(std::string_view s) {
  bool negative = false;
  if (!s.empty() && (s.front() == '-' || s.front() == '+')) {
    negative = s.front() == '-';
    s.remove_prefix(1);
  }
  if (!AllDigits(s)) return std::nullopt;
  Integer value(std::string(s), 10);
  return negative ? Integer(-value) : value;
}

std::optional<Rational> ParseDecimal(std::string_view s) {
  bool negative = false;
  if (!s.empty() && (s.front() == '-' || s.front() == '+')) {
    negative = s.front() == '-';
    s.remove_prefix(1);
  }
  std::string_view mantissa = s;
  long exponent = 0;
  if (auto e = s.find_first_of("eE"); e != std::string_view::npos) {
    mantissa = s.substr(0, e);
    auto exp = ParseInteger(s.substr(e + 1));
    if (!exp || !exp->fits_slong_p() || abs(*exp) > 100000) return std::nullopt;
    exponent = exp->get_si();
  }
  std::string_view whole = mantissa, fraction;
  if (auto dot = mantissa.find('.'); dot != std::string_view::npos) {
    whole = mantissa.substr(0, dot);
    fraction = mantissa.substr(dot + 1);
    if (!fraction.empty() && !AllDigits(fraction)) return std::nullopt;
  }
  if (whole.empty() && fraction.empty()) return std::nullopt;
  if (!whole.empty() && !AllDigits(whole)) return std::nullopt;
  std::string digits = std::string(whole) + std::string(fraction);
  Integer numerator(digits.empty() ? std::string("0") : digits, 10);
  exponent -= static_cast<long>(fraction.size());
  Integer power;
  mpz_ui_pow_ui(power.get_mpz_t(), 10, static_cast<unsigned long>(exponent < 0 ? -exponent : exponent));
  Rational value = exponent < 0 ? Rational(numerator, power) : Rational(numerator * power);
  value.canonicalize();
  return negative ? Rational(-value) : value;
}

}  // namespace

std::optional<Rational> ParseRational(std::string_view text) {
  if (auto slash = text.find('/'); slash != std::string_view::npos) {
    auto p = ParseInteger(text.substr(0, slash));
    auto q = ParseInteger(text.substr(slash + 1));
    if (!p || !q || *q == 0) return std::nullopt;
    Rational value(*p, *q);
    value.canonicalize();
    return value;
  }
  return ParseDecimal(text);
}

std::string ToString(const Rational& value) { return value.get_str(); }

// GMP truncates toward zero; pick the nearer of the two neighbouring doubles (ties to even), so
// that 1/10 becomes the double 0.1.
double ToDouble(const Rational& value) {
  const double toward_zero = value.get_d();
  if (!std::isfinite(toward_zero) || Rational(toward_zero) == value) return toward_zero;
  const double away = std::nextafter(toward_zero, value > 0 ? HUGE_VAL : -HUGE_VAL);
  if (!std::isfinite(away)) return toward_zero;
  const Rational below_error = abs(value - Rational(toward_zero));
  const Rational above_error = abs(Rational(away) - value);
  if (above_error != below_error) return above_error < below_error ? away : toward_zero;
  std::uint64_t bits;
  std::memcpy(&bits, &toward_zero, sizeof bits);
  return (bits & 1) == 0 ? toward_zero : away;
}

Integer Floor(const Rational& value) {
  Integer result;
  mpz_fdiv_q(result.get_mpz_t(), value.get_num_mpz_t(), value.get_den_mpz_t());
  return result;
}

Integer Ceil(const Rational& value) {
  Integer result;
  mpz_cdiv_q(result.get_mpz_t(), value.get_num_mpz_t(), value.get_den_mpz_t());
  return result;
}

Integer CommonDenominator(const std::vector<Rational>& values) {
  Integer result = 1;
  for (const Rational& v : values) mpz_lcm(result.get_mpz_t(), result.get_mpz_t(), v.get_den_mpz_t());
  return result;
}

Integer Determinant(std::vector<IntegerVector> m) {
  const std::size_t n = m.size();
  if (n == 0) return 1;
  Integer sign = 1, previous = 1;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    if (m[k][k] == 0) {
      std::size_t pivot = k + 1;
      while (pivot < n && m[pivot][k] == 0) ++pivot;
      if (pivot == n) return 0;
      std::swap(m[k], m[pivot]);
      sign = -sign;
    }
    for (std::size_t i = k + 1; i < n; ++i)
      for (std::size_t j = k + 1; j < n; ++j)
        m[i][j] = (m[i][j] * m[k][k] - m[i][k] * m[k][j]) / previous;
    previous = m[k][k];
  }
  return sign * m[n - 1][n - 1];
}

}  // namespace qsc::synth
