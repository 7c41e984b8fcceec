#pragma once
/// The finite abstraction over the cells of K. Two storages answer the same queries: successor
/// patterns of the translation structure (nothing per transition is stored), or explicit CSR
/// successor and predecessor lists (any A; also the exact-only reference the patterns are tested
/// against).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "qsc/synth/abstraction/image_shape.hpp"
#include "qsc/synth/abstraction/successor_patterns.hpp"
#include "qsc/synth/model/grid.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth {

enum class Storage {
  kAuto,      // patterns where the translation structure applies, else explicit lists
  kPatterns,  // patterns, or std::invalid_argument naming why they do not apply
  kExplicit,  // every pair's successors computed by the exact test and stored
};

struct AbstractionOptions {
  unsigned threads = 0;  // 0: all hardware threads
  Storage storage = Storage::kAuto;
  std::optional<Arithmetic> arithmetic;  // force wider exact arithmetic (tests)
  /// Bytes the synthesis may use (0: 75 % of physical memory); beyond it BudgetExceeded.
  std::uint64_t memory_budget = 0;
  /// Called about five times a second with (cells done, cells total), from a helper thread; it may
  /// throw to stop the abstraction, and BuildAbstraction then throws it.
  std::function<void(std::uint64_t, std::uint64_t)> progress;
};

/// What reports quote of an abstraction; it outlives the abstraction's storage.
struct AbstractionSummary {
  std::uint64_t cells = 0;  // K may exceed 2^32 cells when it is split over ranks
  std::uint32_t inputs = 0;
  std::uint64_t transitions = 0, out_pairs = 0;
  std::size_t normals = 0;
  Arithmetic arithmetic = Arithmetic::kInt64;
  bool patterned = false;
  std::string storage_note;
  std::uint64_t exact_tests = 0;  // pairs the exact test decided itself (the rest are translates)
  std::size_t pattern_cells = 0;
  std::uint64_t lattice_index = 0;
  unsigned threads = 1;
};

class Abstraction {
 public:
  Abstraction();
  ~Abstraction();
  Abstraction(Abstraction&&) noexcept;
  Abstraction& operator=(Abstraction&&) noexcept;

  /// The successors of one cell under each input.
  class CellView {
   public:
    /// Some state of the cell can leave K under the input.
    bool out(std::uint32_t input) const {
      return a_->patterns_ ? a_->patterns_->Out(context_, input) : a_->out_[first_pair_ + input] != 0;
    }
    /// 0 for an out pair.
    std::uint32_t successor_count(std::uint32_t input) const {
      if (out(input)) return 0;
      return a_->patterns_ ? a_->patterns_->Count(context_, input)
                           : static_cast<std::uint32_t>(a_->offsets_[first_pair_ + input + 1] -
                                                        a_->offsets_[first_pair_ + input]);
    }
    /// f(id) for each successor, ascending; nothing for an out pair.
    template <class F>
    void ForEachSuccessor(std::uint32_t input, F&& f) const {
      if (out(input)) return;
      if (a_->patterns_) return a_->patterns_->ForEach(context_, input, f);
      const std::uint64_t p = first_pair_ + input;
      for (std::uint64_t i = a_->offsets_[p]; i < a_->offsets_[p + 1]; ++i) f(a_->targets_[i]);
    }
    /// The pair is not out and every successor satisfies `accept` (tested up to the first that
    /// does not).
    template <class P>
    bool AllSuccessors(std::uint32_t input, P&& accept) const {
      if (out(input)) return false;
      if (a_->patterns_) return a_->patterns_->All(context_, input, accept);
      const std::uint64_t p = first_pair_ + input;
      for (std::uint64_t i = a_->offsets_[p]; i < a_->offsets_[p + 1]; ++i)
        if (!accept(a_->targets_[i])) return false;
      return true;
    }
    std::vector<std::uint32_t> SuccessorList(std::uint32_t input) const {
      std::vector<std::uint32_t> list;
      ForEachSuccessor(input, [&](std::uint32_t t) { list.push_back(t); });
      return list;
    }

   private:
    friend class Abstraction;
    CellView(const Abstraction* a, std::uint32_t cell) : a_(a), first_pair_(std::uint64_t{cell} * a->input_count_) {
      if (a->patterns_) context_ = a->patterns_->ContextOf(cell);
    }
    CellView(const Abstraction* a, std::uint32_t cell, const SuccessorPatterns::Context& context)
        : a_(a), first_pair_(std::uint64_t{cell} * a->input_count_), context_(context) {}
    const Abstraction* a_;
    std::uint64_t first_pair_;
    SuccessorPatterns::Context context_;
  };

