#include "qsc/synth/distributed/rank_window_abstraction.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>

#include "qsc/synth/memory/node_index.hpp"
#include "qsc/synth/memory/window_patterns.hpp"
#include "qsc/synth/model/memory_budget.hpp"
#include "qsc/synth/ranks/table_words.hpp"

namespace qsc::synth {

Window RankWindowAbstraction::WindowOf(std::uint32_t local) const {
  const std::size_t words = class_length[window_class[local]] * (n + 1) - 1;
  const auto first = window_words.begin() + static_cast<std::ptrdiff_t>(window_first[local]);
  return Window(first, first + static_cast<std::ptrdiff_t>(words));
}

std::uint32_t RankWindowAbstraction::LocalOfGlobal(std::uint32_t global_id) const {
  const auto it = std::lower_bound(local_of_global.begin(), local_of_global.end(),
                                   std::pair<std::uint32_t, std::uint32_t>{global_id, 0});
  return it != local_of_global.end() && it->first == global_id ? it->second : kNoNode;
}

namespace {

constexpr std::uint32_t kUnassigned = std::numeric_limits<std::uint32_t>::max();
constexpr std::uint32_t kNoSlot = std::numeric_limits<std::uint32_t>::max();      // no discovery this level
constexpr std::uint32_t kAsked = std::numeric_limits<std::uint32_t>::max() - 1;   // a halo node asked of its owner
constexpr std::uint64_t kNotExpanded = std::numeric_limits<std::uint64_t>::max();

std::uint64_t DistinctTexts(const std::vector<std::uint64_t>& words) {
  std::set<std::string> texts;
  for (std::size_t at = 0; at < words.size();) texts.insert(UnpackText(words, at));
  return texts.size();
}

class RankBuilder {
 public:
  RankBuilder(const Spec& spec, unsigned memory, const RankAbstraction& cells, RankExchange& exchange)
      : memory_(memory), n_(spec.n()), inputs_(static_cast<std::uint32_t>(spec.inputs.size())),
        cells_(cells), exchange_(exchange), patterns_(spec, memory),
        index_(cells.local().cell_count(), kDenseNodeIndexBudget) {
    r_.memory = memory;
    r_.n = n_;
  }

  RankWindowAbstraction Build(std::uint64_t memory_budget, const StepProgress& progress) {
    const Grid& k_grid = patterns_.k_grid();
    std::vector<std::uint32_t> frontier;
    cells_.ForEachOwned([&](std::uint32_t local_cell, std::uint64_t global_cell) {
      const std::uint32_t v = NodeOf(local_cell, global_cell, 0);
      r_.global[v] = static_cast<std::uint32_t>(global_cell);
      const CellIndex c = k_grid.Index(static_cast<std::uint32_t>(global_cell));
      SetWindow(v, Window(c.begin(), c.end()));
      frontier.push_back(v);
    });
    std::uint64_t numbered = k_grid.size();
    std::string refusal;
    while (true) {
      Expand(frontier, memory_budget, progress, refusal);
      ReceiveDiscoveries(exchange_.Exchange(outgoing_));
      const std::uint64_t level = NumberLevel(numbered, frontier);
      AnswerDiscoveries();
      if (refusal.empty()) refusal = Refusal(memory_budget);
      ThrowIfAnyRankRefuses(refusal, "$.synthesis.memory", exchange_);
      numbered += level;
      if (numbered >= std::numeric_limits<std::uint32_t>::max() - 1)
        throw std::length_error("memory > 1: more than 2^32 nodes");
      if (level == 0) break;
    }
    return Finish(numbered);
  }

 private:
  // A discovery of a node not yet numbered: single-process order is (parent's id, input, met
  // entry), the window the parent's extended by that step.
  struct Discovery {
    std::uint64_t parent = 0, step = 0;
    Window window;
    bool operator<(const Discovery& o) const { return parent != o.parent ? parent < o.parent : step < o.step; }
  };

