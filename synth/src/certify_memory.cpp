#include "qsc/synth/certify_memory.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <tuple>
#include <string>
#include <utility>
#include <vector>

#include "closed_loop_checks.hpp"
#include "meeting_condition.hpp"
#include "table_checks.hpp"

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

class MemoryCertifier {
 public:
  MemoryCertifier(const Spec& spec, const MemoryTable& table, unsigned memory, Certificate& result)
      : spec_(spec), table_(table), memory_(memory), result_(result), ranges_(spec), n_(spec.n()),
        reach_(spec.objective == Objective::kReach) {}

  Check Run() {
    if (Check failed = CheckTableMatchesSpec(spec_, table_)) return failed;
    if (table_.memory != memory_)
      return Failure{"the table has memory " + std::to_string(table_.memory) + ", the certificate was asked for " +
                         std::to_string(memory_),
                     std::nullopt};
    if (memory_ < 1 || memory_ > kMaxMemory)
      return Undecided("memory " + std::to_string(memory_) + " is outside 1.." + std::to_string(kMaxMemory));
    if (table_.nodes.size() >= std::numeric_limits<std::uint32_t>::max())
      return Undecided("the table has more than 2^32 - 2 nodes");
    if (Check failed = CheckWindows()) return failed;
    const std::size_t count = table_.nodes.size();
    safe_.assign(count, 0);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
    for (std::uint32_t v = 0; v < count; ++v)
      if (Check failed = CheckNode(v, edges)) return failed;
    CountJCoverage();
    const Graph graph(boost::edges_are_sorted, edges.begin(), edges.end(), static_cast<std::uint32_t>(count));
    edges = {};
    Condensation loop;
    if (Check failed = Condense(graph, static_cast<std::uint32_t>(count), loop)) return failed;
    const LoopSubject subject{[&](std::uint32_t v) { return "node " + Name(v); },
                              [&](std::uint32_t v) { return Current(v); },
                              [&](std::uint32_t v) { return table_.nodes[v].steps; }, "the Safe nodes"};
    if (Check failed = CheckCycles(static_cast<std::uint32_t>(count), loop, safe_, reach_, subject)) return failed;
    return CheckSteps(static_cast<std::uint32_t>(count), graph, loop, safe_, reach_, subject, result_);
  }

  const std::optional<std::vector<std::int64_t>>& first_uncovered() const { return first_uncovered_; }

