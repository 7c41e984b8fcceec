#pragma once
// Shared test helpers: random small specs with rational (often commensurable) data, the exact
// cell of a concrete state, and plainly written reference fixed points (repeat until stable).

#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "qsc/synth/abstraction/abstraction.hpp"
#include "qsc/synth/games/fixpoint.hpp"
#include "qsc/synth/model/spec.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"

namespace qsc::synth::testing {

/// 64-bit FNV-1a (offset basis 0xcbf29ce484222325, prime 0x100000001b3), the .qsct checksum.
inline std::uint64_t Fnv1a64(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : bytes) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

/// A .qsct file with its trailing checksum recomputed, so that a reader gets past it to what a
/// test edited.
inline std::string Resealed(std::string bytes) {
  const std::uint64_t h = Fnv1a64(std::string_view(bytes).substr(0, bytes.size() - 8));
  std::memcpy(&bytes[bytes.size() - 8], &h, 8);
  return bytes;
}

inline Rational RandomRational(std::mt19937& rng, int lo, int hi, std::vector<int> denominators) {
  std::uniform_int_distribution<int> den_pick(0, static_cast<int>(denominators.size()) - 1);
  const int d = denominators[den_pick(rng)];
  std::uniform_int_distribution<int> num(lo * d, hi * d);
  Rational r(num(rng), d);
  r.canonicalize();
  return r;
}

inline SynthesisOptions WithoutCertificate() {
  SynthesisOptions options;
  options.certify = false;
  return options;
}

/// k/d with d from `denominators` and 1 <= k <= d.
inline Rational RandomPositive(std::mt19937& rng, std::vector<int> denominators) {
  std::uniform_int_distribution<int> den_pick(0, static_cast<int>(denominators.size()) - 1);
  const int d = denominators[den_pick(rng)];
  Rational r(std::uniform_int_distribution<int>(1, d)(rng), d);
  r.canonicalize();
  return r;
}

/// A random spec with n = 1..3: half of them commensurable (integer A, input step = cell step).
inline Spec RandomSpec(std::mt19937& rng, std::size_t n) {
  Spec spec;
  spec.name = "random";
  std::bernoulli_distribution coin(0.5);
  const bool commensurable = coin(rng);
  const Rational step = commensurable ? Rational(1, 2) : RandomPositive(rng, {3, 4, 5});
  spec.A.assign(n, RationalVector(n));
  for (auto& row : spec.A)
    for (auto& a : row)
      a = commensurable ? RandomRational(rng, -2, 2, {1}) : RandomRational(rng, -2, 2, {1, 2, 3, 4});
  const std::size_t m = 1 + (n > 1 && coin(rng) ? 1 : 0);
  spec.B.assign(n, RationalVector(m, Rational(0)));
  for (std::size_t j = 0; j < m; ++j) spec.B[n - 1 - j][j] = 1;
  if (coin(rng)) spec.B[0][0] += RandomRational(rng, -1, 1, {2, 4});
  const Rational input_step = commensurable ? step : RandomPositive(rng, {2, 3, 4});
  std::vector<RationalVector> inputs;
  for (int k = -2; k <= 2; ++k) {
    if (m == 1) {
      inputs.push_back({Rational(k) * input_step});
    } else {
      for (int l = -1; l <= 1; ++l) inputs.push_back({Rational(k) * input_step, Rational(l) * input_step});
    }
  }
  spec.inputs = inputs;
  spec.step.assign(n, step);
  spec.offset.assign(n, Rational(0));
  if (!commensurable && coin(rng))
    for (auto& o : spec.offset) o = RandomRational(rng, 0, 0, {1}) + Rational(1, 7);
  if (coin(rng)) {
    Box w;
    for (std::size_t i = 0; i < n; ++i) {
      const Rational half = commensurable ? Rational(1, 4) : RandomRational(rng, 0, 1, {8, 10});
      w.lower.push_back(-half);
      w.upper.push_back(half * (coin(rng) ? 1 : 0));
    }
    spec.disturbance = w;
  }
  const int half_cells = n == 1 ? 6 : n == 2 ? 3 : 2;
  const Rational k = step * half_cells + step / 2;
  const Rational h = step * (half_cells / 2) + step / 2;
  spec.K = Box{RationalVector(n, -k), RationalVector(n, k)};
  spec.H = Box{RationalVector(n, -h), RationalVector(n, h)};
  spec.J = spec.H;
  return spec;
}

/// K made longest along its last axis (two cells up, one down), so that slabs split that axis.
inline void LengthenKAlongTheLastAxis(Spec& spec) {
  const std::size_t last = spec.n() - 1;
  spec.K.upper[last] += 2 * spec.step[last];
  spec.K.lower[last] -= spec.step[last];
}

/// The cell (half-open, rounds half up) of an exact point.
inline CellIndex ExactCell(const Spec& spec, const RationalVector& y) {
  CellIndex cell;
  for (std::size_t i = 0; i < y.size(); ++i)
    cell.push_back(Floor((y[i] - spec.offset[i]) / spec.step[i] + Rational(1, 2)).get_si());
  return cell;
}

inline RationalVector Image(const Spec& spec, const RationalVector& x, std::size_t input, const RationalVector& w) {
  RationalVector y(spec.n(), Rational(0));
  for (std::size_t i = 0; i < spec.n(); ++i) {
    for (std::size_t j = 0; j < spec.n(); ++j) y[i] += spec.A[i][j] * x[j];
    for (std::size_t j = 0; j < spec.m(); ++j) y[i] += spec.B[i][j] * spec.inputs[input][j];
    if (!w.empty()) y[i] += w[i];
  }
  return y;
}

// Samples of a half-open cell: per axis the lower face, interior points and points just below the
// upper face; all combinations (corners included), exact rationals.
inline std::vector<RationalVector> CellSamples(const Spec& spec, const CellIndex& cell) {
  const std::vector<Rational> fractions = {Rational(0), Rational(1, 3), Rational(1, 2), Rational(999, 1000)};
  std::vector<RationalVector> samples(1);
  for (std::size_t i = 0; i < spec.n(); ++i) {
    const Rational lower = spec.offset[i] + (Rational(Integer(static_cast<long>(cell[i]))) - Rational(1, 2)) * spec.step[i];
    std::vector<RationalVector> next;
    for (const RationalVector& s : samples)
      for (const Rational& f : fractions) {
        RationalVector t = s;
        t.push_back(lower + f * spec.step[i]);
        next.push_back(std::move(t));
      }
    samples = std::move(next);
  }
  return samples;
}

inline std::vector<RationalVector> DisturbanceSamples(const Spec& spec) {
  if (!spec.disturbance) return {RationalVector{}};
  std::vector<RationalVector> samples(1);
  for (std::size_t i = 0; i < spec.n(); ++i) {
    std::vector<RationalVector> next;
    for (const RationalVector& s : samples)
      for (const Rational& w : {spec.disturbance->lower[i], spec.disturbance->upper[i]}) {
        RationalVector t = s;
        t.push_back(w);
        next.push_back(std::move(t));
      }
    samples = std::move(next);
  }
  return samples;
}

// Cells meeting the closed interval hull of the image, widened by one cell: a superset of Post.
inline std::vector<CellIndex> HullCells(const Spec& spec, const CellIndex& cell, std::size_t input) {
  std::vector<std::int64_t> lo(spec.n(), std::numeric_limits<std::int64_t>::max()),
      hi(spec.n(), std::numeric_limits<std::int64_t>::min());
  for (const RationalVector& x : CellSamples(spec, cell))
    for (const RationalVector& w : DisturbanceSamples(spec)) {
      const CellIndex t = ExactCell(spec, Image(spec, x, input, w));
      for (std::size_t i = 0; i < spec.n(); ++i) {
        lo[i] = std::min(lo[i], t[i]);
        hi[i] = std::max(hi[i], t[i]);
      }
    }
  // The samples come within (1/1000)·Σ|A_ij|Δ_j < Δ_i of the true hull: one more cell each side.
  std::vector<CellIndex> cells(1);
  for (std::size_t i = 0; i < spec.n(); ++i) {
    std::vector<CellIndex> next;
    for (const CellIndex& c : cells)
      for (std::int64_t k = lo[i] - 1; k <= hi[i] + 1; ++k) {
        CellIndex t = c;
        t.push_back(k);
        next.push_back(std::move(t));
      }
    cells = std::move(next);
  }
  return cells;
}

// ---- reference fixed points: sets as vector<bool>, loops over all cells until nothing changes ----

using RefSet = std::vector<bool>;

inline RefSet RefCPre(const Abstraction& a, const RefSet& x) {
  RefSet result(a.cell_count(), false);
  for (std::uint32_t c = 0; c < a.cell_count(); ++c)
    for (std::uint32_t u = 0; u < a.input_count(); ++u) {
      const auto p = a.Pair(c, u);
      if (a.out(p)) continue;
      bool all = true;
      for (auto t : a.successors(p)) all = all && x[t];
      if (all) result[c] = true;
    }
  return result;
}

inline RefSet RefIntersect(const RefSet& a, const RefSet& b) {
  RefSet r(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) r[i] = a[i] && b[i];
  return r;
}

inline RefSet RefUnion(const RefSet& a, const RefSet& b) {
  RefSet r(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) r[i] = a[i] || b[i];
  return r;
}

inline RefSet RefInvariant(const Abstraction& a, const RefSet& h) {
  RefSet x = h;
  for (;;) {
    RefSet next = RefIntersect(h, RefCPre(a, x));
    if (next == x) return x;
    x = next;
  }
}

inline RefSet RefBasin(const Abstraction& a, const RefSet& h, Objective objective) {
  if (objective == Objective::kInvariance) return RefInvariant(a, h);
  RefSet y(a.cell_count(), false);
  for (;;) {
    RefSet next;
    if (objective == Objective::kReach) {
      next = RefUnion(h, RefCPre(a, y));
    } else {
      RefSet x(a.cell_count(), true);
      for (;;) {
        RefSet inner = RefUnion(RefIntersect(h, RefCPre(a, x)), RefCPre(a, y));
        if (inner == x) break;
        x = inner;
      }
      next = x;
    }
    if (next == y) return y;
    y = next;
  }
}

/// rank[c] = first i with c in A_i, A_0 = target, A_{i+1} = A_i ∪ CPre(A_i); -1 if never.
inline std::vector<int> RefRanks(const Abstraction& a, const RefSet& target) {
  std::vector<int> rank(a.cell_count(), -1);
  RefSet x = target;
  for (int i = 0;; ++i) {
    for (std::uint32_t c = 0; c < a.cell_count(); ++c)
      if (x[c] && rank[c] < 0) rank[c] = i;
    RefSet next = RefUnion(x, RefCPre(a, x));
    if (next == x) return rank;
    x = next;
  }
}

inline RefSet ToRef(const CellSet& s) { return RefSet(s.begin(), s.end()); }

}  // namespace qsc::synth::testing
