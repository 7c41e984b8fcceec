#include "memory_windows.hpp"

#include <algorithm>
#include <cstdlib>

namespace qsc::synth::certificate {

using runtime::MemoryNode;

WindowKey KeyOf(std::span<const std::int64_t> cells, std::span<const std::int32_t> inputs, std::size_t n) {
  WindowKey key;
  const std::size_t l = cells.size() / n;
  for (std::size_t t = 0; t < l; ++t) {
    if (t > 0) key.push_back(inputs[t - 1]);
    key.insert(key.end(), cells.begin() + static_cast<std::ptrdiff_t>(t * n),
               cells.begin() + static_cast<std::ptrdiff_t>((t + 1) * n));
  }
  return key;
}

std::string WindowText(std::span<const std::int64_t> cells, std::span<const std::int32_t> inputs, std::size_t n) {
  std::string text;
  const std::size_t l = cells.size() / n;
  for (std::size_t t = 0; t < l; ++t) {
    if (t > 0) text += ", " + std::to_string(inputs[t - 1]) + ", ";
    text += CellText(cells.subspan(t * n, n));
  }
  return text;
}

Extension Extend(const MemoryNode& node, std::int32_t input, std::span<const std::int64_t> cell, std::size_t n,
                 unsigned memory) {
  Extension e{node.cells, node.inputs};
  e.inputs.push_back(input);
  e.cells.insert(e.cells.end(), cell.begin(), cell.end());
  while (e.cells.size() / n > memory) {
    e.cells.erase(e.cells.begin(), e.cells.begin() + static_cast<std::ptrdiff_t>(n));
    e.inputs.erase(e.inputs.begin());
  }
  return e;
}


Rational CellLower(const Spec& spec, std::size_t i, std::int64_t k) {
  return spec.offset[i] + (Rational(Integer(static_cast<long>(k))) - Rational(1, 2)) * spec.step[i];
}
Rational CellUpper(const Spec& spec, std::size_t i, std::int64_t k) {
  return spec.offset[i] + (Rational(Integer(static_cast<long>(k))) + Rational(1, 2)) * spec.step[i];
}

// The closed interval hull of A·X + B·u + W for the hull X.
Hull Image(const Spec& spec, const Hull& x, std::size_t input) {
  const std::size_t n = spec.n();
  Hull y;
  y.lo.assign(n, Rational(0));
  y.hi.assign(n, Rational(0));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < spec.m(); ++j) {
      y.lo[i] += spec.B[i][j] * spec.inputs[input][j];
    }
    y.hi[i] = y.lo[i];
    if (spec.disturbance) y.lo[i] += spec.disturbance->lower[i], y.hi[i] += spec.disturbance->upper[i];
    for (std::size_t j = 0; j < n; ++j) {
      const Rational p = spec.A[i][j] * x.lo[j], q = spec.A[i][j] * x.hi[j];
      y.lo[i] += std::min(p, q);
      y.hi[i] += std::max(p, q);
    }
  }
  return y;
}

// An over-approximation of the knowledge's closure: the closed cells intersected with the
// interval images through the window. Empty only when the knowledge is.
Hull KnowledgeHull(const Spec& spec, const MemoryNode& node) {
  const std::size_t n = spec.n(), l = node.cells.size() / n;
  auto cell_hull = [&](std::size_t t) {
    Hull h;
    for (std::size_t i = 0; i < n; ++i) {
      h.lo.push_back(CellLower(spec, i, node.cells[t * n + i]));
      h.hi.push_back(CellUpper(spec, i, node.cells[t * n + i]));
    }
    return h;
  };
  Hull x = cell_hull(0);
  for (std::size_t t = 1; t < l; ++t) {
    const Hull image = Image(spec, x, static_cast<std::size_t>(node.inputs[t - 1]));
    x = cell_hull(t);
    for (std::size_t i = 0; i < n; ++i) {
      x.lo[i] = std::max(x.lo[i], image.lo[i]);
      x.hi[i] = std::min(x.hi[i], image.hi[i]);
      if (x.lo[i] > x.hi[i]) {
        x.empty = true;
        return x;
      }
    }
  }
  return x;
}

std::optional<std::int64_t> ToIndex(const Integer& k) {
  if (!k.fits_slong_p()) return std::nullopt;
  return k.get_si();
}

CellUnits::CellUnits(const Spec& spec, const CellRanges& ranges) : n(spec.n()) {
  std::vector<Rational> entries;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) entries.push_back(spec.A[i][j] * spec.step[j] / spec.step[i]);
  for (const RationalVector& u : spec.inputs)
    for (std::size_t i = 0; i < n; ++i) {
      Rational gamma = -spec.offset[i];
      for (std::size_t j = 0; j < n; ++j) gamma += spec.A[i][j] * spec.offset[j];
      for (std::size_t k = 0; k < u.size(); ++k) gamma += spec.B[i][k] * u[k];
      entries.push_back(gamma / spec.step[i]);
    }
  const Integer denominator = CommonDenominator(entries);
  Integer reach = 0;
  for (std::size_t i = 0; i < n; ++i)
    reach = std::max({reach, Integer(static_cast<long>(std::abs(ranges.k_lo[i]))),
                      Integer(static_cast<long>(std::abs(ranges.k_hi[i])))});
  const Integer limit = Integer(1) << 61;
  if (denominator * reach > limit) return;
  std::vector<Integer> scaled;
  for (const Rational& e : entries) scaled.emplace_back(e * Rational(denominator));
  for (std::size_t u = 0; u < spec.inputs.size(); ++u)
    for (std::size_t i = 0; i < n; ++i) {
      Integer bound = abs(scaled[n * n + u * n + i]);
      for (std::size_t j = 0; j < n; ++j) bound += abs(scaled[i * n + j]) * reach;
      if (bound > limit) return;
    }
  q = denominator.get_si();
  for (std::size_t k = 0; k < scaled.size(); ++k) (k < n * n ? p : g).push_back(scaled[k].get_si());
  exact = true;
}

std::vector<std::int64_t> CellUnits::Forced(std::span<const std::int64_t> cell, std::size_t input) const {
  std::vector<std::int64_t> y(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::int64_t sum = g[input * n + i];
    for (std::size_t j = 0; j < n; ++j) sum += p[i * n + j] * cell[j];
    y[i] = sum;
  }
  return y;
}

}  // namespace qsc::synth::certificate
