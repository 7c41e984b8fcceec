#include "qsc/synth/certificate/certify_memory.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <tuple>
#include <unordered_map>
#include <string>
#include <utility>
#include <vector>

#include "closed_loop_checks.hpp"
#include "meeting_condition.hpp"
#include "memory_node_checks.hpp"
#include "qsc/synth/model/seconds_since.hpp"
#include "table_checks.hpp"
#include "window_program.hpp"

namespace qsc::synth {
namespace {

using namespace certificate;
using runtime::MemoryNode;
using runtime::MemoryTable;

constexpr std::uint64_t kMaxCandidates = std::uint64_t{1} << 16;  // per (node, input)

// A window as one key: c_1, u_1, c_2, ..., u_{l−1}, c_l.
using WindowKey = std::vector<std::int64_t>;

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

// The window extended by (input, cell) and cut to its last `memory` cells.
struct Extension {
  std::vector<std::int64_t> cells;
  std::vector<std::int32_t> inputs;
};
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

// Closed intervals per axis, exact.
struct Hull {
  RationalVector lo, hi;
  bool empty = false;
};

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

struct KeyHash {
  template <class Sequence>
  std::size_t operator()(const Sequence& v) const {
    std::size_t h = 0x9e3779b97f4a7c15ULL;
    for (const auto& x : v) h = (h ^ static_cast<std::size_t>(x)) * 0x100000001b3ULL;
    return h;
  }
};

// The dynamics in cell units z = (x − o)/Δ over one denominator q: q·(A'z + γ_u) = P z + g_u,
// with A' = D⁻¹AD and γ_u = D⁻¹(A o + B u − o). `exact`: every value formed from cells of K
// (P z + g_u and q z) fits 64 bits.
struct CellUnits {
  bool exact = false;
  std::size_t n = 0;
  std::int64_t q = 1;
  std::vector<std::int64_t> p, g;  // n × n, inputs × n

  CellUnits() = default;
  CellUnits(const Spec& spec, const CellRanges& ranges) : n(spec.n()) {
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
  // P·cell + g_u.
  std::vector<std::int64_t> Forced(std::span<const std::int64_t> cell, std::size_t input) const {
    std::vector<std::int64_t> y(n);
    for (std::size_t i = 0; i < n; ++i) {
      std::int64_t sum = g[input * n + i];
      for (std::size_t j = 0; j < n; ++j) sum += p[i * n + j] * cell[j];
      y[i] = sum;
    }
    return y;
  }
};

}  // namespace

namespace certificate {

class MemoryCertifier {
 public:
  MemoryCertifier(const Spec& spec, const MemoryTable& table, unsigned memory, const StepProgress& progress,
                  Certificate& result)
      : spec_(spec), table_(table), memory_(memory), progress_(progress), result_(result), ranges_(spec), n_(spec.n()),
        reach_(spec.objective == Objective::kReach), units_(spec, ranges_), interval_spec_(spec) {}

  Check Run() {
    if (Check failed = Shape()) return failed;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
    if (Check failed = Nodes(static_cast<std::uint32_t>(table_.nodes.size()), edges)) return failed;
    auto checks_done = [&](std::uint64_t done) {
      if (progress_) progress_("closed loop", "checks", done, 3);
    };
    checks_done(0);
    CountJCoverage();
    checks_done(1);
    const std::size_t count = table_.nodes.size();
    const Graph graph(boost::edges_are_sorted, edges.begin(), edges.end(), static_cast<std::uint32_t>(count));
    edges = {};
    Condensation loop;
    if (Check failed = Condense(graph, static_cast<std::uint32_t>(count), loop)) return failed;
    checks_done(2);
    const LoopSubject subject{[&](std::uint32_t v) { return "node " + Name(v); },
                              [&](std::uint32_t v) { return Current(v); },
                              [&](std::uint32_t v) { return table_.nodes[v].steps; }, "the Safe nodes"};
    if (Check failed = CheckCycles(static_cast<std::uint32_t>(count), loop, safe_, reach_, subject)) return failed;
    Check steps = CheckSteps(static_cast<std::uint32_t>(count), graph, loop, safe_, reach_, subject, result_);
    checks_done(3);
    return steps;
  }