  std::uint32_t NodeOf(std::uint32_t local_cell, std::uint64_t global_cell, std::uint32_t klass) {
    bool found = false;
    const std::uint32_t v = index_.FindOrInsert(local_cell, klass, r_.node_count(), found);
    if (!found) {
      r_.global.push_back(kUnassigned);
      r_.cell.push_back(global_cell);
      r_.window_class.push_back(klass);
      r_.owned.push_back(cells_.Owned(local_cell));
      r_.safe.push_back(patterns_.Safe(klass, patterns_.k_grid().Index(static_cast<std::uint32_t>(global_cell))));
      r_.window_first.push_back(0);
      slot_.push_back(kNoSlot);
      expanded_.push_back(kNotExpanded);
    }
    return v;
  }

  void SetWindow(std::uint32_t v, const Window& window) {
    r_.window_first[v] = r_.window_words.size();
    r_.window_words.insert(r_.window_words.end(), window.begin(), window.end());
  }

  void Offer(std::uint32_t v, Discovery discovery) {
    if (slot_[v] == kNoSlot) {
      slot_[v] = static_cast<std::uint32_t>(pending_.size());
      pending_.push_back(v);
      discoveries_.push_back(std::move(discovery));
    } else if (discovery < discoveries_[slot_[v]]) {
      discoveries_[slot_[v]] = std::move(discovery);
    }
  }

  // The frontier's nodes, in global order: their pairs, and discoveries of their successors.
  void Expand(const std::vector<std::uint32_t>& frontier, std::uint64_t memory_budget, const StepProgress& progress,
              std::string& refusal) {
    outgoing_.assign(exchange_.ranks(), {});
    const Grid& k_grid = patterns_.k_grid();
    std::vector<std::int64_t> floor_a;
    std::vector<std::uint32_t> list;
    for (std::size_t i = 0; i < frontier.size() && refusal.empty(); ++i) {
      if (++expansions_ % 64 == 0) {  // as often as one process (window_abstraction.cpp)
        refusal = Refusal(memory_budget);
        if (progress) progress("nodes", "expanded", expansions_, r_.node_count());
      }
      const std::uint32_t v = frontier[i];
      // The classes' lengths are listed in the result once all are found.
      const auto first = r_.window_words.begin() + static_cast<std::ptrdiff_t>(r_.window_first[v]);
      const Window window(first, first + static_cast<std::ptrdiff_t>(patterns_.class_length(r_.window_class[v]) * (n_ + 1) - 1));
      const CellIndex c = k_grid.Index(static_cast<std::uint32_t>(r_.cell[v]));
      const WindowPattern& p = patterns_.PatternOf(r_.window_class[v], c, floor_a, [&] { return window; });
      expanded_[v] = pair_end_.size();
      for (std::uint32_t u = 0; u < inputs_; ++u) {
        const bool leaves = patterns_.Leaves(p, floor_a, u);
        out_.push_back(leaves);
        if (!leaves) {
          list.clear();
          std::uint64_t e = 0;
          patterns_.ForEachSuccessor(p, floor_a, u, [&](std::uint32_t global_cell, std::uint32_t next_class) {
            const std::uint32_t local_cell = cells_.LocalId(global_cell);
            const std::uint32_t t = NodeOf(local_cell, global_cell, next_class);
            list.push_back(t);
            const std::uint64_t step = std::uint64_t{u} << 32 | e++;
            if (r_.global[t] != kUnassigned) return;
            const CellIndex cell = k_grid.Index(global_cell);
            if (r_.owned[t]) {
              if (slot_[t] == kNoSlot) Offer(t, {r_.global[v], step, ExtendedWindow(window, u, cell, memory_)});
            } else if (slot_[t] == kNoSlot) {  // the first from this rank: the owner decides
              slot_[t] = kAsked;
              const unsigned owner = cells_.partition().Owner(cells_.Layer(local_cell));
              asked_[owner].push_back(t);
              std::vector<std::uint64_t>& words = outgoing_[owner];
              const Window next = ExtendedWindow(window, u, cell, memory_);
              words.insert(words.end(), {exchange_.rank(), global_cell, r_.global[v], step, next.size()});
              words.insert(words.end(), next.begin(), next.end());
            }
          });
          std::sort(list.begin(), list.end());
          targets_.insert(targets_.end(), list.begin(), list.end());
        }
        pair_end_.push_back(targets_.size());
      }
    }
  }

