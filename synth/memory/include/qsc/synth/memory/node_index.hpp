#pragma once
// Node ids of a memory-L abstraction by (current cell, window class), for its builders.

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

namespace qsc::synth {

// Node ids by (current cell, class): a node is looked up once per transition. While classes ×
// cells stays within the budget and within kDenseRowsPerNode times the nodes stored (few classes,
// each at many cells, as on lattice-aligned data), one dense row of cells per class (successors of
// neighbouring nodes are neighbouring cells); beyond it (generic data: about a class per node),
// open addressing over (cell, class) keys.
class NodeIndex {
 public:
  static constexpr std::uint64_t kEmpty = std::numeric_limits<std::uint64_t>::max();
  static constexpr std::uint32_t kAbsent = std::numeric_limits<std::uint32_t>::max();
  // Dense rows may take this many entries per node stored (and kMinDenseEntries in any case).
  static constexpr std::uint64_t kDenseRowsPerNode = 16;
  static constexpr std::uint64_t kMinDenseEntries = std::uint64_t{1} << 20;

  NodeIndex(std::uint32_t cells, std::uint64_t dense_budget)
      : cells_(cells), dense_budget_(dense_budget), keys_(1024, kEmpty), values_(1024) {}
  // The node of (cell, klass), or `fresh` (which is then stored) when it has none; `found` says which.
  std::uint32_t FindOrInsert(std::uint32_t cell, std::uint32_t klass, std::uint32_t fresh, bool& found) {
    if (dense_ && klass >= rows_.size()) {
      const std::uint64_t entries = (std::uint64_t{klass} + 1) * cells_;
      if (entries > dense_budget_ || entries > std::max(kMinDenseEntries, kDenseRowsPerNode * (size_ + 1))) {
        ToSparse();
      } else {
        rows_.resize(klass + 1);
      }
    }
    if (dense_) {
      std::vector<std::uint32_t>& row = rows_[klass];
      if (row.empty()) row.assign(cells_, kAbsent);
      found = row[cell] != kAbsent;
      if (!found) row[cell] = fresh, ++size_;
      return row[cell];
    }
    return Sparse((std::uint64_t{cell} << 32) | klass, fresh, found);
  }
  // The bytes of its rows or its table (counted against the memory budget).
  std::uint64_t bytes() const {
    std::uint64_t row_bytes = 0;
    for (const std::vector<std::uint32_t>& row : rows_) row_bytes += sizeof(std::uint32_t) * row.capacity();
    return row_bytes + (sizeof(std::uint64_t) + sizeof(std::uint32_t)) * keys_.size();
  }

 private:
  std::uint32_t Sparse(std::uint64_t key, std::uint32_t fresh, bool& found) {
    if (2 * (size_ + 1) > keys_.size()) Grow();
    std::size_t slot = Slot(key);
    while (keys_[slot] != kEmpty) {
      if (keys_[slot] == key) return found = true, values_[slot];
      slot = (slot + 1) & (keys_.size() - 1);
    }
    keys_[slot] = key, values_[slot] = fresh, ++size_;
    return found = false, fresh;
  }
  void ToSparse() {
    dense_ = false;
    size_ = 0;  // Sparse counts them again
    bool found = false;
    for (std::uint32_t klass = 0; klass < rows_.size(); ++klass)
      for (std::uint32_t cell = 0; cell < rows_[klass].size(); ++cell)
        if (rows_[klass][cell] != kAbsent) Sparse((std::uint64_t{cell} << 32) | klass, rows_[klass][cell], found);
    rows_ = {};
  }
  std::size_t Slot(std::uint64_t key) const {
    key ^= key >> 33, key *= 0xff51afd7ed558ccdULL, key ^= key >> 33;
    return static_cast<std::size_t>(key) & (keys_.size() - 1);
  }
  void Grow() {
    std::vector<std::uint64_t> keys(keys_.size() * 2, kEmpty);
    std::vector<std::uint32_t> values(keys.size());
    keys.swap(keys_), values.swap(values_);
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] == kEmpty) continue;
      std::size_t slot = Slot(keys[i]);
      while (keys_[slot] != kEmpty) slot = (slot + 1) & (keys_.size() - 1);
      keys_[slot] = keys[i], values_[slot] = values[i];
    }
  }
  std::uint32_t cells_;
  std::uint64_t dense_budget_;
  bool dense_ = true;
  std::vector<std::vector<std::uint32_t>> rows_;
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> values_;
  std::size_t size_ = 0;
};

}  // namespace qsc::synth
