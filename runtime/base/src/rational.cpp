#include "qsc/runtime/base/rational.hpp"

#include <cctype>
#include <cmath>
#include <limits>
#include <string>

namespace qsc::runtime {
namespace {

using Integer = mpz_class;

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

// |value| = p/q is scaled by 2^s so that its integer part N has 53 bits (fewer for subnormals,
// whose exponent cannot go below −1074); the remainder r of p·2^s / q decides the rounding.
double NearestDouble(const Rational& value) {
  if (value == 0) return 0.0;
  const Integer p = abs(value.get_num());
  const Integer& q = value.get_den();
  // floor(log2 |value|) is e or e − 1 for e = bits(p) − bits(q).
  long e = static_cast<long>(mpz_sizeinbase(p.get_mpz_t(), 2)) - static_cast<long>(mpz_sizeinbase(q.get_mpz_t(), 2));
  if (e > std::numeric_limits<double>::max_exponent + 1) return value > 0 ? HUGE_VAL : -HUGE_VAL;
  auto below_power_of_two = [&](long exponent) {  // |value| < 2^exponent ?
    Integer lhs = p, rhs = q;
    if (exponent >= 0)
      mpz_mul_2exp(rhs.get_mpz_t(), rhs.get_mpz_t(), static_cast<unsigned long>(exponent));
    else
      mpz_mul_2exp(lhs.get_mpz_t(), lhs.get_mpz_t(), static_cast<unsigned long>(-exponent));
    return lhs < rhs;
  };
  if (below_power_of_two(e)) --e;  // now 2^e <= |value| < 2^(e+1)
  const long s = std::min<long>(52 - e, 1074);
  Integer numerator = p, n, r;
  if (s >= 0)
    mpz_mul_2exp(numerator.get_mpz_t(), numerator.get_mpz_t(), static_cast<unsigned long>(s));
  Integer denominator = q;
  if (s < 0) mpz_mul_2exp(denominator.get_mpz_t(), denominator.get_mpz_t(), static_cast<unsigned long>(-s));
  mpz_fdiv_qr(n.get_mpz_t(), r.get_mpz_t(), numerator.get_mpz_t(), denominator.get_mpz_t());
  const int half = cmp(Integer(2 * r), denominator);
  if (half > 0 || (half == 0 && mpz_odd_p(n.get_mpz_t()))) ++n;
  // n <= 2^53 is exact as a double; the scaling by 2^−s is exact unless it overflows (to inf).
  const double magnitude = std::ldexp(n.get_d(), static_cast<int>(-s));
  return value > 0 ? magnitude : -magnitude;
}

}  // namespace qsc::runtime
