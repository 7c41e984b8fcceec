#include "qsc/synth/certify.hpp"

#define CGAL_QP_NO_ASSERTIONS
#include <CGAL/Gmpz.h>
#include <CGAL/QP_functions.h>
#include <CGAL/QP_models.h>

#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/strong_components.hpp>

#include <chrono>
#include <map>
#include <sstream>

namespace qsc::synth {
namespace {

using Program = CGAL::Quadratic_program<CGAL::Gmpz>;
using Solution = CGAL::Quadratic_program_solution<CGAL::Gmpz>;

std::string CellText(const std::vector<std::int64_t>& cell) {
  std::ostringstream out;
  out << "[";
  for (std::size_t i = 0; i < cell.size(); ++i) out << (i ? ", " : "") << cell[i];
  out << "]";
  return out.str();
}

Rational Centre(const Spec& spec, std::size_t axis, std::int64_t k) {
  return spec.offset[axis] + Rational(Integer(static_cast<long>(k))) * spec.step[axis];
}

// The half-open cell lies inside the closed box (its closure does).
bool CellInside(const Spec& spec, const std::vector<std::int64_t>& cell, const Box& box) {
  for (std::size_t i = 0; i < spec.n(); ++i) {
    const Rational c = Centre(spec, i, cell[i]);
    if (c - spec.step[i] / 2 < box.lower[i] || c + spec.step[i] / 2 > box.upper[i]) return false;
  }
  return true;
}

// Rows a·v <= b over the variables v = (x, w, s), scaled to integers one row at a time.
class LinearSystem {
 public:
  explicit LinearSystem(std::size_t variables) : variables_(variables) {}

  void Add(std::vector<Rational> a, Rational b) {
    a.push_back(b);
    const Integer scale = CommonDenominator(a);
    std::vector<CGAL::Gmpz> row;
    for (const Rational& x : a) row.emplace_back(Integer(x * scale).get_mpz_t());
    rows_.push_back(std::move(row));
  }

  // max s subject to the rows; true when the optimum is positive.
  bool PositiveSlackFeasible() const {
    Program lp(CGAL::SMALLER, false, 0, false, 0);
    for (std::size_t i = 0; i < rows_.size(); ++i) {
      for (std::size_t j = 0; j < variables_; ++j)
        if (rows_[i][j] != 0) lp.set_a(static_cast<int>(j), static_cast<int>(i), rows_[i][j]);
      lp.set_b(static_cast<int>(i), rows_[i][variables_]);
    }
    lp.set_c(static_cast<int>(variables_ - 1), -1);
    const Solution solution = CGAL::solve_linear_program(lp, CGAL::Gmpz());
    if (solution.is_infeasible()) return false;
    return CGAL::sign(solution.objective_value_numerator()) * CGAL::sign(solution.objective_value_denominator()) < 0;
  }

 private:
  std::size_t variables_;
  std::vector<std::vector<CGAL::Gmpz>> rows_;
};

}  // namespace

namespace {

// The meeting test depends on cell, input and target only through the offset
// d = A·centre(cell) + B·u − centre(target): with ξ = x − centre(cell) in [−Δ/2, Δ/2),
// y − centre(target) = A·ξ + d + w must lie in [−Δ/2, Δ/2). One LP over (ξ, w, s).
bool LpMeetsAtOffset(const Spec& spec, const RationalVector& d) {
  const std::size_t n = spec.n();
  const bool has_w = spec.disturbance.has_value();
  const std::size_t x0 = 0, w0 = n, s = has_w ? 2 * n : n, vars = s + 1;
  LinearSystem system(vars);
  auto unit = [&](std::size_t j, Rational value) {
    std::vector<Rational> a(vars, Rational(0));
    a[j] = value;
    return a;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Rational half = spec.step[i] / 2;
    system.Add(unit(x0 + i, -1), half);  // ξ_i >= −Δ_i/2
    auto strict = unit(x0 + i, 1);
    strict[s] = 1;
    system.Add(strict, half);  // ξ_i + s <= Δ_i/2
    if (has_w) {
      system.Add(unit(w0 + i, -1), -spec.disturbance->lower[i]);
      system.Add(unit(w0 + i, 1), spec.disturbance->upper[i]);
    }
    // η_i = (A ξ)_i + w_i + d_i with η_i >= −Δ_i/2 and η_i + s <= Δ_i/2.
    std::vector<Rational> eta(vars, Rational(0));
    for (std::size_t j = 0; j < n; ++j) eta[x0 + j] = spec.A[i][j];
    if (has_w) eta[w0 + i] = 1;
    std::vector<Rational> minus_eta = eta;
    for (Rational& a : minus_eta) a = -a;
    system.Add(minus_eta, half + d[i]);
    eta[s] = 1;
    system.Add(eta, half - d[i]);
  }
  system.Add(unit(s, 1), 1);  // bounded objective
  return system.PositiveSlackFeasible();
}

RationalVector Offset(const Spec& spec, const std::vector<std::int64_t>& cell, std::size_t input,
                      const std::vector<std::int64_t>& target) {
  const std::size_t n = spec.n();
  RationalVector d(n, Rational(0));
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) d[i] += spec.A[i][j] * Centre(spec, j, cell[j]);
    for (std::size_t j = 0; j < spec.m(); ++j) d[i] += spec.B[i][j] * spec.inputs[input][j];
    d[i] -= Centre(spec, i, target[i]);
  }
  return d;
}

}  // namespace