  // The table as a whole: its header and memory, every window well formed and unique.
  Check Shape() {
    if (Check failed = CheckTableMatchesSpec(spec_, table_)) return failed;
    if (table_.memory != memory_)
      return Failure{"the table has memory " + std::to_string(table_.memory) + ", the certificate was asked for " +
                         std::to_string(memory_),
                     std::nullopt};
    if (memory_ < 1 || memory_ > kMaxMemory)
      return Undecided("memory " + std::to_string(memory_) + " is outside 1.." + std::to_string(kMaxMemory));
    if (table_.nodes.size() >= std::numeric_limits<std::uint32_t>::max())
      return Undecided("the table has more than 2^32 - 2 nodes");
    return CheckWindows();
  }

  // The nodes before `checked`, each on its own (CheckNode); their closed-loop edges into `edges`.
  Check Nodes(std::uint32_t checked, std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges) {
    safe_.assign(table_.nodes.size(), 0);
    for (std::uint32_t v = 0; v < checked; ++v) {
      // Often: with generic data each node costs LPs.
      if (progress_ && v % 64 == 0)
        progress_("nodes", "checked, " + std::to_string(result_.linear_programs) + " LPs", v, checked);
      if (Check failed = CheckNode(v, edges)) return failed;
    }
    return std::nullopt;
  }

  const std::vector<std::uint8_t>& safe() const { return safe_; }
  std::string Name(std::uint32_t v) const {
    const MemoryNode& node = table_.nodes[v];
    return WindowText(node.cells, node.inputs, n_);
  }
  std::vector<std::int64_t> Current(std::uint32_t v) const {
    const MemoryNode& node = table_.nodes[v];
    return {node.cells.end() - static_cast<std::ptrdiff_t>(n_), node.cells.end()};
  }

  void CountJCoverage() {
    for (std::vector<std::int64_t> j = ranges_.j_lo;;) {
      ++result_.j_cells;
      if (!window_.contains(j)) {  // a one-cell window's key is its cell
        ++result_.j_cells_uncovered;
        if (!first_uncovered_) first_uncovered_ = j;
      }
      std::size_t i = n_;
      while (i > 0 && j[i - 1] == ranges_.j_hi[i - 1]) j[i - 1] = ranges_.j_lo[i - 1], --i;
      if (i == 0) break;
      ++j[i - 1];
    }
  }

  const std::optional<std::vector<std::int64_t>>& first_uncovered() const { return first_uncovered_; }

 private:
  Failure NodeFailure(std::uint32_t v, const std::string& what) const {
    return Failure{"node " + Name(v) + what, Current(v)};
  }

  // Every window well formed and unique; indexed by its key.
  Check CheckWindows() {
    for (std::uint32_t v = 0; v < table_.nodes.size(); ++v) {
      const MemoryNode& node = table_.nodes[v];
      const std::string number = "node #" + std::to_string(v);
      if (node.cells.empty() || node.cells.size() % n_ != 0)
        return Failure{number + " has " + std::to_string(node.cells.size()) + " cell coordinates, not 1 to " +
                           std::to_string(memory_) + " cells of " + std::to_string(n_),
                       std::nullopt};
      const std::size_t l = node.cells.size() / n_;
      if (l > memory_)
        return Failure{number + " has a window of " + std::to_string(l) + " cells, more than the memory " +
                           std::to_string(memory_),
                       std::nullopt};
      if (node.inputs.size() + 1 != l)
        return Failure{number + " has " + std::to_string(l) + " cells and " + std::to_string(node.inputs.size()) +
                           " inputs in its window (expected " + std::to_string(l - 1) + ")",
                       std::nullopt};
      for (std::int32_t u : node.inputs)
        if (u < 0 || static_cast<std::size_t>(u) >= spec_.inputs.size())
          return NodeFailure(v, " has input " + std::to_string(u) + " in its window, outside the alphabet");
      for (std::size_t t = 0; t < l; ++t)
        if (!InRange(node.cells.data() + t * n_, ranges_.k_lo, ranges_.k_hi))
          return NodeFailure(v, " has cell " + CellText(std::span(node.cells).subspan(t * n_, n_)) +
                                    ", which is not a cell of K");
      auto [it, inserted] = window_.try_emplace(KeyOf(node.cells, node.inputs, n_), v);
      if (!inserted) return NodeFailure(v, " appears twice (nodes #" + std::to_string(it->second) + " and #" +
                                               std::to_string(v) + ")");
      std::vector<std::uint32_t> steps;
      for (std::size_t t = 1; t < l; ++t)
        steps.push_back(StepId(std::span(node.cells).subspan((t - 1) * n_, n_), node.inputs[t - 1],
                               std::span(node.cells).subspan(t * n_, n_)));
      class_id_.push_back(ClassId(std::move(steps)));
    }
    return std::nullopt;
  }

