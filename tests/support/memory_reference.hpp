#pragma once
// An independent, plainly written reference for output-word (memory-L) controllers, for tests.
//
// Written from the semantics alone (no engine code: only Spec, Rational and CGAL's exact LP
// solver). A node is a window (c_1, u_1, c_2, ..., u_{l-1}, c_l) of l <= L cells of K and the
// inputs between them; its knowledge is the set of states x_l compatible with it:
//   { x_l : exists x_1..x_{l-1}, w_1..w_{l-1} in W, x_s in cell(c_s), x_{s+1} = A x_s + B u_s + w_s }
// with half-open cells [o + (k - 1/2)Δ, o + (k + 1/2)Δ) and the closed disturbance box W.
//
// Two decision methods:
//  * kIntervals (n = 1 only): the knowledge is an interval with an open/closed flag per end,
//    propagated forward exactly: K(prefix, u, c) = cell(c) ∩ (A·K(prefix) + B u + W). A > 0 keeps
//    the ends and flags, A < 0 swaps the ends with their flags, A = 0 gives the closed point {0};
//    adding the closed W adds the ends and keeps the flags; the intersection keeps, at an equal
//    end, closed only if both are closed. The met cells are those from the image interval's lowest
//    point (floor((lo - o)/Δ + 1/2), whether lo is included or not, since cells are closed below) to
//    its highest (floor((hi - o)/Δ + 1/2) if hi is included, else ceil((hi - o)/Δ + 1/2) - 1).
//  * kLinearPrograms (any n): one exact LP (CGAL, Gmpz) per question over the lifted variables
//    (x_1..x_l, w_1..w_l); every strict row a·v < b is written a·v + s <= b with one slack s in
//    [0, 1], s is maximised, and the system with its strict rows is feasible iff the LP is
//    feasible with optimum s > 0. Met cells: candidates from the interval hull of A·cl(cell(c_l))
//    + B u + W, each decided by an LP (the candidates outside K first: one met one makes the pair
//    out, and the successors of out pairs are not needed). Safe: for each axis i, the knowledge
//    with x_l,i > H_upper_i and with x_l,i < H_lower_i are both infeasible.
//  kAuto chooses kIntervals for n = 1, kLinearPrograms otherwise.
//
// The fixed points are iterated over all nodes until nothing changes.

#include <CGAL/Gmpz.h>
#include <CGAL/QP_functions.h>
#include <CGAL/QP_models.h>

#include <algorithm>
#include <cstdint>
#include <deque>
#include <map>
#include <set>
#include <stdexcept>
#include <utility>
#include <vector>

#include "qsc/synth/model/exact.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth::testing {

struct NodeFacts {
  bool safe = false, invariant = false, basin = false;
  bool operator==(const NodeFacts&) const = default;
};

/// A window flattened: c_1 (n integers), u_1, c_2 (n integers), ..., u_{l-1}, c_l.
using WindowKey = std::vector<std::int64_t>;

struct MemoryReference {
  std::uint64_t nodes = 0, transitions = 0, out_pairs = 0, safe_nodes = 0, invariant_nodes = 0, basin_nodes = 0;
  std::uint64_t basin_start_cells = 0;  // K cells whose start node is in Basin
  std::uint64_t k_cells = 0, j_cells = 0;
  bool j_covered = false;
  /// Every node by its window.
  std::map<WindowKey, NodeFacts> windows;
  /// succ per (window, input index) for the pairs that are not out (sorted, no repeats); out pairs
  /// are absent here and listed in `out`.
  std::map<std::pair<WindowKey, std::uint32_t>, std::vector<WindowKey>> successors;
  std::set<std::pair<WindowKey, std::uint32_t>> out;
};

enum class ReferenceMethod { kAuto, kIntervals, kLinearPrograms };

