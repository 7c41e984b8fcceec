#include "qsc/synth/fixpoint.hpp"

#include <algorithm>

namespace qsc::synth {

Predecessors::Predecessors(const Abstraction& abstraction) {
  const std::uint32_t cells = abstraction.cell_count();
  offsets_.assign(std::uint64_t{cells} + 1, 0);
  for (std::uint64_t p = 0; p < abstraction.pair_count(); ++p)
    for (std::uint32_t t : abstraction.successors(p)) ++offsets_[t + 1];
  for (std::uint32_t c = 0; c < cells; ++c) offsets_[c + 1] += offsets_[c];
  pairs_.resize(offsets_[cells]);
  std::vector<std::uint64_t> fill(offsets_.begin(), offsets_.end() - 1);
  for (std::uint64_t p = 0; p < abstraction.pair_count(); ++p)
    for (std::uint32_t t : abstraction.successors(p)) pairs_[fill[t]++] = static_cast<std::uint32_t>(p);
}

namespace {

bool AllIn(std::span<const std::uint32_t> cells, const CellSet& x) {
  return std::all_of(cells.begin(), cells.end(), [&](std::uint32_t c) { return x[c] != 0; });
}

}  // namespace

CellSet ControlledPredecessors(const Abstraction& abstraction, const CellSet& x) {
  CellSet result(abstraction.cell_count(), 0);
  const std::uint32_t inputs = abstraction.input_count();
  for (std::uint32_t cell = 0; cell < abstraction.cell_count(); ++cell)
    for (std::uint32_t u = 0; u < inputs && !result[cell]; ++u) {
      const std::uint64_t p = abstraction.Pair(cell, u);
      result[cell] = !abstraction.out(p) && AllIn(abstraction.successors(p), x);
    }
  return result;
}

CellSet GreatestControlledInvariant(const Abstraction& abstraction, const Predecessors& predecessors,
                                    const CellSet& candidates, const CellSet& keep) {
  const std::uint32_t cells = abstraction.cell_count();
  const std::uint32_t inputs = abstraction.input_count();
  CellSet x = candidates;
  for (std::uint32_t c = 0; c < cells; ++c) x[c] = x[c] || keep[c];
  // missing[p]: successors of pair p outside X; good[c]: pairs of c that are not out with none missing.
  std::vector<std::uint32_t> missing(abstraction.pair_count(), 0);
  std::vector<std::uint32_t> good(cells, 0);
  std::vector<std::uint32_t> removed;
  for (std::uint32_t c = 0; c < cells; ++c) {
    for (std::uint32_t u = 0; u < inputs; ++u) {
      const std::uint64_t p = abstraction.Pair(c, u);
      for (std::uint32_t t : abstraction.successors(p)) missing[p] += x[t] ? 0 : 1;
      good[c] += !abstraction.out(p) && missing[p] == 0;
    }
  }
  // Counters reflect the initial X; each removal below then updates them exactly once.
  for (std::uint32_t c = 0; c < cells; ++c)
    if (x[c] && !keep[c] && good[c] == 0) {
      x[c] = 0;
      removed.push_back(c);
    }
  while (!removed.empty()) {
    const std::uint32_t gone = removed.back();
    removed.pop_back();
    for (std::uint32_t p : predecessors.of(gone)) {
      if (missing[p]++ != 0 || abstraction.out(p)) continue;
      const std::uint32_t c = p / inputs;
      if (--good[c] == 0 && x[c] && !keep[c]) {
        x[c] = 0;
        removed.push_back(c);
      }
    }
  }
  return x;
}

std::vector<std::uint32_t> AttractorRanks(const Abstraction& abstraction, const Predecessors& predecessors,
                                          const CellSet& target) {
  const std::uint32_t cells = abstraction.cell_count();
  const std::uint32_t inputs = abstraction.input_count();
  std::vector<std::uint32_t> rank(cells, kUnreached);
  std::vector<std::uint32_t> missing(abstraction.pair_count());
  for (std::uint64_t p = 0; p < abstraction.pair_count(); ++p)
    missing[p] = static_cast<std::uint32_t>(abstraction.successors(p).size());
  std::vector<std::uint32_t> frontier, next;
  for (std::uint32_t c = 0; c < cells; ++c)
    if (target[c]) {
      rank[c] = 0;
      frontier.push_back(c);
    }
  // Layer by layer: a pair's counter reaches zero when its highest-ranked successor is processed.
  for (std::uint32_t level = 0; !frontier.empty(); ++level) {
    for (std::uint32_t reached : frontier)
      for (std::uint32_t p : predecessors.of(reached)) {
        if (--missing[p] != 0 || abstraction.out(p)) continue;
        const std::uint32_t c = p / inputs;
        if (rank[c] == kUnreached) {
          rank[c] = level + 1;
          next.push_back(c);
        }
      }
    frontier.swap(next);
    next.clear();
  }
  return rank;
}

FixpointResult Solve(const Abstraction& abstraction, const CellSet& h, Objective objective) {
  const std::uint32_t cells = abstraction.cell_count();
  const Predecessors predecessors(abstraction);
  FixpointResult result;
  const CellSet none(cells, 0);
  result.invariant = GreatestControlledInvariant(abstraction, predecessors, h, none);
  result.layer.assign(cells, 0);
  result.outer_iterations = 1;
  auto ranked = [&](const std::vector<std::uint32_t>& rank) {
    CellSet set(cells, 0);
    for (std::uint32_t c = 0; c < cells; ++c) set[c] = rank[c] != kUnreached;
    return set;
  };
  switch (objective) {
    case Objective::kInvariance:
      result.basin = result.invariant;
      result.rank.assign(cells, kUnreached);
      for (std::uint32_t c = 0; c < cells; ++c)
        if (result.invariant[c]) result.rank[c] = 0;
      return result;
    case Objective::kReach:
      result.rank = AttractorRanks(abstraction, predecessors, h);
      result.basin = ranked(result.rank);
      return result;
    case Objective::kPracticalStability:
      break;
  }
  // μY starts from Attr(Inv): it is below the least fixed point and Y ⊆ F(Y), so the iteration
  // from there converges to the same least fixed point with far fewer rounds.
  result.rank = AttractorRanks(abstraction, predecessors, result.invariant);
  CellSet y = ranked(result.rank);
  for (;;) {
    const CellSet reach_y = ControlledPredecessors(abstraction, y);
    CellSet candidates = h;
    for (std::uint32_t c = 0; c < cells; ++c) candidates[c] = candidates[c] || reach_y[c];
    CellSet x = GreatestControlledInvariant(abstraction, predecessors, candidates, reach_y);
    ++result.outer_iterations;
    bool grew = false;
    for (std::uint32_t c = 0; c < cells; ++c)
      if (x[c] && !y[c]) {
        result.layer[c] = result.outer_iterations - 1;
        grew = true;
      }
    if (!grew) break;
    y = std::move(x);
  }
  result.basin = std::move(y);
  return result;
}

}  // namespace qsc::synth
