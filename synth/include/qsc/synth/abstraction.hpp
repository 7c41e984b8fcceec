#pragma once
/// The finite abstraction over the cells of K: successor lists per (cell, input) pair in CSR form.

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "qsc/synth/grid.hpp"
#include "qsc/synth/image_shape.hpp"
#include "qsc/synth/spec.hpp"

namespace qsc::synth {

struct AbstractionOptions {
  unsigned threads = 0;  // 0: all hardware threads
  std::optional<Arithmetic> arithmetic;  // force wider exact arithmetic (tests)
  /// Called about five times a second with (cells done, cells total), from a helper thread.
  std::function<void(std::uint64_t, std::uint64_t)> progress;
};

class Abstraction {
 public:
  Abstraction() = default;

  const Grid& grid() const { return grid_; }
  std::uint32_t cell_count() const { return grid_.size(); }
  std::uint32_t input_count() const { return input_count_; }
  std::uint64_t pair_count() const { return out_.size(); }
  std::uint64_t transition_count() const { return targets_.size(); }
  std::uint64_t out_pair_count() const;

  static std::uint64_t Pair(std::uint32_t cell, std::uint32_t input, std::uint32_t inputs) {
    return static_cast<std::uint64_t>(cell) * inputs + input;
  }
  std::uint64_t Pair(std::uint32_t cell, std::uint32_t input) const {
    return Pair(cell, input, input_count_);
  }
  /// Some state of the pair's cell can leave K under the pair's input (no successors stored).
  bool out(std::uint64_t pair) const { return out_[pair] != 0; }
  /// Post of a pair that is not out: K-grid ids, ascending.
  std::span<const std::uint32_t> successors(std::uint64_t pair) const {
    return {targets_.data() + offsets_[pair], targets_.data() + offsets_[pair + 1]};
  }

  Arithmetic arithmetic() const { return arithmetic_; }
  std::size_t normal_count() const { return normal_count_; }
  unsigned threads() const { return threads_; }

  /// An abstraction given explicitly (tests, imported models): successors[pair] for every pair
  /// `cell * inputs + input`, ascending ids; out pairs must have no successors.
  static Abstraction FromSuccessors(Grid grid, std::uint32_t inputs,
                                    const std::vector<std::vector<std::uint32_t>>& successors,
                                    std::vector<std::uint8_t> out);

  friend Abstraction BuildAbstraction(const Spec& spec, const AbstractionOptions& options);

 private:
  Grid grid_;
  std::uint32_t input_count_ = 0;
  std::vector<std::uint64_t> offsets_;  // pair_count + 1
  std::vector<std::uint32_t> targets_;
  std::vector<std::uint8_t> out_;
  Arithmetic arithmetic_ = Arithmetic::kInt64;
  std::size_t normal_count_ = 0;
  unsigned threads_ = 1;
};

/// Builds the exact abstraction of a validated spec.
Abstraction BuildAbstraction(const Spec& spec, const AbstractionOptions& options = {});

}  // namespace qsc::synth
