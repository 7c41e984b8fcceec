#include "qsc/synth/model/exact.hpp"

namespace qsc::synth {

std::string ToString(const Rational& value) { return value.get_str(); }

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
