#include "qsc/synth/games/fixpoint.hpp"

#include "qsc/synth/games/cell_sharing.hpp"

#include <algorithm>
#include <atomic>
#include <limits>
#include <string>

namespace qsc::synth {
namespace {

// One pass's count for Solve's progress, from any thread; nothing without a progress callback.
class PassCount {
 public:
  PassCount() = default;
  PassCount(const StepProgress& progress, std::string pass, std::string_view unit, std::uint64_t total)
      : progress_(progress ? &progress : nullptr), pass_(std::move(pass)), unit_(unit), total_(total) {
    Add(0);
  }
  void Add(std::uint64_t n) {
    if (progress_) (*progress_)(pass_, unit_, done_.fetch_add(n) + n, total_);
  }

 private:
  const StepProgress* progress_ = nullptr;
  std::string pass_;
  std::string_view unit_;
  std::uint64_t total_ = 0;
  std::atomic<std::uint64_t> done_{0};
};

// visit(c) for every cell, over the abstraction's threads, counted in blocks.
template <class Visit>
void ForEachCellCounted(const Abstraction& abstraction, PassCount& count, Visit&& visit) {
  constexpr std::uint32_t kCountedBlock = 1 << 16;
  ParallelBlocks(abstraction.cell_count(), abstraction.threads(), [&](unsigned, std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t block = begin; block < end; block += kCountedBlock) {
      const std::uint32_t block_end = std::min(end, block + kCountedBlock);
      for (std::uint32_t c = block; c < block_end; ++c) visit(c);
      count.Add(block_end - block);
    }
  });
}

// CPre(X) written into `result` for the owned cells where `result` is still 0; returns those
// it added when other processes must hear of them.
std::vector<std::uint32_t> AddControlledPredecessors(const Abstraction& abstraction, const CellSet& x, CellSet& result,
                                                     PassCount& count, const CellSharing& sharing) {
  const std::uint32_t inputs = abstraction.input_count();
  auto in_x = [&](std::uint32_t t) { return x[t] != 0; };
  const CellSet before = sharing.alone() ? CellSet() : result;
  ForEachCellCounted(abstraction, count, [&](std::uint32_t c) {
    if (result[c] || !sharing.Owned(c)) return;
    const Abstraction::CellView view = abstraction.cell(c);
    for (std::uint32_t u = 0; u < inputs && !result[c]; ++u) result[c] = view.AllSuccessors(u, in_x);
  });
  std::vector<std::uint32_t> added;
  if (!sharing.alone())
    for (std::uint32_t c = 0; c < abstraction.cell_count(); ++c)
      if (result[c] && !before[c]) added.push_back(c);
  return added;
}

template <class Counter>
std::vector<std::uint32_t> Ranks(const Abstraction& abstraction, const CellSet& target, PassCount& count,
                                 const CellSharing& sharing) {
  const std::uint32_t cells = abstraction.cell_count();
  const std::uint32_t inputs = abstraction.input_count();
  std::vector<std::uint32_t> rank(cells, kUnreached);
  // missing[input · cells + cell]: successors of the pair not ranked yet; the pair fires when its
  // last successor is ranked. Input-major, so that threads owning different inputs write
  // separate blocks of counters (sharing a cache line at most where two blocks meet).
  std::vector<Counter> missing(abstraction.pair_count(), 0);
  ParallelBlocks(cells, abstraction.threads(), [&](unsigned, std::uint32_t begin, std::uint32_t end) {
    abstraction.ForEachCell(begin, end, [&](std::uint32_t c, const Abstraction::CellView& view) {
      if (target[c] || !sharing.Owned(c)) return;
      for (std::uint32_t u = 0; u < inputs; ++u)
        missing[std::uint64_t{u} * cells + c] = static_cast<Counter>(view.successor_count(u));
    });
  });
  std::vector<std::uint64_t> ranked((std::uint64_t{cells} + 63) / 64, 0);
  auto mark = [&](std::uint32_t c, std::uint32_t level) {
    rank[c] = level;
    ranked[c >> 6] |= std::uint64_t{1} << (c & 63);
  };
  std::vector<std::uint32_t> frontier;
  for (std::uint32_t c = 0; c < cells; ++c)
    if (target[c]) {
      mark(c, 0);
      frontier.push_back(c);
    }
  // Level by level. A large level is split over the threads by input: each owns the counters of
  // its inputs, so only the ranked bits are shared (set by an atomic or; the thread that sets a
  // bit owns the cell's rank; the join ends each level). Ranks do not depend on the order.
  // Counters of ranked cells are decremented too, and never read again: a test before every
  // decrement mispredicts and costs more than the write. A pair is decremented at most once per
  // successor, so a counter that started at its successor count stops at zero, and a target's
  // (or another process's cell's), which started at zero, wraps once but cannot come back to
  // zero: AttractorRanks picks a Counter wider than max_successors(). Cells the other processes
  // ranked at a level join the next level's frontier as the own ones do.
  const unsigned threads = std::max(1u, std::min(abstraction.threads(), inputs));
  std::vector<std::vector<std::uint32_t>> next_of(threads);
  for (std::uint32_t level = 0;; ++level) {
    count.Add(frontier.size());
    const unsigned workers = frontier.size() < kParallelLevelCells ? 1 : threads;
    ParallelBlocks(workers, workers, [&](unsigned t, std::uint32_t, std::uint32_t) {
      const std::uint32_t first_input = inputs * t / workers, end_input = inputs * (t + 1) / workers;
      std::vector<std::uint32_t>& mine = next_of[t];
      for (std::uint32_t reached : frontier)
        abstraction.ForEachPredecessor(reached, first_input, end_input, [&](std::uint32_t c, std::uint32_t u) {
          if (--missing[std::uint64_t{u} * cells + c] != 0) return;
          std::atomic_ref<std::uint64_t> word(ranked[c >> 6]);
          const std::uint64_t bit = std::uint64_t{1} << (c & 63);
          if ((word.load(std::memory_order_relaxed) & bit) || (word.fetch_or(bit, std::memory_order_relaxed) & bit)) return;
          rank[c] = level + 1;
          mine.push_back(c);
        });
    });
    frontier.clear();
    for (std::vector<std::uint32_t>& mine : next_of) {
      frontier.insert(frontier.end(), mine.begin(), mine.end());
      mine.clear();
    }
    if (sharing.alone()) {
      if (frontier.empty()) break;
      continue;
    }
    const std::uint64_t ranked_here = frontier.size();
    for (std::uint32_t c : sharing.share(frontier)) {
      mark(c, level + 1);
      frontier.push_back(c);
    }
    if (sharing.sum(ranked_here) == 0) break;
  }
  return rank;
}

CellSet GreatestControlledInvariant(const Abstraction& abstraction, const CellSet& candidates, const CellSet& keep,
                                    PassCount& count, const CellSharing& sharing) {
  const std::uint32_t cells = abstraction.cell_count();
  const std::uint32_t inputs = abstraction.input_count();
  CellSet x = candidates;
  for (std::uint32_t c = 0; c < cells; ++c) x[c] = x[c] || keep[c];
  // Only owned cells of X outside `keep` can be removed; they get a compact slot. good_pair
  // marks their pairs that are not out with every successor in X, good counts them per slot.
  constexpr std::uint32_t kFixed = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> slot(cells, kFixed);
  std::uint32_t removable = 0;
  for (std::uint32_t c = 0; c < cells; ++c)
    if (x[c] && !keep[c] && sharing.Owned(c)) slot[c] = removable++;
  std::vector<std::uint8_t> good_pair(std::uint64_t{removable} * inputs, 0);
  std::vector<std::uint32_t> good(removable, 0);
  auto in_x = [&](std::uint32_t t) { return x[t] != 0; };
  ForEachCellCounted(abstraction, count, [&](std::uint32_t c) {
    if (slot[c] == kFixed) return;
    const Abstraction::CellView view = abstraction.cell(c);
    for (std::uint32_t u = 0; u < inputs; ++u)
      if (view.AllSuccessors(u, in_x)) {
        good_pair[std::uint64_t{slot[c]} * inputs + u] = 1;
        ++good[slot[c]];
      }
  });
  std::vector<std::uint32_t> work;
  for (std::uint32_t c = 0; c < cells; ++c)
    if (slot[c] != kFixed && good[slot[c]] == 0) {
      x[c] = 0;
      work.push_back(c);
    }
  // Alone, one work list to its end. A rank empties its own, then trades the owned cells it
  // removed for the halo cells the others removed: a fixed point once no rank removed anything.
  std::vector<std::uint32_t> removed = sharing.alone() ? std::vector<std::uint32_t>() : work;
  for (;;) {
    while (!work.empty()) {
      const std::uint32_t gone = work.back();
      work.pop_back();
      abstraction.ForEachPredecessor(gone, [&](std::uint32_t c, std::uint32_t u) {
        if (slot[c] == kFixed || !x[c]) return;
        std::uint8_t& flag = good_pair[std::uint64_t{slot[c]} * inputs + u];
        if (!flag) return;
        flag = 0;
        if (--good[slot[c]] == 0) {
          x[c] = 0;
          work.push_back(c);
          if (!sharing.alone()) removed.push_back(c);
        }
      });
    }
    if (sharing.alone()) break;
    work = sharing.share(removed);
    if (sharing.sum(removed.size()) == 0) break;
    removed.clear();
    for (std::uint32_t c : work) x[c] = 0;
  }
  return x;
}

std::vector<std::uint32_t> AttractorRanks(const Abstraction& abstraction, const CellSet& target, PassCount& count,
                                          const CellSharing& sharing) {
  if (abstraction.max_successors() < 0xFF) return Ranks<std::uint8_t>(abstraction, target, count, sharing);
  if (abstraction.max_successors() < 0xFFFF) return Ranks<std::uint16_t>(abstraction, target, count, sharing);
  return Ranks<std::uint32_t>(abstraction, target, count, sharing);
}

const CellSharing kAlone{};

}  // namespace