namespace memory_reference_detail {

inline std::int64_t FloorInt(const Rational& q) {
  Integer f;
  mpz_fdiv_q(f.get_mpz_t(), q.get_num_mpz_t(), q.get_den_mpz_t());
  if (!f.fits_slong_p()) throw std::overflow_error("reference: cell index too large");
  return f.get_si();
}

inline std::int64_t CeilInt(const Rational& q) {
  Integer f;
  mpz_cdiv_q(f.get_mpz_t(), q.get_num_mpz_t(), q.get_den_mpz_t());
  if (!f.fits_slong_p()) throw std::overflow_error("reference: cell index too large");
  return f.get_si();
}

inline Rational Q(std::int64_t k) { return Rational(static_cast<long>(k)); }

inline Rational CellLower(const Spec& spec, std::size_t i, std::int64_t k) {
  return spec.offset[i] + (Q(k) - Rational(1, 2)) * spec.step[i];
}
inline Rational CellUpper(const Spec& spec, std::size_t i, std::int64_t k) {
  return spec.offset[i] + (Q(k) + Rational(1, 2)) * spec.step[i];
}
/// The cell index (per axis) of a point: floor((y - o)/Δ + 1/2).
inline std::int64_t CellOf(const Spec& spec, std::size_t i, const Rational& y) {
  return FloorInt((y - spec.offset[i]) / spec.step[i] + Rational(1, 2));
}

struct Range {
  std::vector<std::int64_t> lo, hi;
  bool Contains(const std::vector<std::int64_t>& c) const {
    for (std::size_t i = 0; i < c.size(); ++i)
      if (c[i] < lo[i] || c[i] > hi[i]) return false;
    return true;
  }
  std::vector<std::vector<std::int64_t>> Cells() const {
    std::vector<std::vector<std::int64_t>> cells(1);
    for (std::size_t i = 0; i < lo.size(); ++i) {
      std::vector<std::vector<std::int64_t>> next;
      for (const auto& c : cells)
        for (std::int64_t k = lo[i]; k <= hi[i]; ++k) {
          auto t = c;
          t.push_back(k);
          next.push_back(std::move(t));
        }
      cells = std::move(next);
    }
    return cells;
  }
};

/// Cells whose closure lies in the closed box: lower(k) >= box.lower and upper(k) <= box.upper.
inline Range InnerRange(const Spec& spec, const Box& box) {
  Range r;
  for (std::size_t i = 0; i < spec.n(); ++i) {
    r.lo.push_back(CeilInt((box.lower[i] - spec.offset[i]) / spec.step[i] + Rational(1, 2)));
    r.hi.push_back(FloorInt((box.upper[i] - spec.offset[i]) / spec.step[i] - Rational(1, 2)));
  }
  return r;
}

/// Half-open cells that meet the closed box: lower(k) <= box.upper and upper(k) > box.lower.
inline Range OuterRange(const Spec& spec, const Box& box) {
  Range r;
  for (std::size_t i = 0; i < spec.n(); ++i) {
    r.lo.push_back(FloorInt((box.lower[i] - spec.offset[i]) / spec.step[i] - Rational(1, 2)) + 1);
    r.hi.push_back(FloorInt((box.upper[i] - spec.offset[i]) / spec.step[i] + Rational(1, 2)));
  }
  return r;
}

inline RationalVector InputImage(const Spec& spec, std::uint32_t u) {
  RationalVector b(spec.n(), Rational(0));
  for (std::size_t i = 0; i < spec.n(); ++i)
    for (std::size_t j = 0; j < spec.m(); ++j) b[i] += spec.B[i][j] * spec.inputs[u][j];
  return b;
}

using Cell = std::vector<std::int64_t>;

struct Window {
  std::vector<Cell> cells;
  std::vector<std::uint32_t> inputs;  // cells.size() - 1 of them

  WindowKey Key() const {
    WindowKey key;
    for (std::size_t s = 0; s < cells.size(); ++s) {
      if (s > 0) key.push_back(inputs[s - 1]);
      key.insert(key.end(), cells[s].begin(), cells[s].end());
    }
    return key;
  }
  /// The window extended by (u, c) and cut to its last `memory` cells.
  Window Extended(std::uint32_t u, const Cell& c, unsigned memory) const {
    Window w = *this;
    w.inputs.push_back(u);
    w.cells.push_back(c);
    while (w.cells.size() > memory) {
      w.cells.erase(w.cells.begin());
      w.inputs.erase(w.inputs.begin());
    }
    return w;
  }
};

// ---------------------------------------------------------------- n = 1: exact intervals

struct Interval {
  bool empty = true;
  Rational lo, hi;
  bool lo_closed = false, hi_closed = false;