  CellView cell(std::uint32_t c) const { return CellView(this, c); }
  /// f(c, cell(c)) for c in [begin, end), in order (cheaper than cell() one by one).
  template <class F>
  void ForEachCell(std::uint32_t begin, std::uint32_t end, F&& f) const {
    if (begin >= end) return;
    if (!patterns_) {
      for (std::uint32_t c = begin; c < end; ++c) f(c, CellView(this, c));
      return;
    }
    SuccessorPatterns::Cursor cursor(*patterns_, begin);
    for (std::uint32_t c = begin;; cursor.Next()) {
      f(c, CellView(this, c, cursor.context()));
      if (++c == end) break;
    }
  }

  /// Pair-level queries (tests, small tools); hot loops use cell() once for all inputs.
  std::uint64_t Pair(std::uint32_t cell, std::uint32_t input) const { return std::uint64_t{cell} * input_count_ + input; }
  bool out(std::uint64_t pair) const {
    return cell(static_cast<std::uint32_t>(pair / input_count_)).out(static_cast<std::uint32_t>(pair % input_count_));
  }
  std::vector<std::uint32_t> successors(std::uint64_t pair) const {
    return cell(static_cast<std::uint32_t>(pair / input_count_)).SuccessorList(static_cast<std::uint32_t>(pair % input_count_));
  }

  /// f(cell, input) for every pair that is not out and has `target` among its successors.
  template <class F>
  void ForEachPredecessor(std::uint32_t target, F&& f) const {
    ForEachPredecessor(target, 0, input_count_, f);
  }
  /// The same, for the inputs in [first_input, end_input) only.
  template <class F>
  void ForEachPredecessor(std::uint32_t target, std::uint32_t first_input, std::uint32_t end_input, F&& f) const {
    if (patterns_) return patterns_->ForEachPredecessor(target, first_input, end_input, f);
    for (std::uint64_t i = predecessor_offsets_[target]; i < predecessor_offsets_[target + 1]; ++i) {
      const std::uint32_t input = predecessors_[i] % input_count_;
      if (input >= first_input && input < end_input) f(predecessors_[i] / input_count_, input);
    }
  }

  const Grid& grid() const { return grid_; }
  std::uint32_t cell_count() const { return grid_.size(); }
  std::uint32_t input_count() const { return input_count_; }
  std::uint64_t pair_count() const { return std::uint64_t{grid_.size()} * input_count_; }
  std::uint64_t transition_count() const { return transition_count_; }
  std::uint64_t out_pair_count() const { return out_pair_count_; }
  /// The most successors of any pair (bounds the counters of the fixed points).
  std::uint32_t max_successors() const { return max_successors_; }

  /// Successors are translated patterns (else explicit lists); `storage_note` says why not.
  bool patterned() const { return patterns_ != nullptr; }
  const std::string& storage_note() const { return storage_note_; }
  const SuccessorPatterns* patterns() const { return patterns_.get(); }
  Arithmetic arithmetic() const { return arithmetic_; }
  std::size_t normal_count() const { return normal_count_; }
  unsigned threads() const { return threads_; }
  AbstractionSummary summary() const;

  /// An abstraction given explicitly (tests, restricted games): successors[pair] for every pair
  /// `cell * inputs + input`, ascending ids; out pairs must have no successors.
  static Abstraction FromSuccessors(Grid grid, std::uint32_t inputs,
                                    const std::vector<std::vector<std::uint32_t>>& successors,
                                    std::vector<std::uint8_t> out);
  /// The same from CSR arrays: successors of pair p are targets[offsets[p], offsets[p + 1]).
  static Abstraction FromCsr(Grid grid, std::uint32_t inputs, std::vector<std::uint64_t> offsets,
                             std::vector<std::uint32_t> targets, std::vector<std::uint8_t> out);

  friend Abstraction BuildAbstraction(const Spec& spec, const AbstractionOptions& options);

 private:
  void IndexPredecessors();

  Grid grid_;
  std::uint32_t input_count_ = 0;
  std::unique_ptr<const SuccessorPatterns> patterns_;
  std::string storage_note_;
  // Explicit storage: CSR over pairs, and the pairs (as ids) having each cell as a successor.
  std::vector<std::uint64_t> offsets_;
  std::vector<std::uint32_t> targets_;
  std::vector<std::uint8_t> out_;
  std::vector<std::uint64_t> predecessor_offsets_;
  std::vector<std::uint32_t> predecessors_;
  std::uint64_t transition_count_ = 0, out_pair_count_ = 0;
  std::uint32_t max_successors_ = 0;
  Arithmetic arithmetic_ = Arithmetic::kInt64;
  std::size_t normal_count_ = 0;
  unsigned threads_ = 1;
};

/// Builds the exact abstraction of a validated spec.
Abstraction BuildAbstraction(const Spec& spec, const AbstractionOptions& options = {});

/// Runs body(thread, begin, end) on `threads` contiguous blocks of [0, count), block 0 on this thread;
/// once all have ended, rethrows the exception of the first block that threw.
void ParallelBlocks(std::uint32_t count, unsigned threads,
                    const std::function<void(unsigned, std::uint32_t, std::uint32_t)>& body);

}  // namespace qsc::synth
