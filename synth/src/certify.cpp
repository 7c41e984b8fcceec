#include "qsc/synth/certify.hpp"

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
#include "meeting_condition.hpp"
#include "table_checks.hpp"

namespace qsc::synth {
namespace {

using namespace certificate;

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

// Every cell inside K first: then the lookup's bounding box has at most K's cells.
Check CheckCellsInK(const runtime::ControllerTable& table, const CellRanges& ranges) {
  for (std::size_t e = 0; e < table.size(); ++e)
    if (!InRange(table.cell(e).data(), ranges.k_lo, ranges.k_hi))
      return Failure{"cell " + CellText(table.cell(e)) + " is not a cell of K", Copy(table.cell(e))};
  return std::nullopt;
}

// The entry of a cell: a dense slot per cell of the table's bounding box when that is affordable,
// else a binary search. Row-major strides let an offset δ move a slot by Σ δ_i·stride_i.
class EntryLookup {
 public:
  explicit EntryLookup(const runtime::ControllerTable& table) : table_(table), box_(table.Bounds()) {
    const std::size_t n = table.step.size(), count = table.size();
    if (box_.cells <= (std::uint64_t{1} << 28) && box_.cells <= 16 * std::uint64_t{count} + 1024) {
      slot_.assign(box_.cells, kNone);
      for (std::size_t e = 0; e < count; ++e) slot_[box_.Id(table.cell(e))] = static_cast<std::uint32_t>(e);
    }
    stride_.assign(n, 1);
    for (std::size_t i = n; i-- > 1;) stride_[i - 1] = stride_[i] * static_cast<std::int64_t>(box_.extent(i));
  }

  std::uint32_t Find(const std::int64_t* cell) const {
    const std::span<const std::int64_t> probe(cell, table_.step.size());
    if (!slot_.empty()) return box_.Contains(probe) ? slot_[box_.Id(probe)] : kNone;
    const std::size_t entry = table_.Find(probe);
    return entry == runtime::ControllerTable::kNotFound ? kNone : static_cast<std::uint32_t>(entry);
  }
  bool dense() const { return !slot_.empty(); }
  const runtime::CellBox& box() const { return box_; }
  std::int64_t stride(std::size_t axis) const { return stride_[axis]; }
  std::uint32_t Slot(std::uint64_t id) const { return slot_[id]; }
  void Release() { slot_ = {}; }

 private:
  const runtime::ControllerTable& table_;
  runtime::CellBox box_;
  std::vector<std::uint32_t> slot_;
  std::vector<std::int64_t> stride_;
};

template <class Int>
Int FloorDivide(Int a, Int b) {  // b > 0
  Int q = a / b;
  return q * b > a ? q - 1 : q;
}

// z = D(Ã·k + b_u) = D·q + ρ for an entry: in 64-bit integers when a bound over K allows it
// (every shipped problem), else in GMP integers (full-precision data: D reaches 10^18 and more).
class EntryTranslator {
 public:
  EntryTranslator(const meeting::Translation& translation, std::size_t inputs, const CellRanges& ranges)
      : translation_(translation), n_(translation.n()) {
    const Integer& d = translation.denominator();
    Integer largest_k = 0, bound = 0;
    for (std::size_t i = 0; i < n_; ++i)
      largest_k = std::max({largest_k, Integer(std::abs(ranges.k_lo[i])), Integer(std::abs(ranges.k_hi[i]))});
    for (std::size_t i = 0; i < n_; ++i) {
      Integer row = 0;
      for (std::size_t j = 0; j < n_; ++j) row += abs(translation.ScaledA(i, j)) * largest_k;
      for (std::size_t u = 0; u < inputs; ++u) bound = std::max(bound, Integer(row + abs(translation.ScaledB(u, i))));
    }
    narrow_ = bound < Integer(1) << 62 && d < Integer(1) << 62;
    if (!narrow_) return;
    d_ = d.get_si();
    for (std::size_t i = 0; i < n_; ++i)
      for (std::size_t j = 0; j < n_; ++j) scaled_a_.push_back(translation.ScaledA(i, j).get_si());
    for (std::size_t u = 0; u < inputs; ++u)
      for (std::size_t i = 0; i < n_; ++i) scaled_b_.push_back(translation.ScaledB(u, i).get_si());
  }

