#pragma once
/// Successors and predecessors from the translation structure, without storing transitions.
/// In grid units the image centre of cell k is Ã·k + b_u with Ã = diag(Δ)⁻¹·A·diag(Δ). If d_j is
/// the common denominator of column j of Ã, then Post(k + d_j·e_j, u) = Post(k, u) + d_j·Ã·e_j
/// exactly (a grid translation), so Post is one pattern per (residue class of k mod d, input),
/// computed once by the exact test on the class's first cell in K, moved by M·m where
/// k = representative + d∘m and M = Ã·diag(d) is an integer matrix. Pre(j) inverts this: the
/// pattern cells s with j − s ∈ M·Zⁿ (same residue adj(M)·s mod det M as j) give m = M⁻¹(j − s).

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "qsc/synth/grid.hpp"
#include "qsc/synth/image_shape.hpp"
#include "qsc/synth/spec.hpp"

namespace qsc::synth {

class SuccessorPatterns {
 public:
  /// Where one source cell's patterns sit: its class and the translation M·m.
  struct Context {
    std::uint32_t pattern_row = 0;  // class · inputs
    std::int64_t id_shift = 0;
    std::array<std::int64_t, kMaxDimension> shift{};
  };

  /// nullptr, with the reason in `why`, when the structure does not apply (singular A) or would
  /// not pay (too many residue classes, values beyond 64 bits).
  static std::unique_ptr<SuccessorPatterns> Make(const Spec& spec, const Grid& k_grid, std::string& why);

  Context ContextOf(std::uint32_t cell) const;

  bool Out(const Context& context, std::uint32_t input) const {
    const std::size_t pattern = context.pattern_row + input;
    const std::int64_t* lo = &box_[pattern * 2 * n_];
    const std::int64_t* hi = lo + n_;
    for (std::size_t i = 0; i < n_; ++i)
      if (lo[i] + context.shift[i] < k_lower_[i] || hi[i] + context.shift[i] > k_upper_[i]) return true;
    return false;
  }
  std::uint32_t Count(const Context& context, std::uint32_t input) const {
    const std::size_t pattern = context.pattern_row + input;
    return static_cast<std::uint32_t>(begin_[pattern + 1] - begin_[pattern]);
  }
  /// f(successor id), ascending; only for a pair that is not Out().
  template <class F>
  void ForEach(const Context& context, std::uint32_t input, F&& f) const {
    const std::size_t pattern = context.pattern_row + input;
    for (std::uint32_t i = begin_[pattern]; i < begin_[pattern + 1]; ++i)
      f(static_cast<std::uint32_t>(ids_[i] + context.id_shift));
  }
  /// f(cell, input) for every pair that is not out and has `target` among its successors.
  template <class F>
  void ForEachPredecessor(std::uint32_t target, F&& f) const;

  std::uint32_t max_successors() const { return max_successors_; }
  std::size_t pattern_count() const { return begin_.size() - 1; }
  std::size_t pattern_cells() const { return ids_.size(); }
  std::uint64_t lattice_index() const { return lattice_index_; }
  /// The exact test that computed the patterns.
  Arithmetic arithmetic() const { return arithmetic_; }
  std::size_t normal_count() const { return normal_count_; }

 private:
  SuccessorPatterns() = default;
  std::int64_t DivideByDeterminant(std::int64_t x) const {  // x is a multiple of det M
    return sign_ * static_cast<std::int64_t>(static_cast<std::uint64_t>(x >> det_twos_) * det_odd_inverse_);
  }
  void Decode(std::uint32_t cell, std::array<std::int64_t, kMaxDimension>& index) const {
    for (std::size_t i = 0; i < n_; ++i) {
      index[i] = k_lower_[i] + static_cast<std::int64_t>(cell / stride_[i]);
      cell %= stride_[i];
    }
  }

  std::size_t n_ = 0;
  std::uint32_t inputs_ = 0;
  Arithmetic arithmetic_ = Arithmetic::kInt64;
  std::size_t normal_count_ = 0;
  std::array<std::int64_t, kMaxDimension> k_lower_{}, k_upper_{};
  std::array<std::uint32_t, kMaxDimension> stride_{};
  std::array<std::int64_t, kMaxDimension> period_{}, classes_per_axis_{};
  std::array<std::int64_t, kMaxDimension * kMaxDimension> translation_{};  // M, row-major
  std::array<std::int64_t, kMaxDimension * kMaxDimension> adjugate_{};     // adj(M)
  std::int64_t sign_ = 1;  // of det M
  unsigned det_twos_ = 0;
  std::uint64_t det_odd_inverse_ = 1, lattice_index_ = 1;  // |det M| = 2^twos · odd
  std::vector<std::int64_t> representative_;  // n per class
  std::vector<std::uint32_t> begin_;           // per pattern (class · inputs + input), + 1
  std::vector<std::int64_t> ids_;              // K-grid id formula of the representative's successors
  std::vector<std::int64_t> box_;              // per pattern: n lower then n upper cell indices
  std::uint32_t max_successors_ = 0;
  // Predecessor entries (one per pattern cell s), grouped by residue of s modulo M·Zⁿ.
  std::unordered_map<std::uint64_t, std::uint32_t> residue_group_;
  std::vector<std::uint32_t> group_begin_;
  std::vector<std::int64_t> entry_data_;  // 4 per axis: adj(M)·s, lowest and highest target, largest m
  std::vector<std::int64_t> entry_base_;  // K-grid id of the class representative
  std::vector<std::uint32_t> entry_input_;
  std::array<std::int64_t, kMaxDimension> period_stride_{};  // d_i · stride_i
};

template <class F>
void SuccessorPatterns::ForEachPredecessor(std::uint32_t target, F&& f) const {
  std::array<std::int64_t, kMaxDimension> j, aj;
  Decode(target, j);
  std::uint64_t key = 0;
  for (std::size_t i = 0; i < n_; ++i) {
    std::int64_t sum = 0;
    for (std::size_t l = 0; l < n_; ++l) sum += adjugate_[i * n_ + l] * j[l];
    aj[i] = sum;
    const std::int64_t residue = sum % static_cast<std::int64_t>(lattice_index_);
    key = key * lattice_index_ + static_cast<std::uint64_t>(residue < 0 ? residue + static_cast<std::int64_t>(lattice_index_) : residue);
  }
  const auto group = residue_group_.find(key);
  if (group == residue_group_.end()) return;
  const std::size_t width = 4 * n_;
  for (std::uint32_t e = group_begin_[group->second]; e < group_begin_[group->second + 1]; ++e) {
    // Per axis: adj(M)·s, the targets for which the pair stays in K, and the largest multiple m
    // that keeps the source in K; the source is representative + d∘m with m = M⁻¹(j − s).
    const std::int64_t* entry = &entry_data_[e * width];
    bool inside = true;
    for (std::size_t i = 0; i < n_ && inside; ++i) inside = j[i] >= entry[4 * i + 1] && j[i] <= entry[4 * i + 2];
    if (!inside) continue;
    std::int64_t id = entry_base_[e];
    for (std::size_t i = 0; i < n_ && inside; ++i) {
      const std::int64_t m = DivideByDeterminant(aj[i] - entry[4 * i]);
      inside = static_cast<std::uint64_t>(m) <= static_cast<std::uint64_t>(entry[4 * i + 3]);
      id += m * period_stride_[i];
    }
    if (inside) f(static_cast<std::uint32_t>(id), entry_input_[e]);
  }
}

}  // namespace qsc::synth