  meeting::WindowLp Lp(const MemoryNode& node) const { return {node.cells, node.inputs}; }
  // Node v's LPs in interval arithmetic, set up once for the node.
  meeting::WindowProgram& Program(std::uint32_t v) {
    if (!program_ || program_node_ != v) program_.emplace(interval_spec_, Lp(table_.nodes[v])), program_node_ = v;
    return *program_;
  }

  // Translates. Write x_t = centre(c_t) + ξ_t: x_t = A x_{t−1} + B u + w gives
  // ξ_t = A ξ_{t−1} + w − d_t with d_t = centre(c_t) − A centre(c_{t−1}) − B u, so the knowledge
  // relative to the current centre depends only on the offsets d_t (a window's class), and so
  // do its interval hull and every LP below: each is decided once per class and position
  // relative to the current cell (Safe) or to A·centre + B·u (met cells). The offsets are kept
  // exact in cell units over one denominator when that fits 64 bits, else as rationals.
  std::uint32_t StepId(std::span<const std::int64_t> from, std::int32_t input, std::span<const std::int64_t> to) {
    if (units_.exact) {
      std::vector<std::int64_t> d = units_.Forced(from, static_cast<std::size_t>(input));
      for (std::size_t i = 0; i < n_; ++i) d[i] = units_.q * to[i] - d[i];
      return step_of_.try_emplace(std::move(d), static_cast<std::uint32_t>(step_of_.size())).first->second;
    }
    RationalVector d = meeting::ImageCentre(spec_, from, static_cast<std::size_t>(input));
    for (std::size_t i = 0; i < n_; ++i) d[i] = meeting::Centre(spec_, i, to[i]) - d[i];
    return rational_step_of_.try_emplace(std::move(d), static_cast<std::uint32_t>(rational_step_of_.size())).first->second;
  }
  std::uint32_t ClassId(std::vector<std::uint32_t> steps) {
    const auto [it, fresh] = class_of_.try_emplace(steps, static_cast<std::uint32_t>(class_of_.size()));
    if (fresh) class_steps_.push_back(std::move(steps));
    return it->second;
  }
  // A·centre(current) + B·u in cell units: its floor (base) and an id of its fractional part.
  Check Phase(std::uint32_t v, std::size_t input, std::uint32_t& phase, std::vector<std::int64_t>& base) {
    base.resize(n_);
    if (units_.exact) {
      std::vector<std::int64_t> residue = units_.Forced(Current(v), input);
      for (std::size_t i = 0; i < n_; ++i) {
        base[i] = residue[i] / units_.q - (residue[i] % units_.q < 0 ? 1 : 0);
        residue[i] -= base[i] * units_.q;
      }
      phase = phase_of_.try_emplace(std::move(residue), static_cast<std::uint32_t>(phase_of_.size())).first->second;
      return std::nullopt;
    }
    const RationalVector forced = meeting::ImageCentre(spec_, Current(v), input);
    std::vector<Rational> fraction(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      const Rational cells = (forced[i] - spec_.offset[i]) / spec_.step[i];
      const auto floor = ToIndex(Floor(cells));
      if (!floor) return Undecided("the image of node " + Name(v) + " lies beyond 64-bit cell indices");
      base[i] = *floor;
      fraction[i] = cells - Rational(Integer(static_cast<long>(*floor)));
    }
    phase = rational_phase_of_.try_emplace(std::move(fraction), static_cast<std::uint32_t>(rational_phase_of_.size()))
                .first->second;
    return std::nullopt;
  }