  bool narrow() const { return narrow_; }

  // q of the entry (false when q lies beyond 64-bit cell indices); its residue is kept for Intern.
  bool Translate(std::span<const std::int64_t> cell, std::size_t input, std::vector<std::int64_t>& q) {
    if (narrow_) {
      for (std::size_t i = 0; i < n_; ++i) {
        std::int64_t z = scaled_b_[input * n_ + i];
        for (std::size_t j = 0; j < n_; ++j) z += scaled_a_[i * n_ + j] * cell[j];
        q[i] = FloorDivide(z, d_);
        narrow_rho_[i] = z - q[i] * d_;
      }
      return true;
    }
    wide_rho_.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      z_ = translation_.ScaledB(input, i);
      for (std::size_t j = 0; j < n_; ++j) z_ += translation_.ScaledA(i, j) * Integer(static_cast<long>(cell[j]));
      mpz_fdiv_qr(quotient_.get_mpz_t(), wide_rho_[i].get_mpz_t(), z_.get_mpz_t(), translation_.denominator().get_mpz_t());
      if (abs(quotient_) >= Integer(1) << 62) return false;
      q[i] = quotient_.get_si();
    }
    return true;
  }

  // The number of the last translated residue; `fresh` when it had not been seen.
  std::uint32_t Intern(bool& fresh) {
    const std::uint32_t next = static_cast<std::uint32_t>(narrow_index_.size() + wide_index_.size());
    if (narrow_) {
      auto [it, inserted] = narrow_index_.try_emplace(narrow_rho_, next);
      fresh = inserted;
      return it->second;
    }
    auto [it, inserted] = wide_index_.try_emplace(wide_rho_, next);
    fresh = inserted;
    return it->second;
  }

  IntegerVector Residue() const {
    if (!narrow_) return wide_rho_;
    IntegerVector rho;
    for (std::size_t i = 0; i < n_; ++i) rho.emplace_back(static_cast<long>(narrow_rho_[i]));
    return rho;
  }

  void ReleaseIndex() {
    narrow_index_ = {};
    wide_index_ = {};
  }

 private:
  using NarrowResidue = std::array<std::int64_t, kMaxDimension>;
  struct NarrowHash {
    std::size_t operator()(const NarrowResidue& r) const {
      std::uint64_t h = 0x9E3779B97F4A7C15ull;
      for (std::int64_t x : r) h = (h ^ static_cast<std::uint64_t>(x)) * 0x100000001B3ull;
      return static_cast<std::size_t>(h ^ (h >> 29));
    }
  };

