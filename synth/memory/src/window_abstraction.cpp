#include "qsc/synth/memory/window_abstraction.hpp"

#include <algorithm>
#include <future>
#include <limits>
#include <stdexcept>
#include <thread>

#include "qsc/synth/memory/node_index.hpp"
#include "qsc/synth/memory/window_patterns.hpp"
#include "qsc/synth/model/memory_budget.hpp"

namespace qsc::synth {

Window WindowAbstraction::WindowOf(std::uint32_t node) const {
  std::vector<std::uint32_t> chain{node};
  while (chain.size() < cells(node)) chain.push_back(parent[chain.back()]);
  Window window;
  for (std::size_t k = chain.size(); k-- > 0;) {
    if (k + 1 < chain.size()) window.push_back(parent_input[chain[k]]);
    const CellIndex c = k_grid.Index(cell[chain[k]]);
    window.insert(window.end(), c.begin(), c.end());
  }
  return window;
}

namespace {

constexpr std::uint32_t kExpansionsPerCheck = 64;
// Nodes whose planar geometry is computed ahead at a time.
constexpr std::uint32_t kAheadBatch = 256;

class Builder {
 public:
  Builder(const Spec& spec, unsigned memory, std::uint64_t dense_index_budget, WindowGeometry geometry, bool ahead)
      : memory_(memory), n_(spec.n()), ahead_thread_(ahead), patterns_(spec, memory, geometry),
        index_(patterns_.k_grid().size(), dense_index_budget) {}

  WindowAbstraction Build(const Spec& spec, std::uint64_t memory_budget, const StepProgress& progress) {
    WindowAbstraction& r = result_;
    r.memory = memory_;
    r.n = n_;
    r.k_grid = patterns_.k_grid();
    for (std::uint32_t c = 0; c < r.k_grid.size(); ++c) NodeOf(c, 0, WindowAbstraction::kNoParent, 0);
    r.start_nodes = r.k_grid.size();
    const std::uint32_t inputs = static_cast<std::uint32_t>(spec.inputs.size());
    std::vector<std::uint64_t> offsets{0};
    std::vector<std::uint32_t> targets, list;
    std::vector<std::uint8_t> out;
    std::vector<std::int64_t> floor_a;
    auto check_budget = [&] {
      CheckMemoryBudget("$.synthesis.memory",
                        WindowSynthesisBytes(r.node_count(), targets.size()) +
                            Integer(std::to_string(patterns_.bytes() + index_.bytes())),
                        memory_budget,
                        "memory " + std::to_string(memory_) + ": the synthesis over the " + std::to_string(r.node_count()) +
                            " nodes and " + std::to_string(targets.size()) + " transitions found so far");
    };
    for (std::uint32_t v = 0; v < r.node_count(); ++v) {
      // Often: with generic data one node's expansion can add its inputs' worth of classes and
      // patterns of a few KB each, and takes long enough for the progress line to move.
      if (v % kExpansionsPerCheck == 0) {
        check_budget();
        if (progress) progress("nodes", "expanded", v, r.node_count());
      }
      if (v % kAheadBatch == 0) TurnBatch(v);
      const CellIndex c = r.k_grid.Index(r.cell[v]);
      const std::uint32_t klass = r.window_class[v];
      r.safe.push_back(patterns_.Safe(klass, c));
      const WindowPattern& p = patterns_.PatternOf(
          klass, c, floor_a,
          [&] {
            ListClassLengths();
            return r.WindowOf(v);
          },
          AheadOf(v));
      for (std::uint32_t u = 0; u < inputs; ++u) {
        const bool leaves = patterns_.Leaves(p, floor_a, u);
        out.push_back(leaves);
        if (!leaves) {
          list.clear();
          patterns_.ForEachSuccessor(p, floor_a, u, [&](std::uint32_t cell, std::uint32_t next_class) {
            list.push_back(NodeOf(cell, next_class, v, u));
          });
          std::sort(list.begin(), list.end());
          targets.insert(targets.end(), list.begin(), list.end());
        }
        offsets.push_back(targets.size());
      }
    }
    check_budget();
    r.patterns = patterns_.pattern_count();
    r.filtered_patterns = patterns_.filtered_pattern_count();
    r.ahead_patterns = patterns_.ahead_pattern_count();
    ListClassLengths();
    r.graph = Abstraction::FromCsr(Grid(CellRange{{0}, {std::int64_t{r.node_count()} - 1}}), inputs, std::move(offsets),
                                   std::move(targets), std::move(out));
    return std::move(result_);
  }

