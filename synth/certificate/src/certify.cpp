#include "qsc/synth/certificate/certify.hpp"

#include <array>
#include <chrono>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <sstream>
#include <unordered_map>

#include "closed_loop_checks.hpp"
#include "entry_successors.hpp"
#include "qsc/synth/model/seconds_since.hpp"

namespace qsc::synth {
namespace {

using namespace certificate;

// An input iterator over generated (source, target) pairs: next(edge) produces the following one
// or returns false. Lets Boost.Graph build its CSR without an edge list stored beside it.
template <class Next>
class GeneratedEdges {
 public:
  using iterator_category = std::input_iterator_tag;
  using value_type = std::pair<std::uint32_t, std::uint32_t>;
  using difference_type = std::ptrdiff_t;
  using pointer = const value_type*;
  using reference = const value_type&;

  GeneratedEdges() = default;  // the end
  explicit GeneratedEdges(Next& next) : next_(&next) { ++*this; }
  reference operator*() const { return edge_; }
  pointer operator->() const { return &edge_; }
  GeneratedEdges& operator++() {
    if (next_ != nullptr && !(*next_)(edge_)) next_ = nullptr;
    return *this;
  }
  bool operator==(const GeneratedEdges& other) const { return next_ == other.next_; }
  bool operator!=(const GeneratedEdges& other) const { return next_ != other.next_; }

