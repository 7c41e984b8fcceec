#include "qsc/synth/distributed_certify.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <string>
#include <vector>

#include "closed_loop_checks.hpp"
#include "entry_successors.hpp"
#include "qsc/synth/controller.hpp"
#include "qsc/synth/slab_partition.hpp"
#include "table_words.hpp"
#include "seconds_since.hpp"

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
constexpr std::uint32_t kNoBound = std::numeric_limits<std::uint32_t>::max();  // a claim of null

std::uint32_t RawSteps(const runtime::ControllerTable& table, std::size_t e) {
  return table.steps(e).value_or(kNoBound);
}

std::string ClaimText(std::uint32_t claim) { return claim == kNoBound ? "null" : std::to_string(claim); }

// A failure as words, its length first, to travel to rank 0.
void AppendFailure(const Failure& failure, std::vector<std::uint64_t>& words) {
  const std::size_t at = words.size();
  words.push_back(0);
  words.push_back(failure.undecided);
  words.push_back(failure.cell ? failure.cell->size() + 1 : 0);
  if (failure.cell)
    for (std::int64_t x : *failure.cell) words.push_back(static_cast<std::uint64_t>(x));
  for (char c : failure.what) words.push_back(static_cast<unsigned char>(c));
  words[at] = words.size() - at;
}

Failure FailureAt(const std::vector<std::uint64_t>& words, std::size_t begin) {
  Failure failure;
  failure.undecided = words[begin + 1] != 0;
  std::size_t at = begin + 3;
  if (words[begin + 2] != 0) {
    failure.cell.emplace();
    for (; at < begin + 2 + words[begin + 2]; ++at) failure.cell->push_back(static_cast<std::int64_t>(words[at]));
  }
  for (; at < begin + words[begin]; ++at) failure.what.push_back(static_cast<char>(words[at]));
  return failure;
}

// The lowest rank's refutation, else the lowest rank's failure to decide: a fault found anywhere
// settles the verdict.
Failure FirstFailure(const std::vector<std::uint64_t>& words) {
  for (std::size_t at = 0; at < words.size(); at += words[at])
    if (words[at + 1] == 0) return FailureAt(words, at);
  return FailureAt(words, 0);
}

// Every rank calls it with its own outcome: on rank 0 the failure FirstFailure picks (a
// placeholder on the others), or nothing when every rank passed.
Check Agree(const Check& mine, RankExchange& exchange) {
  if (exchange.Sum(mine.has_value()) == 0) return std::nullopt;
  std::vector<std::uint64_t> words;
  if (mine) AppendFailure(*mine, words);
  words = GatherOnRankZero(std::move(words), exchange);
  if (exchange.rank() != 0) return Failure{"another rank's check failed", std::nullopt};
  return FirstFailure(words);
}

// K's cells in slabs along its longest axis, one per rank; a J cell beyond K's inner cells goes
// to the nearest slab.
class Ownership {
 public:
  Ownership(const CellRanges& ranges, unsigned ranks) : k_{ranges.k_lo, ranges.k_hi}, partition_(k_, ranks) {}

  const CellRange& k() const { return k_; }
  unsigned Owner(const std::int64_t* cell) const {
    const std::size_t a = partition_.axis();
    return partition_.Owner(std::clamp(cell[a], k_.lower[a], k_.upper[a]));
  }
  // The J cells of a rank as a range (empty when lo > hi somewhere).
  void JCells(unsigned rank, const CellRanges& ranges, std::vector<std::int64_t>& lo, std::vector<std::int64_t>& hi) const {
    lo = ranges.j_lo;
    hi = ranges.j_hi;
    const std::size_t a = partition_.axis();
    const LayerRange layers = partition_.Layers(rank);
    if (layers.empty()) {
      hi[a] = lo[a] - 1;
      return;
    }
    if (layers.first > k_.lower[a]) lo[a] = std::max(lo[a], layers.first);
    if (layers.end - 1 < k_.upper[a]) hi[a] = std::min(hi[a], layers.end - 1);
  }

 private:
  CellRange k_;
  SlabPartition partition_;
};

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

