#pragma once
/// One rank's part of the abstraction: the cells of its slab (owned) and of the layers their
/// successors reach (the halo), numbered locally, with the exact successors of the owned cells.

#include <cstdint>
#include <vector>

#include "qsc/synth/abstraction/abstraction.hpp"
#include "qsc/synth/model/spec.hpp"
#include "qsc/synth/ranks/slab_partition.hpp"

namespace qsc::synth {

class RankAbstraction {
 public:
  /// Builds rank `rank`'s part. The local abstraction is the abstraction of the spec with K cut
  /// to the extended layers: for an owned cell, leaving them is leaving K (they hold every
  /// successor inside K), so its pairs are exact; halo cells' own successors are not used.
  RankAbstraction(const Spec& spec, const SlabPartition& partition, unsigned rank, const AbstractionOptions& options = {});
  /// Rank `rank`'s part cut from a whole abstraction (tests, explicit games): the extended layers
  /// are those its owned cells' successors meet.
  static RankAbstraction Cut(const Abstraction& whole, const SlabPartition& partition, unsigned rank);

  /// The same part over another local abstraction of the same cells (a fixed feedback's loop).
  RankAbstraction WithLocal(Abstraction local) const;

  unsigned rank() const { return rank_; }
  const SlabPartition& partition() const { return partition_; }
  const Abstraction& local() const { return local_; }
  /// The layers this rank numbers, along partition().axis(): the hull of its slab's layers and
  /// those its successors meet.
  LayerRange extended() const { return extended_[rank_]; }
  /// Every rank's extended layers (where its neighbours must send what changes).
  const std::vector<LayerRange>& extended_of() const { return extended_; }
  LayerRange owned() const { return partition_.Layers(rank_); }
  bool Owned(std::uint32_t local_id) const;
  std::int64_t Layer(std::uint32_t local_id) const;
  /// Ids on K's row-major numbering (64 bits: K may hold more than 2^32 cells).
  std::uint64_t GlobalId(std::uint32_t local_id) const;
  /// The local id of a cell of K inside the extended layers.
  std::uint32_t LocalId(std::uint64_t global_id) const;
  /// The layer of a cell of K by its global id.
  std::int64_t GlobalLayer(std::uint64_t global_id) const;
  /// f(local id, global id) for every owned cell, in increasing order of both.
  template <class F>
  void ForEachOwned(F&& f) const {
    if (owned().empty() || local_.cell_count() == 0) return;
    const std::uint64_t outer_count = local_.cell_count() / (inner_ * static_cast<std::uint64_t>(local_layers_));
    const auto first = static_cast<std::uint64_t>(owned().first - extended().first);
    const auto k_first = static_cast<std::uint64_t>(owned().first - k_.lower[partition_.axis()]);
    const auto layers = static_cast<std::uint64_t>(owned().size());
    for (std::uint64_t outer = 0; outer < outer_count; ++outer) {
      const std::uint64_t local = (outer * static_cast<std::uint64_t>(local_layers_) + first) * inner_;
      const std::uint64_t global = (outer * static_cast<std::uint64_t>(k_layers_) + k_first) * inner_;
      for (std::uint64_t i = 0; i < layers * inner_; ++i) f(static_cast<std::uint32_t>(local + i), global + i);
    }
  }

 private:
  RankAbstraction(const SlabPartition& partition, unsigned rank, CellRange k);
  void SetExtended(std::vector<LayerRange> extended);

  SlabPartition partition_;
  unsigned rank_;
  CellRange k_;
  std::vector<LayerRange> extended_;
  Abstraction local_;
  // Ids split as (outer, layer, inner): inner counts the cells of the axes after the split axis.
  std::uint64_t inner_ = 1;
  std::int64_t k_layers_ = 0, local_layers_ = 0;
};

}  // namespace qsc::synth