 private:
  std::string Name(std::uint32_t v) const {
    const MemoryNode& node = table_.nodes[v];
    return WindowText(node.cells, node.inputs, n_);
  }
  std::vector<std::int64_t> Current(std::uint32_t v) const {
    const MemoryNode& node = table_.nodes[v];
    return {node.cells.end() - static_cast<std::ptrdiff_t>(n_), node.cells.end()};
  }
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
      std::vector<Rational> offsets;
      for (std::size_t t = 1; t < l; ++t) {
        const RationalVector d = Offset(std::span(node.cells).subspan((t - 1) * n_, n_), node.inputs[t - 1],
                                        std::span(node.cells).subspan(t * n_, n_));
        offsets.insert(offsets.end(), d.begin(), d.end());
      }
      class_id_.push_back(ClassId(std::move(offsets)));
    }
    return std::nullopt;
  }

  meeting::WindowLp Lp(const MemoryNode& node) const { return {node.cells, node.inputs}; }

  // Translates. Write x_t = centre(c_t) + ξ_t: x_t = A x_{t−1} + B u + w gives
  // ξ_t = A ξ_{t−1} + w − d_t with d_t = centre(c_t) − A centre(c_{t−1}) − B u, so the knowledge
  // relative to the current centre depends only on the offsets d_t. Windows with the same
  // offsets (a class) have translated knowledge, and every LP below is decided once per class
  // and relative position.
  RationalVector Offset(std::span<const std::int64_t> from, std::int32_t input, std::span<const std::int64_t> to) const {
    RationalVector d = meeting::ImageCentre(spec_, from, static_cast<std::size_t>(input));
    for (std::size_t i = 0; i < n_; ++i) d[i] = meeting::Centre(spec_, i, to[i]) - d[i];
    return d;
  }
  std::uint32_t ClassId(std::vector<Rational> offsets) {
    const auto [it, fresh] = class_of_.try_emplace(offsets, static_cast<std::uint32_t>(class_of_.size()));
    if (fresh) class_offsets_.push_back(std::move(offsets));
    return it->second;
  }

  // Meets(node, input, c) through the LP of the first window of its class at the same position
  // of c relative to A·centre + B·u (in cell units: c − base − phase).
  bool Meets(std::uint32_t v, std::size_t input, const std::vector<std::int64_t>& c, std::uint32_t phase,
             const std::vector<std::int64_t>& base) {
    std::vector<std::int64_t> key{class_id_[v], phase};
    for (std::size_t i = 0; i < n_; ++i) key.push_back(c[i] - base[i]);
    const auto [it, fresh] = meets_.try_emplace(std::move(key), false);
    if (fresh) {
      ++result_.linear_programs;
      it->second = meeting::LpWindowMeets(spec_, Lp(table_.nodes[v]), input, c);
    }
    return it->second;
  }
  bool Beyond(std::uint32_t v, std::size_t axis, const Rational& bound, bool above) {
    const MemoryNode& node = table_.nodes[v];
    const Rational relative = bound - meeting::Centre(spec_, axis, node.cells[node.cells.size() - n_ + axis]);
    const auto [it, fresh] = beyond_.try_emplace(std::make_tuple(class_id_[v], axis, above, relative), false);
    if (fresh) {
      ++result_.linear_programs;
      it->second = meeting::LpWindowBeyond(spec_, Lp(node), axis, bound, above);
    }
    return it->second;
  }

  // Safe: the knowledge's closure in the closed H, per axis and side; an LP only where the hull
  // does not decide it.
  bool Safe(std::uint32_t v, const Hull& hull) {
    if (hull.empty) return true;
    for (std::size_t i = 0; i < n_; ++i) {
      if (hull.hi[i] > spec_.H.upper[i] && Beyond(v, i, spec_.H.upper[i], true)) return false;
      if (hull.lo[i] < spec_.H.lower[i] && Beyond(v, i, spec_.H.lower[i], false)) return false;
    }
    return true;
  }

  // The cells the image of (node, input) meets, in lexicographic order; a failure for a met
  // cell outside K (those are decided first).
  Check MetCells(std::uint32_t v, const Hull& hull, std::size_t input, std::vector<std::vector<std::int64_t>>& met) {
    met.clear();
    if (hull.empty) return std::nullopt;
    const Hull image = Image(spec_, hull, input);
    std::vector<std::int64_t> lo(n_), hi(n_);
    std::uint64_t candidates = 1;
    for (std::size_t i = 0; i < n_; ++i) {
      // Half-open cells meeting the closed [lo, hi]: floor((lo − o)/Δ + 1/2) .. floor((hi − o)/Δ + 1/2).
      const auto low = ToIndex(Floor((image.lo[i] - spec_.offset[i]) / spec_.step[i] + Rational(1, 2)));
      const auto high = ToIndex(Floor((image.hi[i] - spec_.offset[i]) / spec_.step[i] + Rational(1, 2)));
      if (!low || !high) return Undecided("the image of node " + Name(v) + " lies beyond 64-bit cell indices");
      lo[i] = *low, hi[i] = *high;
      const Integer width = Integer(static_cast<long>(hi[i])) - Integer(static_cast<long>(lo[i])) + 1;
      if (width > Integer(static_cast<unsigned long>(kMaxCandidates / candidates)))
        return Undecided("the image of node " + Name(v) + " has more than " + std::to_string(kMaxCandidates) +
                         " candidate cells");
      candidates *= width.get_ui();
      if (candidates > kMaxCandidates)
        return Undecided("the image of node " + Name(v) + " has more than " + std::to_string(kMaxCandidates) +
                         " candidate cells");
    }
    std::vector<std::vector<std::int64_t>> inside, outside;
    for (std::vector<std::int64_t> c = lo;;) {
      (InRange(c.data(), ranges_.k_lo, ranges_.k_hi) ? inside : outside).push_back(c);
      std::size_t i = n_;
      while (i > 0 && c[i - 1] == hi[i - 1]) c[i - 1] = lo[i - 1], --i;
      if (i == 0) break;
      ++c[i - 1];
    }
    result_.candidates += candidates;
    // A·centre + B·u in cell units, as its floor (base) and fractional part (phase).
    const RationalVector forced = meeting::ImageCentre(spec_, Current(v), input);
    std::vector<Rational> phase(n_);
    std::vector<std::int64_t> base(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      const Rational cells = (forced[i] - spec_.offset[i]) / spec_.step[i];
      const auto floor = ToIndex(Floor(cells));
      if (!floor) return Undecided("the image of node " + Name(v) + " lies beyond 64-bit cell indices");
      base[i] = *floor;
      phase[i] = cells - Rational(Integer(static_cast<long>(*floor)));
    }
    const std::uint32_t phase_id =
        phase_of_.try_emplace(std::move(phase), static_cast<std::uint32_t>(phase_of_.size())).first->second;
    for (const auto& c : outside)
      if (Meets(v, input, c, phase_id, base))
        return NodeFailure(v, " with input " + std::to_string(input) + " can leave K (reaches cell " + CellText(c) + ")");
    for (auto& c : inside)
      if (Meets(v, input, c, phase_id, base)) met.push_back(std::move(c));
    return std::nullopt;
  }

  // The class of the node's window extended by (its input, c) and cut to the memory; an id no
  // node has when the table has no window of that class.
  std::uint32_t ExtensionClass(std::uint32_t v, const std::vector<std::int64_t>& c) {
    const MemoryNode& node = table_.nodes[v];
    std::vector<Rational> offsets = class_offsets_[class_id_[v]];
    const RationalVector d = Offset(Current(v), node.input, c);
    offsets.insert(offsets.end(), d.begin(), d.end());
    if (offsets.size() / n_ + 1 > memory_) offsets.erase(offsets.begin(), offsets.begin() + static_cast<std::ptrdiff_t>(n_));
    const auto it = class_of_.find(offsets);
    return it == class_of_.end() ? MemoryTable::kNone : it->second;
  }

  std::string NodeRef(std::uint32_t t) const {
    return t < table_.nodes.size() ? "node " + Name(t) : "node #" + std::to_string(t) + ", which does not exist";
  }

  Check CheckNode(std::uint32_t v, std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges) {
    const MemoryNode& node = table_.nodes[v];
    const Hull hull = KnowledgeHull(spec_, node);
    safe_[v] = Safe(v, hull);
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
    if (Check failed = MetCells(v, hull, input, met_)) return failed;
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

  const Spec& spec_;
  const MemoryTable& table_;
  unsigned memory_;
  Certificate& result_;
  CellRanges ranges_;
  std::size_t n_;
  bool reach_;
  std::map<WindowKey, std::uint32_t> window_;
  std::map<std::vector<Rational>, std::uint32_t> class_of_;  // the offsets of a class
  std::vector<std::vector<Rational>> class_offsets_;         // by class id
  std::vector<std::uint32_t> class_id_;                      // per node
  std::map<std::vector<Rational>, std::uint32_t> phase_of_;
  std::map<std::vector<std::int64_t>, bool> meets_;  // class, phase, c − base
  std::map<std::tuple<std::uint32_t, std::size_t, bool, Rational>, bool> beyond_;
  std::vector<std::uint8_t> safe_;
  std::vector<std::vector<std::int64_t>> met_;
  std::optional<std::vector<std::int64_t>> first_uncovered_;
};

}  // namespace

Certificate CertifyMemory(const Spec& spec, const runtime::MemoryTable& table, unsigned memory) {
  const auto start = std::chrono::steady_clock::now();
  Certificate result;
  result.entries = table.nodes.size();
  result.arithmetic = "gmp";  // every decision is an exact LP over GMP integers
  MemoryCertifier certifier(spec, table, memory, result);
  const Check failed = certifier.Run();
  if (failed) {
    result.ok = false;
    result.undecided = failed->undecided;
    result.failure = failed->what;
    result.failing_cell = failed->cell;
  } else {
    result.ok = true;
    result.j_covered = !certifier.first_uncovered();
    if (const auto& j = certifier.first_uncovered()) {
      result.failure = "J cell " + CellText(*j) + " has no start node";
      result.failing_cell = *j;
    }
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace qsc::synth
