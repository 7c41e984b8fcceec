#include "qsc/synth/certificate/distributed_certify.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <string>
#include <vector>

#include "closed_loop_checks.hpp"
#include "entry_successors.hpp"
#include "qsc/synth/model/seconds_since.hpp"
#include "qsc/synth/model/table_header.hpp"
#include "qsc/synth/ranks/slab_partition.hpp"
#include "qsc/synth/ranks/table_words.hpp"
#include "rank_checks.hpp"

// Why claims checked entry by entry certify the closed loop. Let Z be the entries claiming 0,
// and B those claiming a bound. Every rank checks, for its own entries: a claim of 0 lies in H
// with every successor claiming 0 (for reach: exactly the H entries claim 0); a claim k > 0 has
// successors, all bounded, the largest k - 1, and is not an H entry whose successors all claim 0
// (that one never leaves H: it needs 0); a claim of null has a successor claiming null (for
// reach, none is allowed). Then Z is successor-closed inside H, so it lies in the region F the
// loop never leaves (F: the largest successor-closed part of H), bounded claims strictly fall
// outside Z, so no cycle passes through B outside Z, and an entry of F outside Z would claim
// null. Rank 0 then takes the entries claiming null with their null successors: no cycle there
// may leave H, and no successor-closed part of them inside H may have every bounded successor
// in Z (that part would belong to F). With these, Z = F, every bounded claim is the worst case
// into F, and every null-claiming entry reaches a cycle outside F: Certify's verdict.

namespace qsc::synth {
namespace {

using namespace certificate;

constexpr std::uint64_t kNoEntry = ~std::uint64_t{0};  // an owner's answer for a cell without entry
std::uint32_t RawSteps(const runtime::ControllerTable& table, std::size_t e) {
  return table.steps(e).value_or(kNoBound);
}

// Rank 0's table dealt out: every rank's own entries, in cell order.
runtime::ControllerTable DealEntries(const Spec& spec, const runtime::ControllerTable* table, const Ownership& owners,
                                     RankExchange& exchange) {
  runtime::ControllerTable mine;
  static_cast<runtime::TableHeader&>(mine) = table ? static_cast<const runtime::TableHeader&>(*table) : TableHeaderOf(spec);
  std::vector<std::vector<std::uint64_t>> dealt(exchange.ranks());
  if (table) {
    for (std::size_t e = 0; e < table->size(); ++e) {
      const auto cell = table->cell(e);
      if (const unsigned owner = owners.Owner(cell.data()); owner != exchange.rank())
        dealt[owner].insert(dealt[owner].end(),
                            {GlobalIdOf(owners.k(), cell.data()), PackedChoice(table->input(e), RawSteps(*table, e))});
      else
        mine.Add(cell, table->input(e), table->steps(e));
    }
  }
  const std::vector<std::uint64_t> received = exchange.Exchange(dealt);
  mine.Reserve(mine.size() + received.size() / 2);
  CellIndex cell(spec.n());
  for (std::size_t i = 0; i + 1 < received.size(); i += 2) {
    CellOfGlobalId(owners.k(), received[i], cell);
    const std::uint32_t steps = PackedSteps(received[i + 1]);
    mine.Add(cell, PackedInput(received[i + 1]), steps != kNoBound ? std::optional<std::uint32_t>(steps) : std::nullopt);
  }
  return mine;
}

// An entry's image as the cells it meets, offsets from its translation q. When they all lie in
// the box of this rank's entries (so in its slab, and in K), each one's slot in a dense lookup
// is the slot of q moved by the offset's shift.
class EntryImages {
 public:
  EntryImages(const runtime::ControllerTable& table, const SuccessorDecisions& decisions, EntryTranslator& translator,
              const EntryLookup& lookup)
      : table_(table), decisions_(decisions), translator_(translator), lookup_(lookup), q_(table.step.size()),
        cell_(q_.size()) {}