  static Interval Make(Rational lo, bool lo_closed, Rational hi, bool hi_closed) {
    Interval r;
    r.lo = std::move(lo);
    r.hi = std::move(hi);
    r.lo_closed = lo_closed;
    r.hi_closed = hi_closed;
    r.empty = r.lo > r.hi || (r.lo == r.hi && !(lo_closed && hi_closed));
    return r;
  }
};

inline Interval CellInterval(const Spec& spec, std::int64_t k) {
  return Interval::Make(CellLower(spec, 0, k), true, CellUpper(spec, 0, k), false);
}

inline Interval Scale(const Interval& x, const Rational& a) {
  if (x.empty) return x;
  if (a > 0) return Interval::Make(a * x.lo, x.lo_closed, a * x.hi, x.hi_closed);
  if (a < 0) return Interval::Make(a * x.hi, x.hi_closed, a * x.lo, x.lo_closed);
  return Interval::Make(Rational(0), true, Rational(0), true);
}

/// x + [lo, hi] with the closed interval [lo, hi]: the ends add, the flags stay.
inline Interval AddClosed(const Interval& x, const Rational& lo, const Rational& hi) {
  if (x.empty) return x;
  return Interval::Make(x.lo + lo, x.lo_closed, x.hi + hi, x.hi_closed);
}

inline Interval Intersect(const Interval& x, const Interval& y) {
  if (x.empty) return x;
  if (y.empty) return y;
  Rational lo;
  bool lo_closed;
  if (x.lo > y.lo) {
    lo = x.lo, lo_closed = x.lo_closed;
  } else if (y.lo > x.lo) {
    lo = y.lo, lo_closed = y.lo_closed;
  } else {
    lo = x.lo, lo_closed = x.lo_closed && y.lo_closed;
  }
  Rational hi;
  bool hi_closed;
  if (x.hi < y.hi) {
    hi = x.hi, hi_closed = x.hi_closed;
  } else if (y.hi < x.hi) {
    hi = y.hi, hi_closed = y.hi_closed;
  } else {
    hi = x.hi, hi_closed = x.hi_closed && y.hi_closed;
  }
  return Interval::Make(lo, lo_closed, hi, hi_closed);
}

/// A x + B u + W for x in the interval (n = 1).
inline Interval ImageInterval(const Spec& spec, const Interval& x, std::uint32_t u) {
  const Rational bu = InputImage(spec, u)[0];
  const Rational wl = spec.disturbance ? spec.disturbance->lower[0] : Rational(0);
  const Rational wu = spec.disturbance ? spec.disturbance->upper[0] : Rational(0);
  return AddClosed(Scale(x, spec.A[0][0]), bu + wl, bu + wu);
}

inline Interval KnowledgeInterval(const Spec& spec, const Window& window) {
  Interval x = CellInterval(spec, window.cells[0][0]);
  for (std::size_t s = 1; s < window.cells.size(); ++s)
    x = Intersect(CellInterval(spec, window.cells[s][0]), ImageInterval(spec, x, window.inputs[s - 1]));
  return x;
}

/// The cells an interval meets, lowest to highest (empty for the empty interval).
inline std::vector<Cell> MetCells(const Spec& spec, const Interval& y) {
  if (y.empty) return {};
  const std::int64_t lo = CellOf(spec, 0, y.lo);
  const std::int64_t hi =
      y.hi_closed ? CellOf(spec, 0, y.hi) : CeilInt((y.hi - spec.offset[0]) / spec.step[0] + Rational(1, 2)) - 1;
  std::vector<Cell> cells;
  for (std::int64_t k = lo; k <= hi; ++k) cells.push_back({k});
  return cells;
}

// ---------------------------------------------------------------- any n: exact LPs

struct LpRow {
  RationalVector a;  // coefficients over the variables
  int sense = 0;     // -1: a·v <= b, 0: a·v == b, +1: a·v >= b
  Rational b;
  bool strict = false;  // < or > instead of <= or >=
};

struct LpSystem {
  std::size_t vars = 0;
  std::vector<LpRow> rows;