CellSet ControlledPredecessors(const Abstraction& abstraction, const CellSet& x) {
  CellSet result(abstraction.cell_count(), 0);
  PassCount uncounted;
  AddControlledPredecessors(abstraction, x, result, uncounted, kAlone);
  return result;
}

CellSet GreatestControlledInvariant(const Abstraction& abstraction, const CellSet& candidates, const CellSet& keep,
                                    const CellSharing& sharing) {
  PassCount uncounted;
  return GreatestControlledInvariant(abstraction, candidates, keep, uncounted, sharing);
}

CellSet GreatestControlledInvariant(const Abstraction& abstraction, const CellSet& candidates, const CellSet& keep) {
  return GreatestControlledInvariant(abstraction, candidates, keep, kAlone);
}

std::vector<std::uint32_t> AttractorRanks(const Abstraction& abstraction, const CellSet& target,
                                          const CellSharing& sharing) {
  PassCount uncounted;
  return AttractorRanks(abstraction, target, uncounted, sharing);
}

std::vector<std::uint32_t> AttractorRanks(const Abstraction& abstraction, const CellSet& target) {
  return AttractorRanks(abstraction, target, kAlone);
}

CellSet RankedCells(const std::vector<std::uint32_t>& rank) {
  CellSet set(rank.size(), 0);
  for (std::size_t c = 0; c < rank.size(); ++c) set[c] = rank[c] != kUnreached;
  return set;
}