 private:
  Next* next_ = nullptr;
  value_type edge_{};
};

// Pass 2, inside the graph's construction: every successor of every entry, in entry order, is
// checked to be a table entry inside K; the first that is not stops the construction.
// When all of an entry's successors q + δ lie in the box (so in K), each one's slot is the
// slot of q moved by the δ's shift: no per-successor range test or id computation.
Check BuildClosedLoop(const Spec& spec, const runtime::ControllerTable& table, const CellRanges& ranges,
                      const EntryLookup& lookup, EntryTranslator& translator, const SuccessorDecisions& decisions,
                      Graph& graph) {
  const std::size_t n = spec.n(), count = table.size();
  const bool reach = spec.objective == Objective::kReach;
  const runtime::CellBox& box = lookup.box();
  std::vector<std::int64_t> q(n), target(n);
  std::size_t next_entry = 0;
  std::uint32_t source = 0;
  bool in_graph = false, inside_box = false;
  std::int64_t q_id = 0;
  std::uint64_t next_met = 0, end_met = 0;
  Check failed;
  auto next_edge = [&](std::pair<std::uint32_t, std::uint32_t>& edge) {
    for (;;) {
      while (next_met == end_met) {
        if (next_entry == count) return false;
        const std::size_t e = next_entry++;
        if (decisions.decision[e] == kNone) continue;
        translator.Translate(table.cell(e), static_cast<std::size_t>(table.input(e)), q);
        source = static_cast<std::uint32_t>(e);
        in_graph = !(reach && decisions.in_h[e]);
        const SuccessorDecisions::Decided& answer = decisions.decided[decisions.decision[e]];
        next_met = answer.begin;
        end_met = answer.end;
        inside_box = lookup.dense() && answer.end > answer.begin;
        q_id = 0;
        for (std::size_t i = 0; i < n && inside_box; ++i) {
          inside_box = q[i] + answer.low[i] >= box.lower[i] && q[i] + answer.high[i] <= box.upper[i];
          if (inside_box) q_id += (q[i] - box.lower[i]) * lookup.stride(i);
        }
      }
      const std::uint64_t m = next_met++;
      if (inside_box) {
        const std::uint32_t reached = lookup.Slot(static_cast<std::uint64_t>(q_id + decisions.met_shift[m]));
        if (reached != kNone) {
          if (!in_graph) continue;
          edge = {source, reached};
          return true;
        }
      }
      for (std::size_t i = 0; i < n; ++i) target[i] = q[i] + decisions.met[m * n + i];
      auto fail = [&](const std::string& what) {
        const auto cell = table.cell(source);
        failed = Failure{"cell " + CellText(cell) + " with input " + std::to_string(table.input(source)) + what,
                         Copy(cell)};
        return false;
      };
      if (!InRange(target.data(), ranges.k_lo, ranges.k_hi))
        return fail(" can leave K (reaches cell " + CellText(target) + ")");
      const std::uint32_t reached = lookup.Find(target.data());
      if (reached == kNone) return fail(" reaches cell " + CellText(target) + ", which has no entry");
      if (!in_graph) continue;
      edge = {source, reached};
      return true;
    }
  };
  graph = Graph(boost::edges_are_sorted, GeneratedEdges<decltype(next_edge)>(next_edge),
                GeneratedEdges<decltype(next_edge)>(), static_cast<std::uint32_t>(count),
                static_cast<std::uint32_t>(decisions.graph_edges));
  return failed;
}

}  // namespace

bool LpMeets(const Spec& spec, const std::vector<std::int64_t>& cell, std::size_t input,
             const std::vector<std::int64_t>& target) {
  const std::size_t n = spec.n();
  RationalVector d(n, Rational(0));
  for (std::size_t i = 0; i < n; ++i) {
    auto centre = [&](std::size_t axis, std::int64_t k) -> Rational {
      return spec.offset[axis] + Rational(Integer(static_cast<long>(k))) * spec.step[axis];
    };
    for (std::size_t j = 0; j < n; ++j) d[i] += spec.A[i][j] * centre(j, cell[j]);
    for (std::size_t j = 0; j < spec.m(); ++j) d[i] += spec.B[i][j] * spec.inputs[input][j];
    d[i] -= centre(i, target[i]);
  }
  return meeting::LpMeetsAtOffset(spec, d);
}

std::optional<bool> ProjectedMeets(const Spec& spec, const std::vector<std::int64_t>& cell, std::size_t input,
                                   const std::vector<std::int64_t>& target) {
  const meeting::Translation translation(spec);
  if (!translation.projection_available()) return std::nullopt;
  // z = D(Ã·k + b_u) = D·q + ρ; the target j = q + δ is met when δ is among ρ's met offsets.
  const Integer& d = translation.denominator();
  IntegerVector rho(spec.n());
  std::vector<std::int64_t> delta(spec.n());
  for (std::size_t i = 0; i < spec.n(); ++i) {
    Integer z = translation.ScaledB(input, i), q;
    for (std::size_t j = 0; j < spec.n(); ++j) z += translation.ScaledA(i, j) * Integer(static_cast<long>(cell[j]));
    mpz_fdiv_qr(q.get_mpz_t(), rho[i].get_mpz_t(), z.get_mpz_t(), d.get_mpz_t());
    delta[i] = target[i] - q.get_si();
  }
  std::vector<std::int64_t> met;
  meeting::DecisionCounts counts;
  translation.Decide(rho, met, counts);
  for (std::size_t m = 0; m < met.size(); m += spec.n())
    if (std::equal(delta.begin(), delta.end(), met.begin() + static_cast<std::ptrdiff_t>(m))) return true;
  return false;
}

Certificate Certify(const Spec& spec, const runtime::ControllerTable& table, const StepProgress& progress) {
  const auto start = std::chrono::steady_clock::now();
  Certificate result;
  result.entries = table.size();
  auto finish = [&](const Failure& failure) {
    Conclude(result, failure, std::nullopt);
    result.seconds = SecondsSince(start);
    return result;
  };
  if (Check failed = CheckTableMatchesSpec(spec, table)) return finish(*failed);
  const CellRanges ranges(spec);
  if (Check failed = CheckCellsInK(table, ranges)) return finish(*failed);

  const meeting::Translation translation(spec);
  result.projection_rows = translation.projection_rows();
  EntryTranslator translator(translation, spec.inputs.size(), ranges);
  result.arithmetic = translator.narrow() ? "int64" : "gmp";
  EntryLookup lookup(table);
  SuccessorDecisions decisions;
  if (Check failed = DecideSuccessors(spec, table, ranges, translation, lookup, translator, decisions, result, progress))
    return finish(*failed);
  auto checks_done = [&](std::uint64_t done) {
    if (progress) progress("closed loop", "checks", done, 4);
  };
  checks_done(0);
  std::optional<std::vector<std::int64_t>> first_uncovered;
  CountJCoverage(ranges.j_lo, ranges.j_hi, lookup, result, first_uncovered);
  checks_done(1);
  Graph graph;
  if (Check failed = BuildClosedLoop(spec, table, ranges, lookup, translator, decisions, graph)) return finish(*failed);
  checks_done(2);
  const std::vector<std::uint8_t> in_h = std::move(decisions.in_h);
  decisions = {};
  lookup.Release();

  const bool reach = spec.objective == Objective::kReach;
  Condensation loop;
  if (Check failed = Condense(graph, static_cast<std::uint32_t>(table.size()), loop)) return finish(*failed);
  checks_done(3);
  const LoopSubject subject{
      [&](std::uint32_t e) { return "cell " + CellText(table.cell(e)); },
      [&](std::uint32_t e) { return Copy(table.cell(e)); },
      [&](std::uint32_t e) { return table.steps(e); },
      "H"};
  const auto count = static_cast<std::uint32_t>(table.size());
  if (Check failed = CheckCycles(count, loop, in_h, reach, subject)) return finish(*failed);
  if (Check failed = CheckSteps(count, graph, loop, in_h, reach, subject, result)) return finish(*failed);
  checks_done(4);

  Conclude(result, std::nullopt, first_uncovered);
  result.seconds = SecondsSince(start);
  return result;
}

}  // namespace qsc::synth