  LpRow& Add(int sense, Rational b, bool strict = false) {
    rows.push_back(LpRow{RationalVector(vars, Rational(0)), sense, std::move(b), strict});
    return rows.back();
  }
};

/// Whether the system (strict rows included) has a solution; one exact LP with slack s in [0, 1].
inline bool Feasible(const LpSystem& system) {
  using Program = CGAL::Quadratic_program<CGAL::Gmpz>;
  Program lp(CGAL::SMALLER, false, 0, false, 0);  // free variables by default
  const int s = static_cast<int>(system.vars);
  int row = 0;
  for (const LpRow& r : system.rows) {
    if (r.strict && r.sense == 0) throw std::logic_error("reference: strict equality");
    std::vector<Rational> values = r.a;
    values.push_back(r.b);
    Integer d = 1;
    for (const Rational& v : values) mpz_lcm(d.get_mpz_t(), d.get_mpz_t(), v.get_den_mpz_t());
    bool zero = true;
    for (std::size_t j = 0; j < r.a.size(); ++j) {
      if (r.a[j] == 0) continue;
      zero = false;
      const Rational scaled = r.a[j] * d;
      lp.set_a(static_cast<int>(j), row, CGAL::Gmpz(scaled.get_num_mpz_t()));
    }
    if (zero && !r.strict) {  // 0 (rel) b: decided here
      const int c = sgn(Rational(0) - r.b);
      if ((r.sense < 0 && c > 0) || (r.sense == 0 && c != 0) || (r.sense > 0 && c < 0)) return false;
      continue;
    }
    const Rational rhs = r.b * d;
    lp.set_b(row, CGAL::Gmpz(rhs.get_num_mpz_t()));
    lp.set_r(row, r.sense < 0 ? CGAL::SMALLER : r.sense == 0 ? CGAL::EQUAL : CGAL::LARGER);
    if (r.strict) {
      // a·v + s <= b for a·v < b; a·v - s >= b for a·v > b (rows scaled by d > 0).
      lp.set_a(s, row, CGAL::Gmpz(d.get_mpz_t()) * (r.sense < 0 ? 1 : -1));
    }
    ++row;
  }
  lp.set_l(s, true, 0);
  lp.set_u(s, true, 1);
  lp.set_c(s, -1);  // minimise -s
  if (row == 0) {   // nothing left but s: put one trivial row in, s <= 1
    lp.set_a(s, 0, 1);
    lp.set_b(0, 1);
  }
  const auto solution = CGAL::solve_linear_program(lp, CGAL::Gmpz());
  if (solution.is_infeasible()) return false;
  if (!solution.is_optimal()) throw std::logic_error("reference: LP neither infeasible nor optimal");
  // optimum -s* < 0  <=>  s* > 0
  return CGAL::sign(solution.objective_value_numerator()) * CGAL::sign(solution.objective_value_denominator()) < 0;
}

/// The lifted system of a window's knowledge: variables x_1..x_l, then w_1..w_{l-1} (with a
/// disturbance), plus `extra` more blocks of n (w_l, ...) for the caller; `x_last` is where x_l starts.
struct Lifted {
  LpSystem system;
  std::size_t x_last = 0;
  std::size_t extra = 0;  // first variable of the caller's extra blocks
};

inline void AddDisturbanceRows(const Spec& spec, LpSystem& system, std::size_t first) {
  for (std::size_t i = 0; i < spec.n(); ++i) {
    system.Add(+1, spec.disturbance->lower[i]).a[first + i] = 1;
    system.Add(-1, spec.disturbance->upper[i]).a[first + i] = 1;
  }
}

inline void AddCellRows(const Spec& spec, LpSystem& system, std::size_t first, const Cell& c) {
  for (std::size_t i = 0; i < spec.n(); ++i) {
    system.Add(+1, CellLower(spec, i, c[i])).a[first + i] = 1;
    system.Add(-1, CellUpper(spec, i, c[i]), true).a[first + i] = 1;
  }
}

inline Lifted KnowledgeSystem(const Spec& spec, const Window& window, std::size_t extra_blocks) {
  const std::size_t n = spec.n(), l = window.cells.size();
  const bool dist = spec.disturbance.has_value();
  Lifted lifted;
  LpSystem& sys = lifted.system;
  const std::size_t w0 = l * n;
  lifted.extra = w0 + (dist ? (l - 1) * n : 0);
  sys.vars = lifted.extra + extra_blocks * n;
  lifted.x_last = (l - 1) * n;
  for (std::size_t s = 0; s < l; ++s) AddCellRows(spec, sys, s * n, window.cells[s]);
  for (std::size_t s = 0; s + 1 < l; ++s) {
    if (dist) AddDisturbanceRows(spec, sys, w0 + s * n);
    const RationalVector bu = InputImage(spec, window.inputs[s]);
    for (std::size_t i = 0; i < n; ++i) {  // x_{s+1,i} - (A x_s)_i - w_{s,i} = (B u_s)_i
      LpRow& r = sys.Add(0, bu[i]);
      r.a[(s + 1) * n + i] = 1;
      for (std::size_t j = 0; j < n; ++j) r.a[s * n + j] -= spec.A[i][j];
      if (dist) r.a[w0 + s * n + i] = -1;
    }
  }
  return lifted;
}

/// Does some state of the knowledge, with some w in W, reach cell c under input u?
inline bool MeetsLp(const Spec& spec, const Window& window, std::uint32_t u, const Cell& c) {
  const std::size_t n = spec.n();
  const bool dist = spec.disturbance.has_value();
  Lifted lifted = KnowledgeSystem(spec, window, dist ? 1 : 0);
  LpSystem& sys = lifted.system;
  if (dist) AddDisturbanceRows(spec, sys, lifted.extra);
  const RationalVector bu = InputImage(spec, u);
  for (std::size_t i = 0; i < n; ++i) {
    // y_i = (A x_l)_i + (B u)_i + w_{l,i};  lower <= y_i < upper
    for (int side = 0; side < 2; ++side) {
      LpRow& r = side == 0 ? sys.Add(+1, CellLower(spec, i, c[i]) - bu[i])
                           : sys.Add(-1, CellUpper(spec, i, c[i]) - bu[i], true);
      for (std::size_t j = 0; j < n; ++j) r.a[lifted.x_last + j] += spec.A[i][j];
      if (dist) r.a[lifted.extra + i] = 1;
    }
  }
  return Feasible(sys);
}

inline bool SafeLp(const Spec& spec, const Window& window) {
  for (std::size_t i = 0; i < spec.n(); ++i)
    for (int side = 0; side < 2; ++side) {
      Lifted lifted = KnowledgeSystem(spec, window, 0);
      // side 0: x_l,i > H_upper_i; side 1: x_l,i < H_lower_i
      LpRow& r = side == 0 ? lifted.system.Add(+1, spec.H.upper[i], true) : lifted.system.Add(-1, spec.H.lower[i], true);
      r.a[lifted.x_last + i] = 1;
      if (Feasible(lifted.system)) return false;
    }
  return true;
}

/// Candidate cells: those meeting the closed interval hull of A·cl(cell(c_l)) + B u + W.
inline std::vector<Cell> CandidateCells(const Spec& spec, const Cell& last, std::uint32_t u) {
  const std::size_t n = spec.n();
  const RationalVector bu = InputImage(spec, u);
  Range r;
  for (std::size_t i = 0; i < n; ++i) {
    Rational lo = bu[i], hi = bu[i];
    if (spec.disturbance) lo += spec.disturbance->lower[i], hi += spec.disturbance->upper[i];
    for (std::size_t j = 0; j < n; ++j) {
      const Rational p = spec.A[i][j] * CellLower(spec, j, last[j]), q = spec.A[i][j] * CellUpper(spec, j, last[j]);
      lo += std::min(p, q);
      hi += std::max(p, q);
    }
    r.lo.push_back(CellOf(spec, i, lo));
    r.hi.push_back(CellOf(spec, i, hi));
  }
  return r.Cells();
}

}  // namespace memory_reference_detail

