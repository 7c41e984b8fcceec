#include "qsc/synth/certificate/certify_memory.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <exception>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <thread>
#include <tuple>
#include <unordered_map>
#include <string>
#include <utility>
#include <vector>

#include "closed_loop_checks.hpp"
#include "meeting_condition.hpp"
#include "memory_node_checks.hpp"
#include "memory_windows.hpp"
#include "qsc/synth/model/seconds_since.hpp"
#include "table_checks.hpp"
#include "window_program.hpp"

namespace qsc::synth {
namespace certificate {
namespace {

using runtime::MemoryNode;
using runtime::MemoryTable;

constexpr std::uint64_t kMaxCandidates = std::uint64_t{1} << 16;  // per (node, input)
// A thread for at least this many nodes.
constexpr std::uint32_t kNodesPerThread = 256;
constexpr std::uint32_t kNodesPerReport = 64;

using Edges = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

// What a thread's node checks count, added to the certificate's totals at the end.
struct NodeCounts {
  std::uint64_t transitions = 0, candidates = 0, linear_programs = 0, guided_programs = 0;
};

}  // namespace

class MemoryCertifier {
 public:
  MemoryCertifier(const Spec& spec, const MemoryTable& table, unsigned memory, const StepProgress& progress,
                  Certificate& result, unsigned threads)
      : spec_(spec), table_(table), memory_(memory), progress_(progress), result_(result), ranges_(spec), n_(spec.n()),
        reach_(spec.objective == Objective::kReach), units_(spec, ranges_), interval_spec_(spec),
        threads_(threads != 0 ? threads : std::max(1u, std::thread::hardware_concurrency())) {}