  // Meets(node, input, c) through the LP of the first window of its class at the same position
  // of c relative to A·centre + B·u (in cell units: c − base − phase).
  bool Meets(std::uint32_t v, std::size_t input, const std::vector<std::int64_t>& c, std::uint32_t phase,
             const std::vector<std::int64_t>& base) {
    MeetsKey key{};  // no allocation per candidate
    key[0] = class_id_[v], key[1] = phase;
    for (std::size_t i = 0; i < n_; ++i) key[2 + i] = c[i] - base[i];
    const auto [it, fresh] = meets_.try_emplace(key, false);
    if (fresh) {
      ++result_.linear_programs;
      const std::optional<bool> guided = Program(v).Meets(input, c, guided_lp_);
      if (guided) ++result_.guided_programs;
      it->second = guided ? *guided : meeting::LpWindowMeets(spec_, Lp(table_.nodes[v]), input, c, &result_.guided_programs);
    }
    return it->second;
  }

  // Safe: the knowledge's closure in the closed H, per axis and side (decided once per class and
  // current index on that axis); an LP only where the interval hull does not decide it.
  bool Safe(std::uint32_t v) {
    const MemoryNode& node = table_.nodes[v];
    std::optional<Hull> hull;
    for (std::size_t i = 0; i < n_; ++i)
      for (const bool above : {true, false}) {
        const std::int64_t index = node.cells[node.cells.size() - n_ + i];
        const auto [it, fresh] =
            safe_side_.try_emplace(SafeSideKey{class_id_[v], static_cast<std::int64_t>(i), above, index}, true);
        if (fresh) {
          if (!hull) hull = KnowledgeHull(spec_, node);
          const Rational& bound = above ? spec_.H.upper[i] : spec_.H.lower[i];
          if (!hull->empty && (above ? hull->hi[i] > bound : hull->lo[i] < bound)) {
            ++result_.linear_programs;
            std::optional<bool> beyond = Program(v).Beyond(i, bound, above, guided_lp_);
            if (beyond) ++result_.guided_programs;
            else beyond = meeting::LpWindowBeyond(spec_, Lp(node), i, bound, above, &result_.guided_programs);
            it->second = !*beyond;
          }
        }
        if (!it->second) return false;
      }
    return true;
  }

  // The candidate cells of (node, input) relative to base, from the interval hull of the first
  // window of its class and phase: lo − base, hi − base per axis; empty when the knowledge is.
  Check Candidates(std::uint32_t v, std::size_t input, std::uint32_t phase, const std::vector<std::int64_t>& base,
                   const std::vector<std::int64_t>*& range) {
    const auto [it, fresh] = candidates_.try_emplace(CandidatesKey{class_id_[v], static_cast<std::int64_t>(input), phase});
    range = &it->second;
    if (!fresh) return std::nullopt;
    const Hull hull = KnowledgeHull(spec_, table_.nodes[v]);
    if (hull.empty) return std::nullopt;
    const Hull image = Image(spec_, hull, input);
    std::uint64_t candidates = 1;
    for (std::size_t i = 0; i < n_; ++i) {
      // Half-open cells meeting the closed [lo, hi]: floor((lo − o)/Δ + 1/2) .. floor((hi − o)/Δ + 1/2).
      const auto low = ToIndex(Floor((image.lo[i] - spec_.offset[i]) / spec_.step[i] + Rational(1, 2)));
      const auto high = ToIndex(Floor((image.hi[i] - spec_.offset[i]) / spec_.step[i] + Rational(1, 2)));
      if (!low || !high) return Undecided("the image of node " + Name(v) + " lies beyond 64-bit cell indices");
      const Integer width = Integer(static_cast<long>(*high)) - Integer(static_cast<long>(*low)) + 1;
      if (width > Integer(static_cast<unsigned long>(kMaxCandidates / candidates)))
        return Undecided("the image of node " + Name(v) + " has more than " + std::to_string(kMaxCandidates) +
                         " candidate cells");
      candidates *= width.get_ui();
      it->second.push_back(*low - base[i]);
      it->second.push_back(*high - base[i]);
    }
    return std::nullopt;
  }