/// The memory-L abstraction, its fixed points and J's coverage, by `method`.
inline MemoryReference ReferenceMemory(const Spec& spec, unsigned memory, ReferenceMethod method = ReferenceMethod::kAuto) {
  namespace d = memory_reference_detail;
  if (memory < 1) throw std::invalid_argument("reference: memory must be at least 1");
  if (method == ReferenceMethod::kAuto) method = spec.n() == 1 ? ReferenceMethod::kIntervals : ReferenceMethod::kLinearPrograms;
  if (method == ReferenceMethod::kIntervals && spec.n() != 1) throw std::invalid_argument("reference: intervals need n = 1");
  const d::Range k_range = d::InnerRange(spec, spec.K);
  const std::vector<d::Cell> k_cells = k_range.Cells();
  const std::uint32_t inputs = static_cast<std::uint32_t>(spec.inputs.size());

  // Explore the nodes from the start nodes through the pairs that are not out.
  std::vector<d::Window> nodes;
  std::map<WindowKey, std::size_t> id;
  std::deque<std::size_t> queue;
  auto visit = [&](const d::Window& w) {
    const WindowKey key = w.Key();
    auto [it, inserted] = id.emplace(key, nodes.size());
    if (inserted) {
      nodes.push_back(w);
      queue.push_back(it->second);
    }
    return it->second;
  };
  for (const d::Cell& c : k_cells) visit(d::Window{{c}, {}});

  std::vector<bool> safe;
  // succ[node][u]: successor node ids, or empty with out[node][u].
  std::vector<std::vector<std::vector<std::size_t>>> succ;
  std::vector<std::vector<bool>> out;
  MemoryReference ref;
  while (!queue.empty()) {
    const std::size_t node = queue.front();
    queue.pop_front();
    const d::Window window = nodes[node];
    if (succ.size() <= node) succ.resize(node + 1), out.resize(node + 1), safe.resize(node + 1);
    succ[node].assign(inputs, {});
    out[node].assign(inputs, false);
    d::Interval knowledge;
    if (method == ReferenceMethod::kIntervals) {
      knowledge = d::KnowledgeInterval(spec, window);
      if (knowledge.empty) throw std::logic_error("reference: a node with empty knowledge");
      // closure within the closed H
      safe[node] = knowledge.lo >= spec.H.lower[0] && knowledge.hi <= spec.H.upper[0];
    } else {
      safe[node] = d::SafeLp(spec, window);
    }
    for (std::uint32_t u = 0; u < inputs; ++u) {
      std::vector<d::Cell> met;
      bool is_out = false;
      if (method == ReferenceMethod::kIntervals) {
        met = d::MetCells(spec, d::ImageInterval(spec, knowledge, u));
        for (const d::Cell& c : met) is_out = is_out || !k_range.Contains(c);
      } else {
        std::vector<d::Cell> candidates = d::CandidateCells(spec, window.cells.back(), u);
        std::stable_partition(candidates.begin(), candidates.end(), [&](const d::Cell& c) { return !k_range.Contains(c); });
        for (const d::Cell& c : candidates) {
          if (!d::MeetsLp(spec, window, u, c)) continue;
          if (!k_range.Contains(c)) {
            is_out = true;
            break;
          }
          met.push_back(c);
        }
      }
      if (met.empty() && !is_out) throw std::logic_error("reference: an image that meets no cell");
      if (is_out) {
        out[node][u] = true;
        ++ref.out_pairs;
        continue;
      }
      std::set<std::size_t> targets;
      for (const d::Cell& c : met) targets.insert(visit(window.Extended(u, c, memory)));
      succ[node][u].assign(targets.begin(), targets.end());
      ref.transitions += targets.size();
    }
  }
  const std::size_t count = nodes.size();

  // Fixed points, iterated plainly until stable.
  using Set = std::vector<bool>;
  auto cpre = [&](const Set& x) {
    Set r(count, false);
    for (std::size_t v = 0; v < count; ++v)
      for (std::uint32_t u = 0; u < inputs && !r[v]; ++u) {
        if (out[v][u]) continue;
        bool all = true;
        for (std::size_t t : succ[v][u]) all = all && x[t];
        r[v] = all;
      }
    return r;
  };
  auto meet = [&](const Set& a, const Set& b) {
    Set r(count);
    for (std::size_t v = 0; v < count; ++v) r[v] = a[v] && b[v];
    return r;
  };
  auto join = [&](const Set& a, const Set& b) {
    Set r(count);
    for (std::size_t v = 0; v < count; ++v) r[v] = a[v] || b[v];
    return r;
  };
  Set inv(count, true);
  for (;;) {
    Set next = meet(safe, cpre(inv));
    if (next == inv) break;
    inv = next;
  }
  Set basin;
  if (spec.objective == Objective::kInvariance) {
    basin = inv;
  } else {
    Set y(count, false);
    for (;;) {
      Set next;
      if (spec.objective == Objective::kReach) {
        next = join(safe, cpre(y));
      } else {
        Set x(count, true);
        for (;;) {
          Set inner = join(meet(safe, cpre(x)), cpre(y));
          if (inner == x) break;
          x = inner;
        }
        next = x;
      }
      if (next == y) break;
      y = next;
    }
    basin = y;
  }

  ref.nodes = count;
  ref.k_cells = k_cells.size();
  for (std::size_t v = 0; v < count; ++v) {
    const WindowKey key = nodes[v].Key();
    ref.windows[key] = NodeFacts{safe[v], inv[v], basin[v]};
    ref.safe_nodes += safe[v];
    ref.invariant_nodes += inv[v];
    ref.basin_nodes += basin[v];
    for (std::uint32_t u = 0; u < inputs; ++u) {
      if (out[v][u]) {
        ref.out.insert({key, u});
        continue;
      }
      std::vector<WindowKey> targets;
      for (std::size_t t : succ[v][u]) targets.push_back(nodes[t].Key());
      std::sort(targets.begin(), targets.end());
      ref.successors[{key, u}] = std::move(targets);
    }
  }
  for (const d::Cell& c : k_cells) ref.basin_start_cells += basin[id.at(d::Window{{c}, {}}.Key())];
  const d::Range j_range = d::OuterRange(spec, spec.J);
  ref.j_covered = true;
  for (const d::Cell& c : j_range.Cells()) {
    ++ref.j_cells;
    if (!k_range.Contains(c) || !basin[id.at(d::Window{{c}, {}}.Key())]) ref.j_covered = false;
  }
  return ref;
}