  // Entry e's image; false for an entry without input.
  bool Translate(std::size_t e) {
    if (decisions_.decision[e] == kNone) return false;
    translator_.Translate(table_.cell(e), static_cast<std::size_t>(table_.input(e)), q_);
    answer_ = &decisions_.decided[decisions_.decision[e]];
    const runtime::CellBox& box = lookup_.box();
    in_box_ = answer_->end > answer_->begin;
    q_slot_ = 0;
    for (std::size_t i = 0; i < q_.size() && in_box_; ++i) {
      in_box_ = q_[i] + answer_->low[i] >= box.lower[i] && q_[i] + answer_->high[i] <= box.upper[i];
      q_slot_ += (q_[i] - box.lower[i]) * lookup_.stride(i);
    }
    return true;
  }
  std::uint64_t cells() const { return answer_->end - answer_->begin; }
  bool in_box() const { return in_box_; }
  // The m-th cell met (valid until the next call).
  const std::int64_t* Cell(std::uint64_t m) {
    const std::size_t n = q_.size();
    for (std::size_t i = 0; i < n; ++i) cell_[i] = q_[i] + decisions_.met[(answer_->begin + m) * n + i];
    return cell_.data();
  }
  // The entry of the m-th cell met, when in_box().
  std::uint32_t EntryInBox(std::uint64_t m) {
    if (!lookup_.dense()) return lookup_.Find(Cell(m));
    return lookup_.Slot(static_cast<std::uint64_t>(q_slot_ + decisions_.met_shift[answer_->begin + m]));
  }