  // The cells the image of (node, input) meets, in lexicographic order; a failure for a met
  // cell outside K (those are decided first).
  Check MetCells(std::uint32_t v, std::size_t input, std::vector<std::vector<std::int64_t>>& met) {
    met.clear();
    std::uint32_t phase = 0;
    std::vector<std::int64_t> base;
    if (Check failed = Phase(v, input, phase, base)) return failed;
    const std::vector<std::int64_t>* range = nullptr;
    if (Check failed = Candidates(v, input, phase, base, range)) return failed;
    if (range->empty()) return std::nullopt;
    std::vector<std::int64_t> lo(n_), hi(n_);
    for (std::size_t i = 0; i < n_; ++i) lo[i] = base[i] + (*range)[2 * i], hi[i] = base[i] + (*range)[2 * i + 1];
    std::vector<std::vector<std::int64_t>> inside, outside;
    for (std::vector<std::int64_t> c = lo;;) {
      (InRange(c.data(), ranges_.k_lo, ranges_.k_hi) ? inside : outside).push_back(c);
      std::size_t i = n_;
      while (i > 0 && c[i - 1] == hi[i - 1]) c[i - 1] = lo[i - 1], --i;
      if (i == 0) break;
      ++c[i - 1];
    }
    result_.candidates += inside.size() + outside.size();
    for (const auto& c : outside)
      if (Meets(v, input, c, phase, base))
        return NodeFailure(v, " with input " + std::to_string(input) + " can leave K (reaches cell " + CellText(c) + ")");
    for (auto& c : inside)
      if (Meets(v, input, c, phase, base)) met.push_back(std::move(c));
    return std::nullopt;
  }

  // The class of the node's window extended by (its input, c) and cut to the memory; an id no
  // node has when the table has no window of that class.
  std::uint32_t ExtensionClass(std::uint32_t v, const std::vector<std::int64_t>& c) {
    std::vector<std::uint32_t> steps = class_steps_[class_id_[v]];
    steps.push_back(StepId(Current(v), table_.nodes[v].input, c));
    if (steps.size() + 1 > memory_) steps.erase(steps.begin());
    const auto it = class_of_.find(steps);
    return it == class_of_.end() ? MemoryTable::kNone : it->second;
  }

  std::string NodeRef(std::uint32_t t) const {
    return t < table_.nodes.size() ? "node " + Name(t) : "node #" + std::to_string(t) + ", which does not exist";
  }

  Check CheckNode(std::uint32_t v, std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges) {
    const MemoryNode& node = table_.nodes[v];
    safe_[v] = Safe(v);
    for (std::size_t k = 0; k < node.next.size(); ++k) {
      if (node.next[k].first.size() != n_) return NodeFailure(v, " has a next entry whose cell has the wrong dimension");
      if (k > 0 && !(node.next[k - 1].first < node.next[k].first))
        return NodeFailure(v, " has next entries not sorted by cell, or a cell twice (" +
                                  CellText(node.next[k].first) + ")");
    }
    if (node.input < 0 || static_cast<std::size_t>(node.input) >= spec_.inputs.size()) {
      if (node.input != -1) return NodeFailure(v, " has an input outside the alphabet");
      if (!(reach_ && safe_[v])) return NodeFailure(v, " has no input");
      if (!node.next.empty()) return NodeFailure(v, " has no input but next entries");
      return std::nullopt;
    }
    const auto input = static_cast<std::size_t>(node.input);
    const std::string with = " with input " + std::to_string(node.input);
    if (Check failed = MetCells(v, input, met_)) return failed;
    result_.transitions += met_.size();
    const bool in_graph = !(reach_ && safe_[v]);
    std::size_t k = 0;
    for (const auto& c : met_) {
      if (k < node.next.size() && node.next[k].first < c)
        return NodeFailure(v, with + " has a next entry for cell " + CellText(node.next[k].first) +
                                  ", which it cannot reach");
      if (k == node.next.size() || node.next[k].first != c)
        return NodeFailure(v, with + " reaches cell " + CellText(c) + ", which has no next entry");
      const std::uint32_t target = node.next[k++].second;
      if (target >= table_.nodes.size() || Current(target) != c || class_id_[target] != ExtensionClass(v, c)) {
        const Extension e = Extend(node, node.input, c, n_, memory_);
        return NodeFailure(v, with + ": the next entry for cell " + CellText(c) + " points at " + NodeRef(target) +
                                  ", which is neither node " + WindowText(e.cells, e.inputs, n_) +
                                  " nor a translate of it");
      }
      if (in_graph) edges.emplace_back(v, target);
    }
    if (k < node.next.size())
      return NodeFailure(v, with + " has a next entry for cell " + CellText(node.next[k].first) +
                                ", which it cannot reach");
    if (edges.size() >= std::numeric_limits<std::uint32_t>::max())
      return Undecided("the closed loop has more than 2^32 - 1 transitions");
    return std::nullopt;
  }