  void ReceiveDiscoveries(const std::vector<std::uint64_t>& words) {
    answers_.assign(exchange_.ranks(), {});
    for (std::size_t at = 0; at < words.size();) {
      const unsigned sender = static_cast<unsigned>(words[at]);
      const std::uint64_t global_cell = words[at + 1];
      Discovery discovery{words[at + 2], words[at + 3], {}};
      const std::size_t length = words[at + 4];
      for (std::size_t j = 0; j < length; ++j) discovery.window.push_back(static_cast<std::int64_t>(words[at + 5 + j]));
      at += 5 + length;
      const std::uint32_t klass = patterns_.ClassOfWindow(discovery.window);
      const std::uint32_t t = NodeOf(cells_.LocalId(global_cell), global_cell, klass);
      r_.holders.push_back({t, sender});
      answers_[sender].push_back(t);
      if (r_.global[t] == kUnassigned) Offer(t, std::move(discovery));
    }
  }

  // Numbers the level's new nodes (every rank's) in single-process order from `numbered` on;
  // the new owned ones, in that order, are the next frontier. Returns the level's size.
  std::uint64_t NumberLevel(std::uint64_t numbered, std::vector<std::uint32_t>& frontier) {
    std::vector<std::uint32_t> order(pending_.size());
    for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return discoveries_[a] < discoveries_[b]; });
    std::vector<std::uint64_t> keys;
    for (std::uint32_t i : order) keys.insert(keys.end(), {discoveries_[i].parent, discoveries_[i].step});
    const std::vector<std::uint64_t> sizes = GatherOnRankZero({keys.size() / 2}, exchange_);
    const std::vector<std::uint64_t> all = GatherOnRankZero(std::move(keys), exchange_);
    std::vector<std::vector<std::uint64_t>> numbers(exchange_.ranks());
    if (exchange_.rank() == 0) {
      std::vector<std::array<std::uint64_t, 4>> merged;  // parent, step, rank, index
      std::size_t at = 0;
      for (unsigned s = 0; s < sizes.size(); ++s)
        for (std::uint64_t i = 0; i < sizes[s]; ++i, at += 2) merged.push_back({all[at], all[at + 1], s, i});
      std::sort(merged.begin(), merged.end());
      for (unsigned s = 0; s < sizes.size(); ++s) numbers[s].resize(sizes[s]);
      for (std::size_t i = 0; i < merged.size(); ++i) numbers[merged[i][2]][merged[i][3]] = numbered + i;
    }
    const std::vector<std::uint64_t> received = exchange_.Exchange(numbers);
    const std::vector<std::uint64_t>& mine = exchange_.rank() == 0 ? numbers[0] : received;
    frontier.clear();
    for (std::size_t k = 0; k < order.size(); ++k) {
      const std::uint32_t v = pending_[order[k]];
      r_.global[v] = static_cast<std::uint32_t>(mine[k]);
      SetWindow(v, discoveries_[order[k]].window);
      slot_[v] = kNoSlot;
      frontier.push_back(v);
    }
    pending_.clear();
    discoveries_.clear();
    return exchange_.Sum(exchange_.rank() == 0 ? std::uint64_t{all.size() / 2} : 0);
  }

  // Every discovery gets its node's global id back; the asking rank then knows its halo node.
  void AnswerDiscoveries() {
    std::vector<std::vector<std::uint64_t>> ids(exchange_.ranks());
    for (unsigned s = 0; s < ids.size(); ++s)
      for (std::uint32_t t : answers_[s]) ids[s].push_back(r_.global[t]);
    const std::vector<std::uint64_t> received = exchange_.Exchange(ids);
    std::size_t at = 0;
    for (unsigned s = 0; s < exchange_.ranks(); ++s) {
      for (std::uint32_t t : asked_[s]) {
        r_.global[t] = static_cast<std::uint32_t>(received[at++]);
        slot_[t] = kNoSlot;
      }
      asked_[s].clear();
    }
  }

  // Why this rank's nodes and transitions so far are beyond the budget, or nothing.
  std::string Refusal(std::uint64_t memory_budget) const {
    try {
      // The synthesis's estimate, and the windows this rank keeps of its nodes (one process keeps a link).
      const Integer bytes = WindowSynthesisBytes(r_.node_count(), targets_.size()) +
                            Integer(8) * Integer(std::to_string(r_.window_words.size())) +
                            Integer(std::to_string(patterns_.bytes() + index_.bytes()));
      CheckMemoryBudget("$.synthesis.memory", bytes, memory_budget,
                        "memory " + std::to_string(memory_) + " on rank " + std::to_string(exchange_.rank()) + " of " +
                            std::to_string(exchange_.ranks()) + ": the synthesis over its " +
                            std::to_string(r_.node_count()) + " nodes and " + std::to_string(targets_.size()) +
                            " transitions found so far");
    } catch (const BudgetExceeded& e) {
      return std::string(e.what()).substr(std::string("$.synthesis.memory: ").size());
    }
    return {};
  }