 private:
  // At the first node of a batch: takes the geometry computed ahead for it, and starts the next
  // batch's (the nodes found so far) on another thread, where that pays (generic data in the
  // plane: the planar filter is a third of the work, the rest must be done in order).
  // The batches' storage is passed round and reused: both threads share one malloc arena (see
  // qsc_synth.cpp), and fresh lists of met cells for every node made them wait on its lock.
  void TurnBatch(std::uint32_t v) {
    std::vector<AheadGeometry> batch = std::move(ahead_);
    ahead_ = next_ahead_.valid() ? next_ahead_.get() : std::vector<AheadGeometry>{};
    ahead_begin_ = v;
    if (!ahead_thread_ || !patterns_.WorthComputingAhead()) return;
    const WindowAbstraction& r = result_;
    const std::uint32_t begin = v + kAheadBatch, end = std::min(v + 2 * kAheadBatch, r.node_count());
    if (begin >= end) return;
    batch.resize(end - begin);
    for (std::uint32_t w = begin; w < end; ++w)
      patterns_.Ahead(r.window_class[w], r.k_grid.Index(r.cell[w]), batch[w - begin]);
    next_ahead_ = std::async(std::launch::async, [this, batch = std::move(batch)]() mutable {
      for (AheadGeometry& node : batch) patterns_.ComputeAhead(node);
      return std::move(batch);
    });
  }
  const AheadGeometry* AheadOf(std::uint32_t v) const {
    return v - ahead_begin_ < ahead_.size() ? &ahead_[v - ahead_begin_] : nullptr;
  }

  void ListClassLengths() {
    for (auto k = static_cast<std::uint32_t>(result_.class_length.size()); k < patterns_.class_count(); ++k)
      result_.class_length.push_back(patterns_.class_length(k));
  }

  std::uint32_t NodeOf(std::uint32_t cell, std::uint32_t klass, std::uint32_t parent, std::uint32_t input) {
    WindowAbstraction& r = result_;
    if (r.cell.size() >= std::numeric_limits<std::uint32_t>::max() - 1)
      throw std::length_error("memory > 1: more than 2^32 nodes");
    bool found = false;
    const std::uint32_t node = index_.FindOrInsert(cell, klass, static_cast<std::uint32_t>(r.cell.size()), found);
    if (!found) {
      r.cell.push_back(cell);
      r.window_class.push_back(klass);
      r.parent.push_back(parent);
      r.parent_input.push_back(input);
    }
    return node;
  }

  unsigned memory_;
  std::size_t n_;
  bool ahead_thread_;
  WindowPatterns patterns_;
  NodeIndex index_;
  WindowAbstraction result_;
  std::vector<AheadGeometry> ahead_;  // of the nodes from ahead_begin_ on
  std::uint32_t ahead_begin_ = 0;
  std::future<std::vector<AheadGeometry>> next_ahead_;  // declared last: waited for first
};

}  // namespace

WindowAbstraction BuildWindowAbstraction(const Spec& spec, unsigned memory, std::uint64_t dense_index_budget,
                                         std::uint64_t memory_budget, const StepProgress& progress, WindowGeometry geometry,
                                         unsigned threads) {
  if (memory < 1) throw std::invalid_argument("BuildWindowAbstraction: memory must be at least 1");
  const bool ahead = threads == 0 ? std::thread::hardware_concurrency() > 1 : threads > 1;
  return Builder(spec, memory, dense_index_budget, geometry, ahead).Build(spec, memory_budget, progress);
}

}  // namespace qsc::synth