std::vector<std::uint32_t> ZeroRanksOn(const CellSet& set) {
  std::vector<std::uint32_t> rank(set.size(), kUnreached);
  for (std::size_t c = 0; c < set.size(); ++c)
    if (set[c]) rank[c] = 0;
  return rank;
}

FixpointResult Solve(const Abstraction& abstraction, const CellSet& h, Objective objective,
                     const StepProgress& progress) {
  return Solve(abstraction, h, objective, progress, kAlone);
}

FixpointResult Solve(const Abstraction& abstraction, const CellSet& h, Objective objective,
                     const StepProgress& progress, const CellSharing& sharing) {
  const std::uint32_t cells = abstraction.cell_count();
  constexpr std::string_view kChecked = "checked", kRanked = "ranked";
  FixpointResult result;
  const CellSet none(cells, 0);
  PassCount invariant_count(progress, "invariant", kChecked, cells);
  result.invariant = GreatestControlledInvariant(abstraction, h, none, invariant_count, sharing);
  result.layer.assign(cells, 0);
  result.outer_iterations = 1;
  switch (objective) {
    case Objective::kInvariance:
      result.basin = result.invariant;
      result.rank = ZeroRanksOn(result.invariant);
      return result;
    case Objective::kReach: {
      PassCount attractor_count(progress, "attractor", kRanked, cells);
      result.rank = AttractorRanks(abstraction, h, attractor_count, sharing);
      result.basin = RankedCells(result.rank);
      return result;
    }
    case Objective::kPracticalStability:
      break;
  }
  // μY starts from Attr(Inv): it is below the least fixed point and Y ⊆ F(Y), so the iteration
  // from there converges to the same least fixed point with far fewer rounds.
  {
    PassCount attractor_count(progress, "attractor", kRanked, cells);
    result.rank = AttractorRanks(abstraction, result.invariant, attractor_count, sharing);
  }
  CellSet y = RankedCells(result.rank);
  for (;;) {
    // Every Y here satisfies Y ⊆ CPre(Y) (Attr(Inv) = Inv ∪ CPre(Attr(Inv)) and Inv ⊆ CPre(Inv);
    // each round keeps it), so CPre(Y) only needs computing outside Y. A round checks every
    // cell twice: for CPre(Y), then for the invariant inside. CPre(Y) of the owned cells
    // reaches the other processes before the invariant.
    PassCount round_count(progress, "round " + std::to_string(result.outer_iterations + 1), kChecked, 2ull * cells);
    CellSet reach_y = y;
    const std::vector<std::uint32_t> added = AddControlledPredecessors(abstraction, y, reach_y, round_count, sharing);
    if (!sharing.alone())
      for (std::uint32_t c : sharing.share(added)) reach_y[c] = 1;
    CellSet candidates = h;
    for (std::uint32_t c = 0; c < cells; ++c) candidates[c] = candidates[c] || reach_y[c];
    CellSet x = GreatestControlledInvariant(abstraction, candidates, reach_y, round_count, sharing);
    ++result.outer_iterations;
    std::uint64_t grew = 0;
    for (std::uint32_t c = 0; c < cells; ++c)
      if (x[c] && !y[c]) {
        result.layer[c] = result.outer_iterations - 1;
        grew += sharing.Owned(c);
      }
    if ((sharing.alone() ? grew : sharing.sum(grew)) == 0) break;
    y = std::move(x);
  }
  result.basin = std::move(y);
  return result;
}

}  // namespace qsc::synth
