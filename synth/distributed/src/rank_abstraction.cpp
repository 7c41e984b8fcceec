#include "qsc/synth/distributed/rank_abstraction.hpp"

#include <algorithm>

namespace qsc::synth {
namespace {

CellRange CutToLayers(const CellRange& k, std::size_t axis, const LayerRange& layers) {
  CellRange cut = k;
  cut.lower[axis] = layers.first;
  cut.upper[axis] = layers.end - 1;
  return cut;
}

}  // namespace

RankAbstraction::RankAbstraction(const SlabPartition& partition, unsigned rank, CellRange k)
    : partition_(partition), rank_(rank), k_(std::move(k)) {
  const std::size_t axis = partition_.axis();
  for (std::size_t i = axis + 1; i < k_.lower.size(); ++i) inner_ *= static_cast<std::uint64_t>(k_.upper[i] - k_.lower[i] + 1);
  k_layers_ = k_.upper[axis] - k_.lower[axis] + 1;
}

void RankAbstraction::SetExtended(std::vector<LayerRange> extended) {
  extended_ = std::move(extended);
  local_layers_ = this->extended().size();
}

RankAbstraction::RankAbstraction(const Spec& spec, const SlabPartition& partition, unsigned rank,
                                 const AbstractionOptions& options)
    : RankAbstraction(partition, rank, InnerCells(spec.K, spec.step, spec.offset)) {
  const std::size_t axis = partition_.axis();
  std::vector<LayerRange> extended;
  for (unsigned r = 0; r < partition_.ranks(); ++r)
    extended.push_back(Hull(partition_.Layers(r), SuccessorLayers(spec, k_, partition_.Slab(r), axis)));
  SetExtended(std::move(extended));
  if (this->extended().empty()) return;
  // K cut to the extended layers, as a box whose inner cells are exactly those cells.
  const CellRange cut = CutToLayers(k_, axis, this->extended());
  Spec local = spec;
  local.K = Box{CellClosure(cut.lower, spec.step, spec.offset).lower, CellClosure(cut.upper, spec.step, spec.offset).upper};
  local_ = BuildAbstraction(local, options);
}

RankAbstraction RankAbstraction::WithLocal(Abstraction local) const {
  RankAbstraction part(partition_, rank_, k_);
  part.SetExtended(extended_);
  part.local_ = std::move(local);
  return part;
}

RankAbstraction RankAbstraction::Cut(const Abstraction& whole, const SlabPartition& partition, unsigned rank) {
  const Grid& grid = whole.grid();
  RankAbstraction part(partition, rank, grid.range());
  const std::size_t axis = partition.axis();
  const std::uint32_t inputs = whole.input_count();
  std::vector<LayerRange> reach(partition.ranks());
  for (std::uint32_t c = 0; c < grid.size(); ++c) {
    LayerRange& r = reach[partition.Owner(grid.Index(c)[axis])];
    for (std::uint32_t u = 0; u < inputs; ++u)
      whole.cell(c).ForEachSuccessor(u, [&](std::uint32_t t) {
        const std::int64_t layer = grid.Index(t)[axis];
        r = r.empty() ? LayerRange{layer, layer + 1} : LayerRange{std::min(r.first, layer), std::max(r.end, layer + 1)};
      });
  }
  std::vector<LayerRange> extended;
  for (unsigned r = 0; r < partition.ranks(); ++r) extended.push_back(Hull(partition.Layers(r), reach[r]));
  part.SetExtended(std::move(extended));
  if (part.extended().empty()) return part;
  // Owned cells keep their pairs (renumbered); halo cells' pairs are out: nothing reads them.
  const Grid local_grid(CutToLayers(grid.range(), axis, part.extended()));
  std::vector<std::vector<std::uint32_t>> successors;
  std::vector<std::uint8_t> out;
  for (std::uint32_t c = 0; c < local_grid.size(); ++c) {
    const bool owned = part.Owned(c);
    const std::uint32_t global = static_cast<std::uint32_t>(part.GlobalId(c));
    for (std::uint32_t u = 0; u < inputs; ++u) {
      std::vector<std::uint32_t> list;
      if (owned) whole.cell(global).ForEachSuccessor(u, [&](std::uint32_t t) { list.push_back(part.LocalId(t)); });
      successors.push_back(std::move(list));
      out.push_back(!owned || whole.cell(global).out(u));
    }
  }
  part.local_ = Abstraction::FromSuccessors(local_grid, inputs, successors, std::move(out));
  return part;
}

std::int64_t RankAbstraction::Layer(std::uint32_t local_id) const {
  return extended().first + static_cast<std::int64_t>((local_id / inner_) % static_cast<std::uint64_t>(local_layers_));
}

bool RankAbstraction::Owned(std::uint32_t local_id) const {
  const std::int64_t layer = Layer(local_id);
  return layer >= owned().first && layer < owned().end;
}

std::uint64_t RankAbstraction::GlobalId(std::uint32_t local_id) const {
  const std::uint64_t inner = local_id % inner_, rest = local_id / inner_;
  const std::uint64_t layer = rest % static_cast<std::uint64_t>(local_layers_), outer = rest / static_cast<std::uint64_t>(local_layers_);
  const std::uint64_t k_layer = layer + static_cast<std::uint64_t>(extended().first - k_.lower[partition_.axis()]);
  return (outer * static_cast<std::uint64_t>(k_layers_) + k_layer) * inner_ + inner;
}

std::int64_t RankAbstraction::GlobalLayer(std::uint64_t global_id) const {
  return k_.lower[partition_.axis()] + static_cast<std::int64_t>((global_id / inner_) % static_cast<std::uint64_t>(k_layers_));
}

std::uint32_t RankAbstraction::LocalId(std::uint64_t global_id) const {
  const std::uint64_t inner = global_id % inner_, rest = global_id / inner_;
  const std::uint64_t k_layer = rest % static_cast<std::uint64_t>(k_layers_), outer = rest / static_cast<std::uint64_t>(k_layers_);
  const std::uint64_t layer = k_layer - static_cast<std::uint64_t>(extended().first - k_.lower[partition_.axis()]);
  return static_cast<std::uint32_t>((outer * static_cast<std::uint64_t>(local_layers_) + layer) * inner_ + inner);
}

}  // namespace qsc::synth
