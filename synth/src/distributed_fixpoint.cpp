#include "qsc/synth/distributed_fixpoint.hpp"

namespace qsc::synth {
namespace {

// Owned `cells` by global id, one list per other rank: those in the layers that rank numbers.
std::vector<std::vector<std::uint64_t>> ForNeighbours(const RankAbstraction& part, const std::vector<std::uint32_t>& cells) {
  const std::vector<LayerRange>& extended = part.extended_of();
  std::vector<std::vector<std::uint64_t>> outgoing(extended.size());
  for (std::uint32_t c : cells) {
    const std::int64_t layer = part.Layer(c);
    for (unsigned s = 0; s < extended.size(); ++s)
      if (s != part.rank() && layer >= extended[s].first && layer < extended[s].end) outgoing[s].push_back(part.GlobalId(c));
  }
  return outgoing;
}

// Sends owned `cells` to the ranks that number them; returns the local ids of the cells the
// others sent here.
std::vector<std::uint32_t> Share(const RankAbstraction& part, const std::vector<std::uint32_t>& cells, RankExchange& exchange) {
  std::vector<std::uint32_t> received;
  for (std::uint64_t id : exchange.Exchange(ForNeighbours(part, cells))) received.push_back(part.LocalId(id));
  return received;
}

}  // namespace

CellSet DistributedGreatestControlledInvariant(const RankAbstraction& part, const CellSet& candidates,
                                               const CellSet& keep, RankExchange& exchange) {
  const Abstraction& a = part.local();
  const std::uint32_t cells = a.cell_count();
  const std::uint32_t inputs = a.input_count();
  CellSet x(cells, 0);
  for (std::uint32_t c = 0; c < cells; ++c) x[c] = candidates[c] || keep[c];
  // As GreatestControlledInvariant, for the removable owned cells: good pairs and their count.
  std::vector<std::uint8_t> good_pair(a.pair_count(), 0);
  std::vector<std::uint32_t> good(cells, 0);
  auto removable = [&](std::uint32_t c) { return x[c] && !keep[c] && part.Owned(c); };
  auto in_x = [&](std::uint32_t t) { return x[t] != 0; };
  std::vector<std::uint32_t> removed;
  for (std::uint32_t c = 0; c < cells; ++c) {
    if (!removable(c)) continue;
    const Abstraction::CellView view = a.cell(c);
    for (std::uint32_t u = 0; u < inputs; ++u)
      if (view.AllSuccessors(u, in_x)) {
        good_pair[std::uint64_t{c} * inputs + u] = 1;
        ++good[c];
      }
  }
  for (std::uint32_t c = 0; c < cells; ++c)
    if (removable(c) && good[c] == 0) removed.push_back(c);
  for (std::uint32_t c : removed) x[c] = 0;
  // Each round empties the local work list, then trades the owned cells it removed for the halo
  // cells the neighbours removed: a fixed point once no rank removed anything.
  std::vector<std::uint32_t> work = removed;
  for (;;) {
    while (!work.empty()) {
      const std::uint32_t gone = work.back();
      work.pop_back();
      a.ForEachPredecessor(gone, [&](std::uint32_t c, std::uint32_t u) {
        if (!removable(c)) return;
        std::uint8_t& flag = good_pair[std::uint64_t{c} * inputs + u];
        if (!flag) return;
        flag = 0;
        if (--good[c] == 0) {
          x[c] = 0;
          work.push_back(c);
          removed.push_back(c);
        }
      });
    }
    const std::vector<std::uint32_t> received = Share(part, removed, exchange);
    if (exchange.Sum(removed.size()) == 0) break;
    removed.clear();
    for (std::uint32_t c : received) {
      x[c] = 0;
      work.push_back(c);
    }
  }
  return x;
}

FixpointResult DistributedSolve(const RankAbstraction& part, const CellSet& h, Objective objective,
                                RankExchange& exchange) {
  const std::uint32_t cells = part.local().cell_count();
  FixpointResult result;
  const CellSet none(cells, 0);
  result.invariant = DistributedGreatestControlledInvariant(part, h, none, exchange);
  result.layer.assign(cells, 0);
  result.outer_iterations = 1;
  switch (objective) {
    case Objective::kInvariance:
      result.basin = result.invariant;
      result.rank = ZeroRanksOn(result.invariant);
      return result;
    case Objective::kReach:
      result.rank = DistributedAttractorRanks(part, h, exchange);
      result.basin = RankedCells(result.rank);
      return result;
    case Objective::kPracticalStability:
      break;
  }
  // The rounds of Solve; CPre(Y) of the owned cells reaches the neighbours before the invariant.
  result.rank = DistributedAttractorRanks(part, result.invariant, exchange);
  CellSet y = RankedCells(result.rank);
  const Abstraction& a = part.local();
  const std::uint32_t inputs = a.input_count();
  auto in_y = [&](std::uint32_t t) { return y[t] != 0; };
  for (;;) {
    CellSet reach_y = y;
    std::vector<std::uint32_t> added;
    for (std::uint32_t c = 0; c < cells; ++c) {
      if (reach_y[c] || !part.Owned(c)) continue;
      const Abstraction::CellView view = a.cell(c);
      for (std::uint32_t u = 0; u < inputs && !reach_y[c]; ++u) reach_y[c] = view.AllSuccessors(u, in_y);
      if (reach_y[c]) added.push_back(c);
    }
    for (std::uint32_t c : Share(part, added, exchange)) reach_y[c] = 1;
    CellSet candidates = h;
    for (std::uint32_t c = 0; c < cells; ++c) candidates[c] = candidates[c] || reach_y[c];
    CellSet x = DistributedGreatestControlledInvariant(part, candidates, reach_y, exchange);
    ++result.outer_iterations;
    std::uint64_t grew = 0;
    for (std::uint32_t c = 0; c < cells; ++c)
      if (x[c] && !y[c]) {
        result.layer[c] = result.outer_iterations - 1;
        grew += part.Owned(c);
      }
    if (exchange.Sum(grew) == 0) break;
    y = std::move(x);
  }
  result.basin = std::move(y);
  return result;
}

std::vector<std::uint32_t> DistributedAttractorRanks(const RankAbstraction& part, const CellSet& target,
                                                     RankExchange& exchange) {
  const Abstraction& a = part.local();
  const std::uint32_t cells = a.cell_count();
  const std::uint32_t inputs = a.input_count();
  std::vector<std::uint32_t> rank(cells, kUnreached);
  // missing[input · cells + cell] for owned cells outside the target, as in AttractorRanks.
  std::vector<std::uint32_t> missing(a.pair_count(), 0);
  std::vector<std::uint32_t> frontier;
  for (std::uint32_t c = 0; c < cells; ++c) {
    if (target[c]) {
      rank[c] = 0;
      frontier.push_back(c);
    } else if (part.Owned(c)) {
      const Abstraction::CellView view = a.cell(c);
      for (std::uint32_t u = 0; u < inputs; ++u) missing[std::uint64_t{u} * cells + c] = view.successor_count(u);
    }
  }
  // Level by level as AttractorRanks; the owned cells ranked at a level reach the neighbours
  // before the next, where they decrement the neighbours' counters as their own cells do.
  for (std::uint32_t level = 0;; ++level) {
    std::vector<std::uint32_t> next;
    for (std::uint32_t reached : frontier)
      a.ForEachPredecessor(reached, [&](std::uint32_t c, std::uint32_t u) {
        if (rank[c] != kUnreached || !part.Owned(c)) return;
        if (--missing[std::uint64_t{u} * cells + c] != 0) return;
        rank[c] = level + 1;
        next.push_back(c);
      });
    const std::uint64_t ranked_here = next.size();
    for (std::uint32_t c : Share(part, next, exchange)) {
      rank[c] = level + 1;
      next.push_back(c);
    }
    if (exchange.Sum(ranked_here) == 0) break;
    frontier = std::move(next);
  }
  return rank;
}

}  // namespace qsc::synth