bool LpMeets(const Spec& spec, const std::vector<std::int64_t>& cell, std::size_t input,
             const std::vector<std::int64_t>& target) {
  return LpMeetsAtOffset(spec, Offset(spec, cell, input, target));
}

namespace {

// Cells that meet the closed interval hull of the image: a superset of the successors.
std::vector<std::vector<std::int64_t>> Candidates(const Spec& spec, const std::vector<std::int64_t>& cell,
                                                  std::size_t input) {
  const std::size_t n = spec.n();
  std::vector<std::int64_t> lo(n), hi(n);
  for (std::size_t i = 0; i < n; ++i) {
    Rational min = 0, max = 0;
    for (std::size_t j = 0; j < n; ++j) {
      const Rational a = spec.A[i][j], c = Centre(spec, j, cell[j]), h = spec.step[j] / 2;
      const Rational e1 = a * (c - h), e2 = a * (c + h);
      min += e1 < e2 ? e1 : e2;
      max += e1 < e2 ? e2 : e1;
    }
    for (std::size_t j = 0; j < spec.m(); ++j) {
      min += spec.B[i][j] * spec.inputs[input][j];
      max += spec.B[i][j] * spec.inputs[input][j];
    }
    if (spec.disturbance) {
      min += spec.disturbance->lower[i];
      max += spec.disturbance->upper[i];
    }
    lo[i] = Floor((min - spec.offset[i]) / spec.step[i] - Rational(1, 2)).get_si() + 1;
    hi[i] = Floor((max - spec.offset[i]) / spec.step[i] + Rational(1, 2)).get_si();
  }
  std::vector<std::vector<std::int64_t>> cells;
  std::vector<std::int64_t> j = lo;
  for (;;) {
    cells.push_back(j);
    std::size_t i = n;
    while (i > 0 && j[i - 1] == hi[i - 1]) j[i - 1] = lo[i - 1], --i;
    if (i == 0) break;
    ++j[i - 1];
  }
  return cells;
}

bool SameText(const std::vector<std::string>& text, const RationalVector& values) {
  if (text.size() != values.size()) return false;
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::optional<Rational> parsed = ParseRational(text[i]);
    if (!parsed || *parsed != values[i]) return false;
  }
  return true;
}

}  // namespace