// Rank 0's part: the entries claiming null, as records (global id, in H, every bounded successor
// claims 0, the number of null successors, their ids): no cycle among them leaves H, and none
// of them belongs to F.
Check CheckUnboundedPart(const std::vector<std::uint64_t>& records, const CellRange& k) {
  std::vector<std::pair<std::uint64_t, std::size_t>> vertices;  // (id, record offset), by id
  for (std::size_t at = 0; at < records.size(); at += 4 + records[at + 3]) vertices.emplace_back(records[at], at);
  std::sort(vertices.begin(), vertices.end());
  const auto count = static_cast<std::uint32_t>(vertices.size());
  auto vertex_of = [&](std::uint64_t id) {
    return static_cast<std::uint32_t>(
        std::lower_bound(vertices.begin(), vertices.end(), std::pair<std::uint64_t, std::size_t>{id, 0}) - vertices.begin());
  };
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  std::vector<std::uint8_t> in_h(count), eligible(count);
  for (std::uint32_t v = 0; v < count; ++v) {
    const std::size_t at = vertices[v].second;
    in_h[v] = records[at + 1] != 0;
    eligible[v] = in_h[v] && records[at + 2] != 0;
    for (std::uint64_t s = 0; s < records[at + 3]; ++s) edges.emplace_back(v, vertex_of(records[at + 4 + s]));
  }
  if (edges.size() >= std::numeric_limits<std::uint32_t>::max())
    return Undecided("the closed loop among the entries without a bound has more than 2^32 - 1 transitions");
  std::sort(edges.begin(), edges.end());
  const Graph graph(boost::edges_are_sorted, edges.begin(), edges.end(), count);
  Condensation loop;
  if (Check failed = Condense(graph, count, loop)) return failed;
  CellIndex cell(k.lower.size());
  const LoopSubject subject{[&](std::uint32_t v) {
                              CellOfGlobalId(k, vertices[v].first, cell);
                              return "cell " + CellText(cell);
                            },
                            [&](std::uint32_t v) {
                              CellOfGlobalId(k, vertices[v].first, cell);
                              return cell;
                            },
                            [](std::uint32_t) { return std::optional<std::uint32_t>(); }, "H"};
  if (Check failed = CheckCycles(count, loop, in_h, false, subject)) return failed;
  // The largest part closed under null successors whose bounded successors all lie in Z, taken
  // component by component, successors first.
  std::vector<std::uint8_t> in_f(count, 0);
  for (std::uint32_t c = 0; c < loop.components; ++c) {
    const std::uint32_t* begin = loop.order.data() + loop.first[c];
    const std::uint32_t* end = loop.order.data() + loop.first[c + 1];
    bool closed = true;
    for (const std::uint32_t* v = begin; v != end && closed; ++v) {
      closed = eligible[*v] != 0;
      for (auto [t, t_end] = boost::adjacent_vertices(*v, graph); t != t_end && closed; ++t)
        closed = loop.component[*t] == c || in_f[*t];
    }
    if (closed)
      for (const std::uint32_t* v = begin; v != end; ++v) in_f[*v] = 1;
  }
  for (std::uint32_t v = 0; v < count; ++v)
    if (in_f[v]) return Failure{subject.name(v) + " claims steps null, the closed loop needs 0", subject.cell(v)};
  return std::nullopt;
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
  for (std::size_t e = 0; e < mine.size() && !contradicted; ++e) {
    const std::uint32_t claim = RawSteps(mine, e);
    if (claim != kNoBound) most = std::max(most.value_or(0), claim);
    auto contradiction = [&](const std::string& why) {
      return Failure{"cell " + CellText(mine.cell(e)) + " claims steps " + ClaimText(claim) + why, Copy(mine.cell(e))};
    };
    const bool in_h = decisions.in_h[e] != 0;
    const std::uint64_t met = images.Translate(e) ? images.cells() : 0;
    std::uint32_t largest = 0;  // of the bounded successors' claims
    std::optional<std::vector<std::int64_t>> null_successor, nonzero_successor;
    std::vector<std::uint64_t> null_ids;
    for (std::uint64_t m = 0; m < met && !contradicted; ++m) {
      std::uint64_t successor;
      if (images.in_box()) {
        const std::uint32_t entry = images.EntryInBox(m);
        successor = entry == kNone ? kNoEntry : RawSteps(mine, entry);
      } else {
        successor = claim_of(images.Cell(m));
      }
      if (successor == kNoEntry) {
        contradicted = refute(e, " reaches cell " + CellText({images.Cell(m), n}) + ", which has no entry");
      } else if (successor == kNoBound) {
        const std::int64_t* t = images.Cell(m);
        if (!null_successor) null_successor.emplace(t, t + n);
        null_ids.push_back(GlobalIdOf(owners.k(), t));
      } else {
        largest = std::max(largest, static_cast<std::uint32_t>(successor));
        if (successor != 0 && !nonzero_successor) {
          const std::int64_t* t = images.Cell(m);
          nonzero_successor.emplace(t, t + n);
        }
      }
    }
    if (contradicted) break;
    if (reach && in_h) {  // the run is over: the successors have entries, their claims do not matter
      if (claim != 0) contradicted = contradiction(", the closed loop needs 0");
      continue;
    }
    const bool all_zero = !null_successor && !nonzero_successor;
    if (claim == 0) {
      if (!in_h)
        contradicted = contradiction(" outside H");
      else if (!all_zero)
        contradicted = contradiction(", but its successor cell " + CellText(null_successor ? *null_successor : *nonzero_successor) +
                                     " claims " + (null_successor ? "null" : std::to_string(claim_of(nonzero_successor->data()))));
    } else if (claim != kNoBound) {
      if (met == 0)
        contradicted = contradiction(", the closed loop needs unbounded");
      else if (null_successor)
        contradicted = contradiction(", but its successor cell " + CellText(*null_successor) + " claims null");
      else if (largest + 1 != claim)
        contradicted = contradiction(", but its successors claim at most " + std::to_string(largest));
      else if (in_h && all_zero)
        contradicted = contradiction(", the closed loop needs 0");
    } else if (reach) {
      contradicted = contradiction(", but a reach controller brings every cell into H in a bounded number of steps");
    } else if (!null_successor) {
      contradicted = contradiction(", but its successors all claim a bound (at most " + std::to_string(largest) + ")");
    } else {
      ++result.unbounded_entries;
      unbounded_part.insert(unbounded_part.end(), {GlobalIdOf(owners.k(), mine.cell(e).data()), in_h, largest == 0,
                                                   null_ids.size()});
      unbounded_part.insert(unbounded_part.end(), null_ids.begin(), null_ids.end());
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
  if (Check failed = CheckUnboundedPart(unbounded_part, owners.k())) return finish(*failed);
  checks_done(4);

  Conclude(result, std::nullopt, first_uncovered);
  result.seconds = SecondsSince(start);
  return result;
}

}  // namespace qsc::synth