  const meeting::Translation& translation_;
  std::size_t n_;
  bool narrow_ = false;
  std::int64_t d_ = 1;
  std::vector<std::int64_t> scaled_a_, scaled_b_;
  NarrowResidue narrow_rho_{};
  IntegerVector wide_rho_;
  Integer z_, quotient_;
  std::unordered_map<NarrowResidue, std::uint32_t, NarrowHash> narrow_index_;
  std::map<IntegerVector, std::uint32_t> wide_index_;
};

// The successor offsets of every entry: per distinct residue, the met δ's (n per cell) with
// their slot shifts and bounds; per entry, its residue's number.
struct SuccessorDecisions {
  struct Decided {
    std::uint64_t begin = 0, end = 0;  // into `met` (n per cell) and `met_shift`
    std::size_t candidates = 0;
    std::vector<std::int64_t> low, high;  // bounds of the δ's per axis
  };
  std::vector<Decided> decided;
  std::vector<std::int64_t> met, met_shift;
  std::vector<std::uint32_t> decision;  // per entry; kNone: no input (reach, in H)
  std::vector<std::uint8_t> in_h;
  std::uint64_t graph_edges = 0;
};

// Pass 1: validates the entries' inputs and decides each residue once. For reach, the run is
// over once in H: edges out of H cells are checked but not part of the closed loop.
Check DecideSuccessors(const Spec& spec, const runtime::ControllerTable& table, const CellRanges& ranges,
                       const meeting::Translation& translation, const EntryLookup& lookup,
                       EntryTranslator& translator, SuccessorDecisions& out, Certificate& result,
                       const StepProgress& progress) {
  const std::size_t n = spec.n(), count = table.size();
  const bool reach = spec.objective == Objective::kReach;
  out.in_h.assign(count, 0);
  out.decision.assign(count, kNone);
  std::vector<std::int64_t> q(n);
  for (std::size_t e = 0; e < count; ++e) {
    if (progress && e % 4096 == 0) progress("successors", "entries", e, count);
    const auto cell = table.cell(e);
    const std::int32_t input = table.input(e);
    out.in_h[e] = InRange(cell.data(), ranges.h_lo, ranges.h_hi);
    if (input < 0 || static_cast<std::size_t>(input) >= spec.inputs.size()) {
      if (input < 0 && reach && out.in_h[e]) continue;
      return Failure{"cell " + CellText(cell) + (input < 0 ? " has no input" : " has an input outside the alphabet"),
                     Copy(cell)};
    }
    if (!translator.Translate(cell, static_cast<std::size_t>(input), q))
      return Undecided("the image of cell " + CellText(cell) + " lies beyond 64-bit cell indices");
    bool fresh = false;
    const std::uint32_t id = translator.Intern(fresh);
    if (fresh) {
      SuccessorDecisions::Decided answer;
      answer.begin = out.met.size() / n;
      meeting::DecisionCounts counts;
      translation.Decide(translator.Residue(), out.met, counts);
      answer.end = out.met.size() / n;
      answer.candidates = counts.projected + counts.programs;
      answer.low.assign(n, std::numeric_limits<std::int64_t>::max());
      answer.high.assign(n, std::numeric_limits<std::int64_t>::min());
      for (std::uint64_t m = answer.begin; m < answer.end; ++m) {
        std::int64_t shift = 0;
        for (std::size_t i = 0; i < n; ++i) {
          answer.low[i] = std::min(answer.low[i], out.met[m * n + i]);
          answer.high[i] = std::max(answer.high[i], out.met[m * n + i]);
          shift += out.met[m * n + i] * lookup.stride(i);
        }
        out.met_shift.push_back(shift);
      }
      result.projected_decisions += counts.projected;
      result.linear_programs += counts.programs;
      out.decided.push_back(std::move(answer));
    }
    out.decision[e] = id;
    const SuccessorDecisions::Decided& answer = out.decided[id];
    result.candidates += answer.candidates;
    result.transitions += answer.end - answer.begin;
    if (!(reach && out.in_h[e])) out.graph_edges += answer.end - answer.begin;
  }
  translator.ReleaseIndex();
  if (out.graph_edges >= std::numeric_limits<std::uint32_t>::max())
    return Undecided("the closed loop has more than 2^32 - 1 transitions");
  return std::nullopt;
}

// Coverage of J (outer cells: every initial state in J), counted while the lookup exists.
void CountJCoverage(const CellRanges& ranges, const EntryLookup& lookup, Certificate& result,
                    std::optional<std::vector<std::int64_t>>& first_uncovered) {
  const std::size_t n = ranges.j_lo.size();
  for (std::vector<std::int64_t> j = ranges.j_lo;;) {
    ++result.j_cells;
    if (lookup.Find(j.data()) == kNone) {
      ++result.j_cells_uncovered;
      if (!first_uncovered) first_uncovered = j;
    }
    std::size_t i = n;
    while (i > 0 && j[i - 1] == ranges.j_hi[i - 1]) j[i - 1] = ranges.j_lo[i - 1], --i;
    if (i == 0) break;
    ++j[i - 1];
  }
}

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
    result.ok = false;
    result.undecided = failure.undecided;
    result.failure = failure.what;
    result.failing_cell = failure.cell;
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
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
  CountJCoverage(ranges, lookup, result, first_uncovered);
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

  result.ok = true;
  result.j_covered = !first_uncovered;
  if (first_uncovered) {
    result.failure = "J cell " + CellText(*first_uncovered) + " has no entry";
    result.failing_cell = *first_uncovered;
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace qsc::synth
