#include "entry_successors.hpp"

#include <algorithm>

namespace qsc::synth::certificate {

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
      result.guided_programs += counts.guided;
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

void CountJCoverage(const std::vector<std::int64_t>& lo, const std::vector<std::int64_t>& hi,
                    const EntryLookup& lookup, Certificate& result,
                    std::optional<std::vector<std::int64_t>>& first_uncovered) {
  const std::size_t n = lo.size();
  for (std::size_t i = 0; i < n; ++i)
    if (lo[i] > hi[i]) return;
  for (std::vector<std::int64_t> j = lo;;) {
    ++result.j_cells;
    if (lookup.Find(j.data()) == kNone) {
      ++result.j_cells_uncovered;
      if (!first_uncovered) first_uncovered = j;
    }
    std::size_t i = n;
    while (i > 0 && j[i - 1] == hi[i - 1]) j[i - 1] = lo[i - 1], --i;
    if (i == 0) break;
    ++j[i - 1];
  }
}

}  // namespace qsc::synth::certificate