// A window's translation key, computed here from the spec alone: its current cell and its
// offsets centre(c_t) − A·centre(c_{t−1}) − B·u_{t−1}. Windows with one key have one knowledge
// (translated) and one future: the engine's nodes are the keys.
std::vector<Rational> TranslationKey(const Spec& spec, const WindowKey& window) {
  const std::size_t n = spec.n(), l = (window.size() + 1) / (n + 1);
  auto centre = [&](std::size_t t) {
    RationalVector x(n);
    for (std::size_t i = 0; i < n; ++i)
      x[i] = spec.offset[i] + Rational(Integer(static_cast<long>(window[t * (n + 1) + i]))) * spec.step[i];
    return x;
  };
  std::vector<Rational> key;
  for (std::size_t i = 0; i < n; ++i) key.emplace_back(Integer(static_cast<long>(window[window.size() - n + i])));
  for (std::size_t t = 1; t < l; ++t) {
    const RationalVector from = centre(t - 1), to = centre(t);
    const auto u = static_cast<std::size_t>(window[t * (n + 1) - 1]);
    for (std::size_t i = 0; i < n; ++i) {
      Rational d = to[i];
      for (std::size_t j = 0; j < n; ++j) d -= spec.A[i][j] * from[j];
      for (std::size_t j = 0; j < spec.m(); ++j) d -= spec.B[i][j] * spec.inputs[u][j];
      key.push_back(d);
    }
  }
  return key;
}

