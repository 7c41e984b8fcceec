#pragma once
/// Successors and predecessors from the translation structure, without storing transitions.
/// In grid units the image centre of cell k is Ã·k + b_u with Ã = diag(Δ)⁻¹·A·diag(Δ). If d_j is
/// the common denominator of column j of Ã, then Post(k + d_j·e_j, u) = Post(k, u) + d_j·Ã·e_j
/// exactly (a grid translation), so Post is one pattern per (residue class of k mod d, input),
/// computed once by the exact test on the class's first cell in K, moved by M·m where
/// k = representative + d∘m and M = Ã·diag(d) is an integer matrix. Pre(j) inverts this: the
/// pattern cells s with j − s ∈ M·Zⁿ (same residue adj(M)·s mod det M as j) give m = M⁻¹(j − s).

#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "qsc/synth/abstraction/image_shape.hpp"
#include "qsc/synth/model/grid.hpp"
#include "qsc/synth/model/spec.hpp"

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

  /// The contexts of consecutive cells, without a division: sweeps over the cells use it.
  class Cursor {
   public:
    Cursor(const SuccessorPatterns& patterns, std::uint32_t cell);
    const Context& context() const { return context_; }
    void Next();  // to the following cell id

   private:
    void Refresh();
    const SuccessorPatterns* p_;
    Context context_;
    // Per axis: the cell's coordinate above K's lower corner, as class digit + classes · multiple.
    std::array<std::int64_t, kMaxDimension> from_lower_{}, digit_{}, multiple_{};
  };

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
  /// Every successor satisfies `accept`, tested up to the first that does not; only for a pair
  /// that is not Out().
  template <class P>
  bool All(const Context& context, std::uint32_t input, P&& accept) const {
    const std::size_t pattern = context.pattern_row + input;
    for (std::uint32_t i = begin_[pattern]; i < begin_[pattern + 1]; ++i)
      if (!accept(static_cast<std::uint32_t>(ids_[i] + context.id_shift))) return false;
    return true;
  }
  /// f(cell, input) for every pair with an input in [first_input, end_input) that is not out and
  /// has `target` among its successors.
  template <class F>
  void ForEachPredecessor(std::uint32_t target, std::uint32_t first_input, std::uint32_t end_input, F&& f) const;

  /// Every predecessor entry of the target's residue group passes for it (no per-entry tests).
  bool AllEntriesPass(std::uint32_t target) const {
    bool all = false;
    WithDimension([&](auto n) { all = Locate<decltype(n)::value>(target).interior; });
    return all;
  }

  std::uint32_t max_successors() const { return max_successors_; }
  std::size_t pattern_count() const { return begin_.size() - 1; }
  std::size_t pattern_cells() const { return ids_.size(); }
  std::uint64_t lattice_index() const { return lattice_index_; }
  /// The exact test that computed the patterns.
  Arithmetic arithmetic() const { return arithmetic_; }
  std::size_t normal_count() const { return normal_count_; }

 private:
  SuccessorPatterns() = default;
  static constexpr std::uint32_t kNoGroup = 0xFFFFFFFF;
  // A target's coordinates j, quotients q (adj(M)·j = |det M|·q + residue), residue group, and
  // whether every entry of the group passes its tests for it.
  template <std::size_t N>
  struct Located {
    std::array<std::int64_t, N> j, q;
    std::uint64_t id_of_q = 0;  // Σ sign·q_i·d_i·stride_i; ids wrap modulo 2^64 like the offsets
    std::uint32_t group = kNoGroup;
    bool interior = false;
  };
  template <class F>
  void WithDimension(F&& f) const;  // f(std::integral_constant<n>)
  template <std::size_t N>
  Located<N> Locate(std::uint32_t target) const;
  template <std::size_t N, class F>
  void Predecessors(std::uint32_t target, std::uint32_t first_input, std::uint32_t end_input, F& f) const;
  template <std::size_t N>
  void Decode(std::uint32_t cell, std::array<std::int64_t, N>& index) const {
    for (std::size_t i = 0; i < std::min(n_, N); ++i) {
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
  std::uint64_t lattice_index_ = 1;  // |det M|
  std::vector<std::int64_t> representative_;  // n per class
  std::vector<std::uint32_t> begin_;           // per pattern (class · inputs + input), + 1
  std::vector<std::int64_t> ids_;              // K-grid id formula of the representative's successors
  std::vector<std::int64_t> box_;              // per pattern: n lower then n upper cell indices
  std::uint32_t max_successors_ = 0;
  // Predecessor entries (one per pattern cell s), grouped by residue of s modulo M·Zⁿ, by input
  // within a group.
  // Residue key → group, open addressing with linear probing (at most half full): the lookup of
  // every predecessor query stays within a cache line or two.
  static constexpr std::uint64_t kNoKey = ~std::uint64_t{0};  // keys are below 2^63
  std::vector<std::uint64_t> group_key_;
  std::vector<std::uint32_t> group_of_key_;
  unsigned group_shift_ = 64;
  std::size_t KeySlot(std::uint64_t key) const {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> group_shift_);
  }
  std::uint32_t GroupOf(std::uint64_t key) const {
    for (std::size_t slot = KeySlot(key);; slot = (slot + 1) & (group_key_.size() - 1)) {
      if (group_key_[slot] == key) return group_of_key_[slot];
      if (group_key_[slot] == kNoKey) return kNoGroup;
    }
  }
  std::vector<std::uint32_t> group_begin_;
  std::vector<std::int64_t> entry_data_;    // 4 per axis: lowest target, target range, lowest q, largest m
  std::vector<std::uint64_t> entry_offset_;  // source id minus sign(det M)·Σ q_i·d_i·stride_i, mod 2^64
  // Per group, 4 per axis: the targets j and quotients q for which every entry's tests pass.
  std::vector<std::int64_t> group_interior_;
  std::vector<std::uint32_t> entry_input_;
  std::array<std::int64_t, kMaxDimension> period_stride_{};  // d_i · stride_i
};