  const Spec& spec_;
  const MemoryTable& table_;
  unsigned memory_;
  StepProgress progress_;  // a copy: callers pass temporaries
  Certificate& result_;
  CellRanges ranges_;
  std::size_t n_;
  bool reach_;
  std::unordered_map<WindowKey, std::uint32_t, KeyHash> window_;
  CellUnits units_;
  meeting::IntervalSpec interval_spec_;
  std::optional<meeting::WindowProgram> program_;
  std::uint32_t program_node_ = 0;
  meeting::GuidedLp guided_lp_;
  std::unordered_map<std::vector<std::int64_t>, std::uint32_t, KeyHash> step_of_, phase_of_;  // exact in 64 bits
  std::map<std::vector<Rational>, std::uint32_t> rational_step_of_, rational_phase_of_;      // otherwise
  std::unordered_map<std::vector<std::uint32_t>, std::uint32_t, KeyHash> class_of_;  // the step ids of a class
  std::vector<std::vector<std::uint32_t>> class_steps_;           // by class id
  std::vector<std::uint32_t> class_id_;                           // per node
  using MeetsKey = std::array<std::int64_t, 2 + kMaxDimension>;
  std::unordered_map<MeetsKey, bool, KeyHash> meets_;  // class, phase, c − base
  using SafeSideKey = std::array<std::int64_t, 4>;  // class, axis, side, c_axis
  using CandidatesKey = std::array<std::int64_t, 3>;  // class, input, phase
  std::unordered_map<SafeSideKey, bool, KeyHash> safe_side_;
  std::unordered_map<CandidatesKey, std::vector<std::int64_t>, KeyHash> candidates_;
  std::vector<std::uint8_t> safe_;
  std::vector<std::vector<std::int64_t>> met_;
  std::optional<std::vector<std::int64_t>> first_uncovered_;
};

}  // namespace certificate

MemoryNodeChecks::MemoryNodeChecks(const Spec& spec, const runtime::MemoryTable& table, unsigned memory,
                                   const StepProgress& progress, Certificate& result)
    : certifier_(std::make_unique<certificate::MemoryCertifier>(spec, table, memory, progress, result)) {}
MemoryNodeChecks::~MemoryNodeChecks() = default;
Check MemoryNodeChecks::Shape() { return certifier_->Shape(); }
Check MemoryNodeChecks::Nodes(std::uint32_t checked, std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges) {
  return certifier_->Nodes(checked, edges);
}
void MemoryNodeChecks::CountJCoverage() { certifier_->CountJCoverage(); }
const std::vector<std::uint8_t>& MemoryNodeChecks::safe() const { return certifier_->safe(); }
std::string MemoryNodeChecks::Name(std::uint32_t v) const { return certifier_->Name(v); }
std::vector<std::int64_t> MemoryNodeChecks::Current(std::uint32_t v) const { return certifier_->Current(v); }
const std::optional<std::vector<std::int64_t>>& MemoryNodeChecks::first_uncovered() const {
  return certifier_->first_uncovered();
}

Certificate CertifyMemory(const Spec& spec, const runtime::MemoryTable& table, unsigned memory,
                          const StepProgress& progress) {
  const auto start = std::chrono::steady_clock::now();
  Certificate result;
  result.entries = table.nodes.size();
  result.arithmetic = "gmp";  // every decision is an exact LP over GMP integers
  certificate::MemoryCertifier certifier(spec, table, memory, progress, result);
  const Check failed = certifier.Run();
  Conclude(result, failed, certifier.first_uncovered(), "start node");
  result.seconds = SecondsSince(start);
  return result;
}

}  // namespace qsc::synth