 private:
  const runtime::ControllerTable& table_;
  const SuccessorDecisions& decisions_;
  EntryTranslator& translator_;
  const EntryLookup& lookup_;
  std::vector<std::int64_t> q_, cell_;
  const SuccessorDecisions::Decided* answer_ = nullptr;
  bool in_box_ = false;
  std::int64_t q_slot_ = 0;
};

// The raw steps (or kNoEntry) of the cells in asked[o], sorted global ids of rank o's slab, as
// their owners answer; this rank answers the others' questions about its own entries.
std::vector<std::vector<std::uint64_t>> AskOwners(const std::vector<std::vector<std::uint64_t>>& asked,
                                                  const runtime::ControllerTable& mine, const EntryLookup& lookup,
                                                  const CellRange& k, RankExchange& exchange) {
  const unsigned ranks = exchange.ranks(), me = exchange.rank();
  std::vector<std::vector<std::uint64_t>> counts(ranks);
  for (unsigned o = 0; o < ranks; ++o) counts[o] = {asked[o].size()};
  const std::vector<std::uint64_t> incoming = exchange.Exchange(counts);  // one per other rank
  const std::vector<std::uint64_t> ids = exchange.Exchange(asked);
  std::vector<std::vector<std::uint64_t>> replies(ranks);
  CellIndex cell(k.lower.size());
  std::size_t at = 0, sender = 0;
  for (unsigned s = 0; s < ranks; ++s) {
    if (s == me) continue;
    for (std::uint64_t i = 0; i < incoming[sender]; ++i) {
      CellOfGlobalId(k, ids[at++], cell);
      const std::uint32_t e = lookup.Find(cell.data());
      replies[s].push_back(e == kNone ? kNoEntry : RawSteps(mine, e));
    }
    ++sender;
  }
  const std::vector<std::uint64_t> answers = exchange.Exchange(replies);
  std::vector<std::vector<std::uint64_t>> by_owner(ranks);
  at = 0;
  for (unsigned o = 0; o < ranks; ++o) {
    if (o == me) continue;
    by_owner[o].assign(answers.begin() + static_cast<std::ptrdiff_t>(at),
                       answers.begin() + static_cast<std::ptrdiff_t>(at + asked[o].size()));
    at += asked[o].size();
  }
  return by_owner;
}

}  // namespace

Certificate DistributedCertify(const Spec& spec, const runtime::ControllerTable* table, RankExchange& exchange,
                               const StepProgress& progress) {
  const auto start = std::chrono::steady_clock::now();
  const bool root = exchange.rank() == 0;
  const unsigned me = exchange.rank();
  Certificate result;
  auto finish = [&](const Failure& failure) {
    if (!root) return Certificate{};
    Conclude(result, failure, std::nullopt);
    result.seconds = SecondsSince(start);
    return result;
  };
  auto checks_done = [&](std::uint64_t done) {
    if (root && progress) progress("closed loop", "checks", done, 4);
  };
  const CellRanges ranges(spec);
  Check header;
  if (root) {
    result.entries = table->size();
    header = CheckTableMatchesSpec(spec, *table);
    if (!header) header = CheckCellsInK(*table, ranges);
  }
  if (Check failed = Agree(header, exchange)) return finish(*failed);

  const Ownership owners(ranges, exchange.ranks());
  const runtime::ControllerTable mine = DealEntries(spec, table, owners, exchange);
  const meeting::Translation translation(spec);
  result.projection_rows = translation.projection_rows();
  EntryTranslator translator(translation, spec.inputs.size(), ranges);
  result.arithmetic = translator.narrow() ? "int64" : "gmp";
  const EntryLookup lookup(mine);
  SuccessorDecisions decisions;
  if (Check failed = Agree(DecideSuccessors(spec, mine, ranges, translation, lookup, translator, decisions, result,
                                            root ? progress : StepProgress{}),
                           exchange))
    return finish(*failed);
  checks_done(0);

  // Every successor inside K; those of other slabs are asked of their owners (the others' entries
  // are looked up with the claims below).
  const std::size_t n = spec.n();
  EntryImages images(mine, decisions, translator, lookup);
  auto refute = [&](std::size_t e, const std::string& what) {
    const auto cell = mine.cell(e);
    return Failure{"cell " + CellText(cell) + " with input " + std::to_string(mine.input(e)) + what, Copy(cell)};
  };
  std::vector<std::vector<std::uint64_t>> asked(exchange.ranks());
  Check reaches;
  for (std::size_t e = 0; e < mine.size() && !reaches; ++e) {
    if (!images.Translate(e) || images.in_box()) continue;
    for (std::uint64_t m = 0; m < images.cells() && !reaches; ++m) {
      const std::int64_t* t = images.Cell(m);
      if (!InRange(t, ranges.k_lo, ranges.k_hi))
        reaches = refute(e, " can leave K (reaches cell " + CellText({t, n}) + ")");
      else if (const unsigned owner = owners.Owner(t); owner != me)
        asked[owner].push_back(GlobalIdOf(owners.k(), t));
    }
  }
  if (Check failed = Agree(reaches, exchange)) return finish(*failed);
  for (std::vector<std::uint64_t>& ids : asked) {
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  }
  const std::vector<std::vector<std::uint64_t>> answers = AskOwners(asked, mine, lookup, owners.k(), exchange);
  auto claim_of = [&](const std::int64_t* t) -> std::uint64_t {
    if (const unsigned owner = owners.Owner(t); owner != me) {
      const std::vector<std::uint64_t>& ids = asked[owner];
      return answers[owner][static_cast<std::size_t>(
          std::lower_bound(ids.begin(), ids.end(), GlobalIdOf(owners.k(), t)) - ids.begin())];
    }
    const std::uint32_t e = lookup.Find(t);
    return e == kNone ? kNoEntry : RawSteps(mine, e);
  };

  // Each entry's claim against its successors' (see the top of this file).
  const bool reach = spec.objective == Objective::kReach;
  std::vector<std::uint64_t> unbounded_part;  // CheckUnboundedPart's records of this rank's entries
  std::optional<std::uint32_t> most;
  Check contradicted;
  const ClaimSubject subject{"cell", "H"};
  for (std::size_t e = 0; e < mine.size() && !contradicted; ++e) {
    const std::uint32_t claim = RawSteps(mine, e);
    if (claim != kNoBound) most = std::max(most.value_or(0), claim);
    const std::uint64_t met = images.Translate(e) ? images.cells() : 0;
    SuccessorClaims successors;
    for (std::uint64_t m = 0; m < met && !contradicted; ++m) {
      std::uint64_t successor;
      if (images.in_box()) {
        const std::uint32_t entry = images.EntryInBox(m);
        successor = entry == kNone ? kNoEntry : RawSteps(mine, entry);
      } else {
        successor = claim_of(images.Cell(m));
      }
      const std::int64_t* t = images.Cell(m);
      if (successor == kNoEntry)
        contradicted = refute(e, " reaches cell " + CellText({t, n}) + ", which has no entry");
      else
        successors.Add(static_cast<std::uint32_t>(successor), GlobalIdOf(owners.k(), t), [&] { return "cell " + CellText({t, n}); });
    }
    if (contradicted) break;
    const bool in_h = decisions.in_h[e] != 0;
    if (const auto why = ClaimContradiction(claim, in_h, reach, successors, subject)) {
      contradicted = Failure{"cell " + CellText(mine.cell(e)) + " claims steps " + ClaimText(claim) + *why, Copy(mine.cell(e))};
    } else if (claim == kNoBound) {
      ++result.unbounded_entries;
      unbounded_part.insert(unbounded_part.end(), {GlobalIdOf(owners.k(), mine.cell(e).data()), in_h,
                                                   successors.largest == 0, successors.null_ids.size()});
      unbounded_part.insert(unbounded_part.end(), successors.null_ids.begin(), successors.null_ids.end());
    }
  }
  if (Check failed = Agree(contradicted, exchange)) return finish(*failed);
  checks_done(1);

  std::vector<std::int64_t> j_lo, j_hi;
  owners.JCells(me, ranges, j_lo, j_hi);
  std::optional<std::vector<std::int64_t>> first_uncovered;
  CountJCoverage(j_lo, j_hi, lookup, result, first_uncovered);
  checks_done(2);

  result.transitions = exchange.Sum(result.transitions);
  result.candidates = exchange.Sum(result.candidates);
  result.linear_programs = exchange.Sum(result.linear_programs);
  result.guided_programs = exchange.Sum(result.guided_programs);
  result.projected_decisions = exchange.Sum(result.projected_decisions);
  result.j_cells = exchange.Sum(result.j_cells);
  result.j_cells_uncovered = exchange.Sum(result.j_cells_uncovered);
  result.unbounded_entries = exchange.Sum(result.unbounded_entries);
  std::vector<std::uint64_t> figures{most.has_value(), most.value_or(0), first_uncovered.has_value()};
  if (first_uncovered)
    for (std::int64_t x : *first_uncovered) figures.push_back(static_cast<std::uint64_t>(x));
  figures = GatherOnRankZero(std::move(figures), exchange);
  unbounded_part = GatherOnRankZero(std::move(unbounded_part), exchange);
  if (!root) return Certificate{};

  for (std::size_t at = 0; at < figures.size(); at += 3 + (figures[at + 2] ? n : 0)) {
    if (figures[at]) result.max_steps = std::max(result.max_steps.value_or(0), static_cast<std::uint32_t>(figures[at + 1]));
    if (!figures[at + 2]) continue;
    std::vector<std::int64_t> cell(n);
    for (std::size_t i = 0; i < n; ++i) cell[i] = static_cast<std::int64_t>(figures[at + 3 + i]);
    if (!first_uncovered || cell < *first_uncovered) first_uncovered = std::move(cell);
  }
  checks_done(3);
  CellIndex cell(n);
  auto cell_of = [&](std::uint64_t id) {
    CellOfGlobalId(owners.k(), id, cell);
    return cell;
  };
  if (Check failed = CheckUnboundedPart(
          unbounded_part, [&](std::uint64_t id) { return "cell " + CellText(cell_of(id)); }, cell_of, "H"))
    return finish(*failed);
  checks_done(4);

  Conclude(result, std::nullopt, first_uncovered);
  result.seconds = SecondsSince(start);
  return result;
}

}  // namespace qsc::synth
