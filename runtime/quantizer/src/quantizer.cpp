#include "qsc/runtime/quantizer/quantizer.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string_view>

#include "qsc/runtime/tables/table.hpp"

namespace qsc::runtime {
namespace {

using Int128 = __int128;

std::optional<std::int64_t> ParseInteger(std::string_view text) {
  std::int64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

// "p" or "p/q" with q > 0, nothing else (no spaces, no "+").
std::optional<std::pair<std::int64_t, std::int64_t>> ParseFraction(std::string_view text) {
  const auto slash = text.find('/');
  const auto p = ParseInteger(text.substr(0, slash));
  if (!p) return std::nullopt;
  if (slash == std::string_view::npos) return std::make_pair(*p, std::int64_t{1});
  const auto q = ParseInteger(text.substr(slash + 1));
  if (!q || *q <= 0) return std::nullopt;
  return std::make_pair(*p, *q);
}

int Bits(Int128 v) {
  if (v < 0) v = -v;
  int b = 0;
  while (v > 0) v >>= 1, ++b;
  return b;
}

// sign(x − P/Q) for Q > 0, exactly; nullopt when the integers would not fit in 127 bits.
std::optional<int> CompareExact(double x, Int128 P, Int128 Q) {
  if (x == 0) return P > 0 ? -1 : P < 0 ? 1 : 0;
  int e = 0;
  const double f = std::frexp(x, &e);  // x = f·2^e, |f| in [1/2, 1)
  const Int128 M = static_cast<Int128>(std::ldexp(f, 53));
  const int E = e - 53;  // x = M·2^E exactly
  Int128 lhs, rhs;
  if (E >= 0) {
    if (Bits(M) + Bits(Q) + E > 125 || Bits(P) > 125) return std::nullopt;
    lhs = (M * Q) << E;
    rhs = P;
  } else {
    if (Bits(M) + Bits(Q) > 125 || Bits(P) - E > 125) return std::nullopt;
    lhs = M * Q;
    rhs = P << (-E);
  }
  return lhs < rhs ? -1 : lhs > rhs ? 1 : 0;
}

// An estimated cell index as int64: saturated beyond its range (±inf), NaN to the lowest index.
std::int64_t Saturated(double estimate) {
  if (!(estimate > -0x1p63)) return std::numeric_limits<std::int64_t>::min();
  if (estimate >= 0x1p63) return std::numeric_limits<std::int64_t>::max();
  return static_cast<std::int64_t>(estimate);
}

}  // namespace

Quantizer::Quantizer(std::vector<double> step, std::vector<double> offset)
    : step_(std::move(step)), offset_(std::move(offset)), exact_(step_.size()) {}

Quantizer Quantizer::FromTable(const TableHeader& table) {
  Quantizer q(table.step, table.offset);
  for (std::size_t i = 0; i < table.step.size() && i < table.step_exact.size() && i < table.offset_exact.size(); ++i) {
    const auto step = ParseRational(table.step_exact[i]);
    const auto offset = ParseRational(table.offset_exact[i]);
    if (!step || !offset || *step <= 0) continue;
    ExactAxis& a = q.exact_[i];
    a.valid = true;
    a.step = *step;
    a.offset = *offset;
    const auto s = ParseFraction(table.step_exact[i]);
    const auto o = ParseFraction(table.offset_exact[i]);
    if (s && o) {
      a.small = true;
      a.step_num = s->first, a.step_den = s->second, a.offset_num = o->first, a.offset_den = o->second;
    }
  }
  return q;
}

std::int64_t ExactAxisCell(const Rational& x, const Rational& step, const Rational& offset) {
  const Rational r = (x - offset) / step + Rational(1, 2);
  mpz_class k;
  mpz_fdiv_q(k.get_mpz_t(), r.get_num_mpz_t(), r.get_den_mpz_t());
  if (k.fits_slong_p()) return k.get_si();
  return k > 0 ? std::numeric_limits<std::int64_t>::max() : std::numeric_limits<std::int64_t>::min();
}

std::int64_t Quantizer::AxisCell(std::size_t i, double x) const {
  const double estimate = std::floor((x - offset_[i]) / step_[i] + 0.5);
  const ExactAxis& a = exact_[i];
  if (!a.valid || !std::isfinite(x)) return Saturated(estimate);
  // The estimate, confirmed (or corrected by a cell) in 128-bit integers where they suffice.
  if (a.small && std::abs(estimate) < 0x1p62) {
    // Lower face of cell k: o + (k − 1/2)Δ = (2·on·Δd + (2k − 1)·Δn·od) / (2·od·Δd).
    const Int128 Q = Int128{2} * a.offset_den * a.step_den;
    auto face = [&](std::int64_t k) { return Int128{2} * a.offset_num * a.step_den + (Int128{2} * k - 1) * a.step_num * a.offset_den; };
    std::int64_t k = static_cast<std::int64_t>(estimate);
    for (int round = 0; round < 4; ++round) {
      const auto below = CompareExact(x, face(k), Q);      // x vs lower face of k
      const auto above = CompareExact(x, face(k + 1), Q);  // x vs lower face of k + 1
      if (!below || !above) break;
      if (*below < 0) {
        --k;
      } else if (*above >= 0) {
        ++k;
      } else {
        return k;
      }
    }
  }
  return ExactAxisCell(Rational(x), a.step, a.offset);  // a double converts to mpq exactly
}

std::vector<std::int64_t> Quantizer::Cell(const std::vector<double>& x) const {
  std::vector<std::int64_t> cell(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) cell[i] = AxisCell(i, x[i]);
  return cell;
}

std::vector<double> Quantizer::Centre(const std::vector<std::int64_t>& cell) const {
  std::vector<double> centre(cell.size());
  for (std::size_t i = 0; i < cell.size(); ++i) centre[i] = offset_[i] + static_cast<double>(cell[i]) * step_[i];
  return centre;
}

}  // namespace qsc::runtime
