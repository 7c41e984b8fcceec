#pragma once
/// One rank's part of the abstraction: the cells of its slab (owned) and of the layers their
/// successors reach (the halo), numbered locally, with the exact successors of the owned cells.

#include <cstdint>
#include <vector>

#include "qsc/synth/abstraction.hpp"
#include "qsc/synth/slab_partition.hpp"
#include "qsc/synth/spec.hpp"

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