Certificate Certify(const Spec& spec, const runtime::ControllerTable& table) {
  const auto start = std::chrono::steady_clock::now();
  Certificate result;
  result.entries = table.entries.size();
  auto finish = [&](std::string failure, std::optional<std::vector<std::int64_t>> cell) {
    result.ok = false;
    result.failure = std::move(failure);
    result.failing_cell = std::move(cell);
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
  };

  const std::size_t n = spec.n();
  if (!SameText(table.step_exact, spec.step) || !SameText(table.offset_exact, spec.offset))
    return finish("the table's grid (step/offset) differs from the spec's output quantizer", std::nullopt);
  if (table.inputs_exact.size() != spec.inputs.size())
    return finish("the table's alphabet has " + std::to_string(table.inputs_exact.size()) +
                      " inputs, the spec's " + std::to_string(spec.inputs.size()),
                  std::nullopt);
  for (std::size_t u = 0; u < spec.inputs.size(); ++u)
    if (!SameText(table.inputs_exact[u], spec.inputs[u]))
      return finish("input " + std::to_string(u) + " of the table differs from the spec's alphabet", std::nullopt);

  const bool reach = spec.objective == Objective::kReach;
  const std::size_t count = table.entries.size();
  std::vector<std::uint8_t> in_h(count);
  using Graph = boost::adjacency_list<boost::vecS, boost::vecS, boost::directedS>;
  Graph graph(count);
  std::vector<std::vector<std::size_t>> successors(count);
  std::map<RationalVector, bool> lp_answers;
  for (std::size_t e = 0; e < count; ++e) {
    const runtime::TableEntry& entry = table.entries[e];
    const std::string name = "cell " + CellText(entry.cell);
    if (entry.cell.size() != n) return finish(name + ": wrong dimension", entry.cell);
    if (!CellInside(spec, entry.cell, spec.K)) return finish(name + " is not a cell of K", entry.cell);
    in_h[e] = CellInside(spec, entry.cell, spec.H);
    if (entry.input < 0) {
      if (reach && in_h[e]) continue;
      return finish(name + " has no input", entry.cell);
    }
    const std::size_t input = static_cast<std::size_t>(entry.input);
    for (const auto& target : Candidates(spec, entry.cell, input)) {
      // Translates of one configuration share the LP's answer: solve each offset once.
      ++result.candidates;
      const RationalVector d = Offset(spec, entry.cell, input, target);
      auto [known, inserted] = lp_answers.try_emplace(d, false);
      if (inserted) {
        known->second = LpMeetsAtOffset(spec, d);
        ++result.linear_programs;
      }
      if (!known->second) continue;
      if (!CellInside(spec, target, spec.K))
        return finish(name + " with input " + std::to_string(entry.input) + " can leave K (reaches cell " +
                          CellText(target) + ")",
                      entry.cell);
      const runtime::TableEntry* next = table.Lookup(target);
      if (next == nullptr)
        return finish(name + " with input " + std::to_string(entry.input) + " reaches cell " + CellText(target) +
                          ", which has no entry",
                      entry.cell);
      const std::size_t t = static_cast<std::size_t>(next - table.entries.data());
      successors[e].push_back(t);
      // For reach the run is over once in H: H cells' edges do not count towards cycles.
      if (!(reach && in_h[e])) boost::add_edge(e, t, graph);
      ++result.transitions;
    }
  }

  // Cycles: for practical stability / invariance each must lie in H; for reach there may be none
  // before H is reached (the graph has no edges out of H cells then).
  std::vector<int> component(count);
  const int components = count ? boost::strong_components(graph, component.data()) : 0;
  std::vector<std::size_t> size(components, 0);
  for (std::size_t e = 0; e < count; ++e) ++size[component[e]];
  for (std::size_t e = 0; e < count; ++e) {
    bool cyclic = size[component[e]] > 1;
    for (std::size_t t : successors[e]) cyclic = cyclic || (t == e && !(reach && in_h[e]));
    if (!cyclic) continue;
    if (reach || !in_h[e])
      return finish("cell " + CellText(table.entries[e].cell) + " lies on a closed-loop cycle " +
                        (reach ? "that never visits H" : "that leaves H"),
                    table.entries[e].cell);
  }

  // Worst-case steps: the longest closed-loop path into the region F the loop never leaves again
  // (H itself for reach; else the largest successor-closed set of H cells). Cells that can reach a
  // cycle outside F have no bound.
  std::vector<std::uint8_t> in_f(in_h);
  if (!reach) {
    for (bool changed = true; changed;) {
      changed = false;
      for (std::size_t e = 0; e < count; ++e) {
        if (!in_f[e]) continue;
        for (std::size_t t : successors[e])
          if (!in_f[t]) {
            in_f[e] = 0;
            changed = true;
            break;
          }
      }
    }
  }
  std::vector<std::vector<std::size_t>> predecessors(count);
  std::vector<std::size_t> pending(count, 0);
  for (std::size_t e = 0; e < count; ++e)
    for (std::size_t t : successors[e]) {
      predecessors[t].push_back(e);
      ++pending[e];
    }
  constexpr std::uint32_t kUnbounded = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> steps(count, kUnbounded), longest(count, 0);
  std::vector<std::size_t> ready;
  for (std::size_t e = 0; e < count; ++e)
    if (in_f[e]) {
      steps[e] = 0;
      ready.push_back(e);
    }
  while (!ready.empty()) {
    const std::size_t done = ready.back();
    ready.pop_back();
    for (std::size_t p : predecessors[done]) {
      if (in_f[p]) continue;
      longest[p] = std::max(longest[p], steps[done]);
      if (--pending[p] == 0) {
        steps[p] = longest[p] + 1;
        ready.push_back(p);
      }
    }
  }
  for (std::size_t e = 0; e < count; ++e) {
    const runtime::TableEntry& entry = table.entries[e];
    const bool bounded = steps[e] != kUnbounded;
    if (bounded) {
      result.max_steps = std::max(result.max_steps.value_or(0), steps[e]);
    } else {
      ++result.unbounded_entries;
    }
    const bool claim_ok = bounded ? entry.steps == steps[e] : !entry.steps.has_value();
    if (!claim_ok)
      return finish("cell " + CellText(entry.cell) + " claims steps " +
                        (entry.steps ? std::to_string(*entry.steps) : std::string("null")) +
                        ", the closed loop needs " + (bounded ? std::to_string(steps[e]) : std::string("unbounded")),
                    entry.cell);
  }

  // Coverage of J (outer cells: every initial state in J).
  std::vector<std::int64_t> lo(n), hi(n);
  for (std::size_t i = 0; i < n; ++i) {
    lo[i] = Floor((spec.J.lower[i] - spec.offset[i]) / spec.step[i] - Rational(1, 2)).get_si() + 1;
    hi[i] = Floor((spec.J.upper[i] - spec.offset[i]) / spec.step[i] + Rational(1, 2)).get_si();
  }
  result.ok = true;
  result.j_covered = true;
  std::vector<std::int64_t> j = lo;
  for (;;) {
    ++result.j_cells;
    if (table.Lookup(j) == nullptr) {
      ++result.j_cells_uncovered;
      if (result.j_covered) {
        result.j_covered = false;
        result.failure = "J cell " + CellText(j) + " has no entry";
        result.failing_cell = j;
      }
    }
    std::size_t i = n;
    while (i > 0 && j[i - 1] == hi[i - 1]) j[i - 1] = lo[i - 1], --i;
    if (i == 0) break;
    ++j[i - 1];
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace qsc::synth