// The reference's windows merged by key: how many nodes, Safe, invariant and basin nodes, and
// transitions (distinct successor keys per pair that is not out) that leaves; `consistent`:
// every window of a key has the same facts (else merging would not be exact).
struct TranslateCounts {
  std::uint64_t nodes = 0, safe = 0, invariant = 0, basin = 0, transitions = 0;
  bool consistent = true;
};

inline TranslateCounts CountTranslates(const Spec& spec, const MemoryReference& ref) {
  TranslateCounts counts;
  std::map<std::vector<Rational>, NodeFacts> facts_of;
  std::set<std::pair<std::vector<Rational>, std::uint32_t>> pairs;
  for (const auto& [window, facts] : ref.windows) {
    const auto key = TranslationKey(spec, window);
    const auto [it, fresh] = facts_of.emplace(key, facts);
    if (!fresh) {
      counts.consistent = counts.consistent && it->second == facts;
      continue;
    }
    counts.safe += facts.safe, counts.invariant += facts.invariant, counts.basin += facts.basin;
  }
  for (const auto& [pair, successors] : ref.successors) {
    if (!pairs.emplace(TranslationKey(spec, pair.first), pair.second).second) continue;
    std::set<std::vector<Rational>> keys;
    for (const WindowKey& s : successors) keys.insert(TranslationKey(spec, s));
    counts.transitions += keys.size();
  }
  counts.nodes = facts_of.size();
  return counts;
}

}  // namespace qsc::synth::testing