  RankWindowAbstraction Finish(std::uint64_t nodes) {
    r_.nodes = nodes;
    for (std::uint32_t k = 0; k < patterns_.class_count(); ++k) {
      r_.class_length.push_back(patterns_.class_length(k));
      r_.class_keys.push_back(patterns_.ClassKey(k));
    }
    std::vector<std::uint64_t> class_words, pattern_words;
    for (const std::string& key : r_.class_keys) PackText(key, class_words);
    for (const std::string& key : patterns_.PatternKeys()) PackText(key, pattern_words);
    const std::vector<std::uint64_t> all_classes = GatherOnRankZero(std::move(class_words), exchange_);
    const std::vector<std::uint64_t> all_patterns = GatherOnRankZero(std::move(pattern_words), exchange_);
    if (exchange_.rank() == 0) r_.window_classes = DistinctTexts(all_classes), r_.patterns = DistinctTexts(all_patterns);
    std::sort(r_.holders.begin(), r_.holders.end());
    for (std::uint32_t v = 0; v < r_.node_count(); ++v) r_.local_of_global.push_back({r_.global[v], v});
    std::sort(r_.local_of_global.begin(), r_.local_of_global.end());
    // The pairs in local order: owned nodes' as expanded, the halo's out.
    std::vector<std::uint64_t> offsets{0};
    std::vector<std::uint32_t> targets;
    std::vector<std::uint8_t> out;
    targets.reserve(targets_.size());
    for (std::uint32_t v = 0; v < r_.node_count(); ++v)
      for (std::uint32_t u = 0; u < inputs_; ++u) {
        if (expanded_[v] != kNotExpanded) {
          const std::size_t pair = expanded_[v] + u;
          const std::uint64_t begin = pair == 0 ? 0 : pair_end_[pair - 1];
          targets.insert(targets.end(), targets_.begin() + static_cast<std::ptrdiff_t>(begin),
                         targets_.begin() + static_cast<std::ptrdiff_t>(pair_end_[pair]));
          out.push_back(out_[pair]);
        } else {
          out.push_back(1);
        }
        offsets.push_back(targets.size());
      }
    std::vector<std::uint32_t>().swap(targets_);
    if (r_.node_count() > 0)
      r_.graph = Abstraction::FromCsr(Grid(CellRange{{0}, {std::int64_t{r_.node_count()} - 1}}), inputs_, std::move(offsets),
                                      std::move(targets), std::move(out));
    return std::move(r_);
  }

  unsigned memory_;
  std::size_t n_;
  std::uint32_t inputs_;
  const RankAbstraction& cells_;
  RankExchange& exchange_;
  WindowPatterns patterns_;
  NodeIndex index_;
  RankWindowAbstraction r_;
  std::vector<std::uint32_t> slot_;
  std::vector<std::uint64_t> expanded_;  // per node, its first pair in pair_end_
  std::vector<std::uint32_t> pending_;
  std::vector<Discovery> discoveries_;
  std::vector<std::vector<std::uint64_t>> outgoing_;
  std::vector<std::vector<std::uint32_t>> asked_ = std::vector<std::vector<std::uint32_t>>(exchange_.ranks());
  std::vector<std::vector<std::uint32_t>> answers_;
  std::vector<std::uint64_t> pair_end_;
  std::vector<std::uint32_t> targets_;
  std::vector<std::uint8_t> out_;
  std::uint64_t expansions_ = 0;
};

}  // namespace

RankWindowAbstraction BuildRankWindowAbstraction(const Spec& spec, unsigned memory, const RankAbstraction& cells,
                                                 RankExchange& exchange, std::uint64_t memory_budget,
                                                 const StepProgress& progress) {
  return RankBuilder(spec, memory, cells, exchange).Build(memory_budget, progress);
}

}  // namespace qsc::synth
