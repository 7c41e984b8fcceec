#pragma once
/// K's cells split into slabs of whole layers along one axis, one slab per process (MPI rank),
/// and the layers each slab's successors can reach: what a rank must know of its neighbours.

#include <cstddef>
#include <cstdint>

#include "qsc/synth/model/grid.hpp"
#include "qsc/synth/model/spec.hpp"

namespace qsc::synth {

/// Layers [first, end) along the split axis, as cell coordinates; empty when first == end.
struct LayerRange {
  std::int64_t first = 0, end = 0;
  bool empty() const { return first >= end; }
  std::int64_t size() const { return empty() ? 0 : end - first; }
  bool operator==(const LayerRange&) const = default;
};

/// The smallest range holding both (an empty one adds nothing).
LayerRange Hull(const LayerRange& a, const LayerRange& b);

class SlabPartition {
 public:
  /// The longest axis of `k` (the lowest of equally long ones), its layers split as evenly as
  /// possible: the first (extent mod ranks) slabs get one layer more; ranks beyond the extent get
  /// none. `ranks` >= 1.
  SlabPartition(const CellRange& k, unsigned ranks);
  /// The same along a chosen axis.
  SlabPartition(const CellRange& k, unsigned ranks, std::size_t axis);

  std::size_t axis() const { return axis_; }
  unsigned ranks() const { return ranks_; }
  LayerRange Layers(unsigned rank) const;
  /// The cells of a rank's slab (an empty range when it owns no layer).
  CellRange Slab(unsigned rank) const;
  /// The rank owning a layer of K.
  unsigned Owner(std::int64_t layer) const;

 private:
  CellRange k_;
  std::size_t axis_ = 0;
  unsigned ranks_ = 1;
};

/// The layers of K that the successors of the cells in `slab` can meet, under any input and
/// disturbance: the exact interval hull of the slab's image, widened to whole cells and clipped
/// to K (a superset of the true successors; empty for an empty slab).
LayerRange SuccessorLayers(const Spec& spec, const CellRange& k, const CellRange& slab, std::size_t axis);

/// The partition of a spec's K (cells `k`) over `ranks`: along K's longest axis; of equally long
/// axes, the one whose slabs' successors reach the fewest layers beyond them (the thinnest halos,
/// the least memory and traffic), the lowest of those.
SlabPartition PartitionFor(const Spec& spec, const CellRange& k, unsigned ranks);

}  // namespace qsc::synth