  Check Run() {
    if (Check failed = Shape()) return failed;
    Edges edges;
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

  // The nodes before `checked`, each on its own (NodeChecker::Check), over the threads in
  // contiguous ranges; their closed-loop edges into `edges` in node order. A failure is the first
  // failing node's, as one thread would find it: a thread stops at its first failure and gives up
  // its range once a node before it has failed.
  Check Nodes(std::uint32_t checked, Edges& edges);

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
  class NodeChecker;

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

  // Translates. Write x_t = centre(c_t) + ξ_t: x_t = A x_{t−1} + B u + w gives
  // ξ_t = A ξ_{t−1} + w − d_t with d_t = centre(c_t) − A centre(c_{t−1}) − B u, so the knowledge
  // relative to the current centre depends only on the offsets d_t (a window's class), and so
  // do its interval hull and every LP below: each is decided once per class and position
  // relative to the current cell (Safe) or to A·centre + B·u (met cells). The offsets are kept
  // exact in cell units over one denominator when that fits 64 bits, else as rationals.
  std::uint32_t StepId(std::span<const std::int64_t> from, std::int32_t input, std::span<const std::int64_t> to) {
    if (units_.exact) {
      std::vector<std::int64_t> d = ExactStep(from, input, to);
      return step_of_.try_emplace(std::move(d), static_cast<std::uint32_t>(step_of_.size())).first->second;
    }
    RationalVector d = RationalStep(from, input, to);
    return rational_step_of_.try_emplace(std::move(d), static_cast<std::uint32_t>(rational_step_of_.size())).first->second;
  }
  // StepId of a step no window of the table may have: nullopt then.
  std::optional<std::uint32_t> KnownStepId(std::span<const std::int64_t> from, std::int32_t input,
                                           std::span<const std::int64_t> to) const {
    if (units_.exact) {
      const auto it = step_of_.find(ExactStep(from, input, to));
      return it == step_of_.end() ? std::nullopt : std::optional(it->second);
    }
    const auto it = rational_step_of_.find(RationalStep(from, input, to));
    return it == rational_step_of_.end() ? std::nullopt : std::optional(it->second);
  }
  std::vector<std::int64_t> ExactStep(std::span<const std::int64_t> from, std::int32_t input,
                                      std::span<const std::int64_t> to) const {
    std::vector<std::int64_t> d = units_.Forced(from, static_cast<std::size_t>(input));
    for (std::size_t i = 0; i < n_; ++i) d[i] = units_.q * to[i] - d[i];
    return d;
  }
  RationalVector RationalStep(std::span<const std::int64_t> from, std::int32_t input, std::span<const std::int64_t> to) const {
    RationalVector d = meeting::ImageCentre(spec_, from, static_cast<std::size_t>(input));
    for (std::size_t i = 0; i < n_; ++i) d[i] = meeting::Centre(spec_, i, to[i]) - d[i];
    return d;
  }
  std::uint32_t ClassId(std::vector<std::uint32_t> steps) {
    const auto [it, fresh] = class_of_.try_emplace(steps, static_cast<std::uint32_t>(class_of_.size()));
    if (fresh) class_steps_.push_back(std::move(steps));
    return it->second;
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
  unsigned threads_;
  std::unordered_map<std::vector<std::int64_t>, std::uint32_t, KeyHash> step_of_;  // exact in 64 bits
  std::map<std::vector<Rational>, std::uint32_t> rational_step_of_;               // otherwise
  std::unordered_map<std::vector<std::uint32_t>, std::uint32_t, KeyHash> class_of_;  // the step ids of a class
  std::vector<std::vector<std::uint32_t>> class_steps_;           // by class id
  std::vector<std::uint32_t> class_id_;                           // per node
  std::vector<std::uint8_t> safe_;
  std::optional<std::vector<std::int64_t>> first_uncovered_;
};

// One thread's checks of nodes. Its caches (LP answers by class and position, candidate ranges,
// Safe sides) and counts are its own; the certifier's windows and classes it only reads.
class MemoryCertifier::NodeChecker {
 public:
  explicit NodeChecker(const MemoryCertifier& certifier) : c_(certifier) {}

  const NodeCounts& counts() const { return counts_; }

  // Node v's own checks: its image inside K, its next entries exactly the cells it meets, each at
  // the extended window's node, an input unless a Safe reach node; whether it is Safe into
  // safe[v], its closed-loop edges appended to `edges`.
  Check CheckNode(std::uint32_t v, std::vector<std::uint8_t>& safe, Edges& edges) {
    const MemoryNode& node = c_.table_.nodes[v];
    safe[v] = Safe(v);
    for (std::size_t k = 0; k < node.next.size(); ++k) {
      if (node.next[k].first.size() != c_.n_) return c_.NodeFailure(v, " has a next entry whose cell has the wrong dimension");
      if (k > 0 && !(node.next[k - 1].first < node.next[k].first))
        return c_.NodeFailure(v, " has next entries not sorted by cell, or a cell twice (" +
                                  CellText(node.next[k].first) + ")");
    }
    if (node.input < 0 || static_cast<std::size_t>(node.input) >= c_.spec_.inputs.size()) {
      if (node.input != -1) return c_.NodeFailure(v, " has an input outside the alphabet");
      if (!(c_.reach_ && safe[v])) return c_.NodeFailure(v, " has no input");
      if (!node.next.empty()) return c_.NodeFailure(v, " has no input but next entries");
      return std::nullopt;
    }
    const auto input = static_cast<std::size_t>(node.input);
    const std::string with = " with input " + std::to_string(node.input);
    if (Check failed = MetCells(v, input, met_)) return failed;
    counts_.transitions += met_.size();
    const bool in_graph = !(c_.reach_ && safe[v]);
    std::size_t k = 0;
    for (const auto& c : met_) {
      if (k < node.next.size() && node.next[k].first < c)
        return c_.NodeFailure(v, with + " has a next entry for cell " + CellText(node.next[k].first) +
                                  ", which it cannot reach");
      if (k == node.next.size() || node.next[k].first != c)
        return c_.NodeFailure(v, with + " reaches cell " + CellText(c) + ", which has no next entry");
      const std::uint32_t target = node.next[k++].second;
      if (target >= c_.table_.nodes.size() || c_.Current(target) != c || c_.class_id_[target] != ExtensionClass(v, c)) {
        const Extension e = Extend(node, node.input, c, c_.n_, c_.memory_);
        return c_.NodeFailure(v, with + ": the next entry for cell " + CellText(c) + " points at " + NodeRef(target) +
                                  ", which is neither node " + WindowText(e.cells, e.inputs, c_.n_) +
                                  " nor a translate of it");
      }
      if (in_graph) edges.emplace_back(v, target);
    }
    if (k < node.next.size())
      return c_.NodeFailure(v, with + " has a next entry for cell " + CellText(node.next[k].first) +
                                ", which it cannot reach");
    return std::nullopt;
  }

 private:
  // A·centre(current) + B·u in cell units: its floor (base) and an id of its fractional part.
  Check Phase(std::uint32_t v, std::size_t input, std::uint32_t& phase, std::vector<std::int64_t>& base) {
    base.resize(c_.n_);
    if (c_.units_.exact) {
      std::vector<std::int64_t> residue = c_.units_.Forced(c_.Current(v), input);
      for (std::size_t i = 0; i < c_.n_; ++i) {
        base[i] = residue[i] / c_.units_.q - (residue[i] % c_.units_.q < 0 ? 1 : 0);
        residue[i] -= base[i] * c_.units_.q;
      }
      phase = phase_of_.try_emplace(std::move(residue), static_cast<std::uint32_t>(phase_of_.size())).first->second;
      return std::nullopt;
    }
    const RationalVector forced = meeting::ImageCentre(c_.spec_, c_.Current(v), input);
    std::vector<Rational> fraction(c_.n_);
    for (std::size_t i = 0; i < c_.n_; ++i) {
      const Rational cells = (forced[i] - c_.spec_.offset[i]) / c_.spec_.step[i];
      const auto floor = ToIndex(Floor(cells));
      if (!floor) return Undecided("the image of node " + c_.Name(v) + " lies beyond 64-bit cell indices");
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
    key[0] = c_.class_id_[v], key[1] = phase;
    for (std::size_t i = 0; i < c_.n_; ++i) key[2 + i] = c[i] - base[i];
    const auto [it, fresh] = meets_.try_emplace(key, false);
    if (fresh) {
      ++counts_.linear_programs;
      const std::optional<bool> guided = Program(v).Meets(input, c, guided_lp_);
      if (guided) ++counts_.guided_programs;
      it->second = guided ? *guided : meeting::LpWindowMeets(c_.spec_, c_.Lp(c_.table_.nodes[v]), input, c, &counts_.guided_programs);
    }
    return it->second;
  }

  // Safe: the knowledge's closure in the closed H, per axis and side (decided once per class and
  // current index on that axis); an LP only where the interval hull does not decide it.
  bool Safe(std::uint32_t v) {
    const MemoryNode& node = c_.table_.nodes[v];
    const Hull* hull = nullptr;
    for (std::size_t i = 0; i < c_.n_; ++i)
      for (const bool above : {true, false}) {
        const std::int64_t index = node.cells[node.cells.size() - c_.n_ + i];
        const auto [it, fresh] =
            safe_side_.try_emplace(SafeSideKey{c_.class_id_[v], static_cast<std::int64_t>(i), above, index}, true);
        if (fresh) {
          if (!hull) hull = &HullOf(v);
          const Rational& bound = above ? c_.spec_.H.upper[i] : c_.spec_.H.lower[i];
          if (!hull->empty && (above ? hull->hi[i] > bound : hull->lo[i] < bound)) {
            ++counts_.linear_programs;
            std::optional<bool> beyond = Program(v).Beyond(i, bound, above, guided_lp_);
            if (beyond) ++counts_.guided_programs;
            else beyond = meeting::LpWindowBeyond(c_.spec_, c_.Lp(node), i, bound, above, &counts_.guided_programs);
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
    const auto [it, fresh] = candidates_.try_emplace(CandidatesKey{c_.class_id_[v], static_cast<std::int64_t>(input), phase});
    range = &it->second;
    if (!fresh) return std::nullopt;
    const Hull& hull = HullOf(v);
    if (hull.empty) return std::nullopt;
    const Hull image = Image(c_.spec_, hull, input);
    std::uint64_t candidates = 1;
    for (std::size_t i = 0; i < c_.n_; ++i) {
      // Half-open cells meeting the closed [lo, hi]: floor((lo − o)/Δ + 1/2) .. floor((hi − o)/Δ + 1/2).
      const auto low = ToIndex(Floor((image.lo[i] - c_.spec_.offset[i]) / c_.spec_.step[i] + Rational(1, 2)));
      const auto high = ToIndex(Floor((image.hi[i] - c_.spec_.offset[i]) / c_.spec_.step[i] + Rational(1, 2)));
      if (!low || !high) return Undecided("the image of node " + c_.Name(v) + " lies beyond 64-bit cell indices");
      const Integer width = Integer(static_cast<long>(*high)) - Integer(static_cast<long>(*low)) + 1;
      if (width > Integer(static_cast<unsigned long>(kMaxCandidates / candidates)))
        return Undecided("the image of node " + c_.Name(v) + " has more than " + std::to_string(kMaxCandidates) +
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
    std::vector<std::int64_t> lo(c_.n_), hi(c_.n_);
    for (std::size_t i = 0; i < c_.n_; ++i) lo[i] = base[i] + (*range)[2 * i], hi[i] = base[i] + (*range)[2 * i + 1];
    std::vector<std::vector<std::int64_t>> inside, outside;
    for (std::vector<std::int64_t> c = lo;;) {
      (InRange(c.data(), c_.ranges_.k_lo, c_.ranges_.k_hi) ? inside : outside).push_back(c);
      std::size_t i = c_.n_;
      while (i > 0 && c[i - 1] == hi[i - 1]) c[i - 1] = lo[i - 1], --i;
      if (i == 0) break;
      ++c[i - 1];
    }
    counts_.candidates += inside.size() + outside.size();
    for (const auto& c : outside)
      if (Meets(v, input, c, phase, base))
        return c_.NodeFailure(v, " with input " + std::to_string(input) + " can leave K (reaches cell " + CellText(c) + ")");
    for (auto& c : inside)
      if (Meets(v, input, c, phase, base)) met.push_back(std::move(c));
    return std::nullopt;
  }

  // The class of the node's window extended by (its input, c) and cut to the memory; an id no
  // node has when the table has no window of that class.
  std::uint32_t ExtensionClass(std::uint32_t v, const std::vector<std::int64_t>& c) {
    std::vector<std::uint32_t> steps = c_.class_steps_[c_.class_id_[v]];
    if (c_.memory_ > 1) {  // at memory 1 the new step is cut again at once
      const std::optional<std::uint32_t> step = c_.KnownStepId(c_.Current(v), c_.table_.nodes[v].input, c);
      if (!step) return MemoryTable::kNone;
      steps.push_back(*step);
      if (steps.size() + 1 > c_.memory_) steps.erase(steps.begin());
    }
    const auto it = c_.class_of_.find(steps);
    return it == c_.class_of_.end() ? MemoryTable::kNone : it->second;
  }

  std::string NodeRef(std::uint32_t t) const {
    return t < c_.table_.nodes.size() ? "node " + c_.Name(t) : "node #" + std::to_string(t) + ", which does not exist";
  }


  // Node v's knowledge hull, worked out once for Safe and Candidates (exact, so not cheap).
  const Hull& HullOf(std::uint32_t v) {
    if (!hull_ || hull_node_ != v) hull_ = KnowledgeHull(c_.spec_, c_.table_.nodes[v]), hull_node_ = v;
    return *hull_;
  }
  // Node v's LPs in interval arithmetic, set up once for the node.
  meeting::WindowProgram& Program(std::uint32_t v) {
    if (!program_ || program_node_ != v) program_.emplace(c_.interval_spec_, c_.Lp(c_.table_.nodes[v])), program_node_ = v;
    return *program_;
  }

  const MemoryCertifier& c_;
  NodeCounts counts_;
  std::optional<Hull> hull_;
  std::uint32_t hull_node_ = 0;
  std::optional<meeting::WindowProgram> program_;
  std::uint32_t program_node_ = 0;
  meeting::GuidedLp guided_lp_;
  std::unordered_map<std::vector<std::int64_t>, std::uint32_t, KeyHash> phase_of_;  // exact in 64 bits
  std::map<std::vector<Rational>, std::uint32_t> rational_phase_of_;              // otherwise
  using MeetsKey = std::array<std::int64_t, 2 + kMaxDimension>;
  std::unordered_map<MeetsKey, bool, KeyHash> meets_;  // class, phase, c − base
  using SafeSideKey = std::array<std::int64_t, 4>;  // class, axis, side, c_axis
  using CandidatesKey = std::array<std::int64_t, 3>;  // class, input, phase
  std::unordered_map<SafeSideKey, bool, KeyHash> safe_side_;
  std::unordered_map<CandidatesKey, std::vector<std::int64_t>, KeyHash> candidates_;
  std::vector<std::vector<std::int64_t>> met_;
};

Check MemoryCertifier::Nodes(std::uint32_t checked, Edges& edges) {
  safe_.assign(table_.nodes.size(), 0);
  const unsigned threads = std::max(1u, std::min(threads_, checked / kNodesPerThread));
  std::vector<NodeChecker> checkers;
  for (unsigned t = 0; t < threads; ++t) checkers.emplace_back(*this);
  std::vector<Edges> found(threads);
  std::vector<Check> failed(threads);
  std::vector<std::exception_ptr> thrown(threads);
  std::atomic<std::uint32_t> first_failed{std::numeric_limits<std::uint32_t>::max()};
  std::atomic<std::uint64_t> reported_nodes{0}, reported_lps{0};
  auto run = [&](unsigned t) {
    NodeChecker& checker = checkers[t];
    const auto begin = static_cast<std::uint32_t>(std::uint64_t{checked} * t / threads);
    const auto end = static_cast<std::uint32_t>(std::uint64_t{checked} * (t + 1) / threads);
    std::uint64_t lps_reported = 0;
    try {
      for (std::uint32_t v = begin; v < end; ++v) {
        if ((v - begin) % kNodesPerReport == 0) {
          if (v > first_failed.load()) return;
          if (progress_) {
            // Often: with generic data each node costs LPs.
            const std::uint64_t lps = reported_lps += checker.counts().linear_programs - lps_reported;
            lps_reported = checker.counts().linear_programs;
            progress_("nodes", "checked, " + std::to_string(lps) + " LPs",
                      v == begin ? reported_nodes.load() : reported_nodes += kNodesPerReport, checked);
          }
        }
        if (Check failure = checker.CheckNode(v, safe_, found[t])) {
          failed[t] = std::move(failure);
          for (std::uint32_t seen = first_failed.load(); v < seen && !first_failed.compare_exchange_weak(seen, v);) {
          }
          return;
        }
      }
    } catch (...) {  // a progress callback stopping the work
      thrown[t] = std::current_exception();
      first_failed = 0;
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(run, t);
  run(0);
  for (std::thread& thread : pool) thread.join();
  for (const std::exception_ptr& e : thrown)
    if (e) std::rethrow_exception(e);
  for (unsigned t = 0; t < threads; ++t) {
    const NodeCounts& counts = checkers[t].counts();
    result_.transitions += counts.transitions;
    result_.candidates += counts.candidates;
    result_.linear_programs += counts.linear_programs;
    result_.guided_programs += counts.guided_programs;
  }
  for (Check& failure : failed)
    if (failure) return failure;
  std::uint64_t total = edges.size();
  for (const Edges& part : found) total += part.size();
  if (total >= std::numeric_limits<std::uint32_t>::max()) return Undecided("the closed loop has more than 2^32 - 1 transitions");
  for (Edges& part : found) edges.insert(edges.end(), part.begin(), part.end());
  return std::nullopt;
}

}  // namespace certificate

using certificate::Check;

MemoryNodeChecks::MemoryNodeChecks(const Spec& spec, const runtime::MemoryTable& table, unsigned memory,
                                   const StepProgress& progress, Certificate& result)
    : certifier_(std::make_unique<certificate::MemoryCertifier>(spec, table, memory, progress, result, 1)) {}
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
                          const StepProgress& progress, unsigned threads) {
  const auto start = std::chrono::steady_clock::now();
  Certificate result;
  result.entries = table.nodes.size();
  result.arithmetic = "gmp";  // every decision is an exact LP over GMP integers
  certificate::MemoryCertifier certifier(spec, table, memory, progress, result, threads);
  const Check failed = certifier.Run();
  Conclude(result, failed, certifier.first_uncovered(), "start node");
  result.seconds = SecondsSince(start);
  return result;
}

}  // namespace qsc::synth