template <class F>
void SuccessorPatterns::WithDimension(F&& f) const {
  switch (n_) {
    case 1: return f(std::integral_constant<std::size_t, 1>{});
    case 2: return f(std::integral_constant<std::size_t, 2>{});
    case 3: return f(std::integral_constant<std::size_t, 3>{});
    case 4: return f(std::integral_constant<std::size_t, 4>{});
    case 5: return f(std::integral_constant<std::size_t, 5>{});
    default: return f(std::integral_constant<std::size_t, 6>{});
  }
}

template <class F>
void SuccessorPatterns::ForEachPredecessor(std::uint32_t target, std::uint32_t first_input, std::uint32_t end_input,
                                           F&& f) const {
  WithDimension([&](auto n) { Predecessors<decltype(n)::value>(target, first_input, end_input, f); });
}

template <std::size_t N>
SuccessorPatterns::Located<N> SuccessorPatterns::Locate(std::uint32_t target) const {
  Located<N> at;
  Decode(target, at.j);
  std::uint64_t key = 0;
  const auto index = static_cast<std::int64_t>(lattice_index_);
  for (std::size_t i = 0; i < N; ++i) {
    std::int64_t sum = 0;
    for (std::size_t l = 0; l < N; ++l) sum += adjugate_[i * N + l] * at.j[l];
    std::int64_t residue = sum % index;
    at.q[i] = sum / index;
    if (residue < 0) {
      residue += index;
      --at.q[i];
    }
    key = key * lattice_index_ + static_cast<std::uint64_t>(residue);
    at.id_of_q += static_cast<std::uint64_t>(sign_ * at.q[i]) * static_cast<std::uint64_t>(period_stride_[i]);
  }
  at.group = GroupOf(key);
  if (at.group == kNoGroup) return at;
  const std::int64_t* interior = &group_interior_[std::size_t{at.group} * 4 * N];
  at.interior = true;
  for (std::size_t i = 0; i < N; ++i)
    at.interior = at.interior && at.j[i] >= interior[4 * i] && at.j[i] <= interior[4 * i + 1] &&
                  at.q[i] >= interior[4 * i + 2] && at.q[i] <= interior[4 * i + 3];
  return at;
}

template <std::size_t N, class F>
void SuccessorPatterns::Predecessors(std::uint32_t target, std::uint32_t first_input, std::uint32_t end_input,
                                     F& f) const {
  const Located<N> at = Locate<N>(target);
  if (at.group == kNoGroup) return;
  const auto inputs_begin = entry_input_.begin() + group_begin_[at.group];
  const auto inputs_end = entry_input_.begin() + group_begin_[at.group + 1];
  const auto first = static_cast<std::uint32_t>(std::lower_bound(inputs_begin, inputs_end, first_input) - entry_input_.begin());
  const auto last = end_input >= inputs_
                        ? static_cast<std::uint32_t>(inputs_end - entry_input_.begin())
                        : static_cast<std::uint32_t>(std::lower_bound(inputs_begin, inputs_end, end_input) - entry_input_.begin());
  if (at.interior) {
    for (std::uint32_t e = first; e < last; ++e)
      f(static_cast<std::uint32_t>(entry_offset_[e] + at.id_of_q), entry_input_[e]);
    return;
  }
  const std::int64_t* entry = entry_data_.data() + std::size_t{first} * 4 * N;
  for (std::uint32_t e = first; e < last; ++e, entry += 4 * N) {
    // Per axis: the target range for which the pair stays in K, and the quotient range for which
    // the source representative + d∘m lies in K. Branch-free: acceptance mispredicts otherwise.
    std::uint64_t outside = 0;
    for (std::size_t i = 0; i < N; ++i) {
      outside |= static_cast<std::uint64_t>(static_cast<std::uint64_t>(at.j[i] - entry[4 * i]) >
                                            static_cast<std::uint64_t>(entry[4 * i + 1]));
      outside |= static_cast<std::uint64_t>(static_cast<std::uint64_t>(at.q[i] - entry[4 * i + 2]) >
                                            static_cast<std::uint64_t>(entry[4 * i + 3]));
    }
    if (!outside) f(static_cast<std::uint32_t>(entry_offset_[e] + at.id_of_q), entry_input_[e]);
  }
}

}  // namespace qsc::synth
