#include "qsc/synth/ranks/slab_partition.hpp"

#include <algorithm>
#include <optional>
#include <stdexcept>

namespace qsc::synth {

LayerRange Hull(const LayerRange& a, const LayerRange& b) {
  if (b.empty()) return a;
  if (a.empty()) return b;
  return {std::min(a.first, b.first), std::max(a.end, b.end)};
}

SlabPartition::SlabPartition(const CellRange& k, unsigned ranks) : k_(k), ranks_(ranks) {
  if (ranks_ == 0) throw std::invalid_argument("SlabPartition: at least one rank");
  if (k_.empty()) throw std::invalid_argument("SlabPartition: K has no cell");
  for (std::size_t i = 1; i < k_.lower.size(); ++i)
    if (k_.upper[i] - k_.lower[i] > k_.upper[axis_] - k_.lower[axis_]) axis_ = i;
}

SlabPartition::SlabPartition(const CellRange& k, unsigned ranks, std::size_t axis) : SlabPartition(k, ranks) {
  if (axis >= k_.lower.size()) throw std::invalid_argument("SlabPartition: no such axis");
  axis_ = axis;
}

LayerRange SlabPartition::Layers(unsigned rank) const {
  const std::int64_t extent = k_.upper[axis_] - k_.lower[axis_] + 1;
  const std::int64_t base = extent / ranks_, longer = extent % ranks_;
  auto start = [&](std::int64_t r) { return k_.lower[axis_] + r * base + std::min(r, longer); };
  return {start(rank), start(std::int64_t{rank} + 1)};
}

CellRange SlabPartition::Slab(unsigned rank) const {
  CellRange slab = k_;
  const LayerRange layers = Layers(rank);
  slab.lower[axis_] = layers.first;
  slab.upper[axis_] = layers.end - 1;
  return slab;
}

unsigned SlabPartition::Owner(std::int64_t layer) const {
  if (layer < k_.lower[axis_] || layer > k_.upper[axis_]) throw std::out_of_range("SlabPartition: layer outside K");
  unsigned lo = 0, hi = ranks_ - 1;  // the last rank whose first layer is at most `layer`
  while (lo < hi) {
    const unsigned mid = lo + (hi - lo + 1) / 2;
    if (Layers(mid).first <= layer && !Layers(mid).empty()) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}

LayerRange SuccessorLayers(const Spec& spec, const CellRange& k, const CellRange& slab, std::size_t axis) {
  if (slab.empty()) return {};
  const std::size_t n = spec.n();
  const Box closure{CellClosure(slab.lower, spec.step, spec.offset).lower,
                    CellClosure(slab.upper, spec.step, spec.offset).upper};
  // x⁺ = A x + B u + w over the closure: an exact interval per coordinate.
  Box hull{RationalVector(n, 0), RationalVector(n, 0)};
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const Rational& a = spec.A[i][j];
      hull.lower[i] += a * (a >= 0 ? closure.lower[j] : closure.upper[j]);
      hull.upper[i] += a * (a >= 0 ? closure.upper[j] : closure.lower[j]);
    }
    std::optional<Rational> input_lower, input_upper;
    for (const RationalVector& u : spec.inputs) {
      Rational b = 0;
      for (std::size_t j = 0; j < spec.m(); ++j) b += spec.B[i][j] * u[j];
      if (!input_lower || b < *input_lower) input_lower = b;
      if (!input_upper || b > *input_upper) input_upper = b;
    }
    hull.lower[i] += input_lower.value_or(0);
    hull.upper[i] += input_upper.value_or(0);
    if (spec.disturbance) {
      hull.lower[i] += spec.disturbance->lower[i];
      hull.upper[i] += spec.disturbance->upper[i];
    }
  }
  // Clipped to K's closure before rounding: an image far beyond K (a large A) has cell indices
  // that do not fit, and its pairs are out anyway.
  const Box k_box{CellClosure(k.lower, spec.step, spec.offset).lower, CellClosure(k.upper, spec.step, spec.offset).upper};
  for (std::size_t i = 0; i < n; ++i) {
    hull.lower[i] = std::max(hull.lower[i], k_box.lower[i]);
    hull.upper[i] = std::min(hull.upper[i], k_box.upper[i]);
    if (hull.lower[i] > hull.upper[i]) return {};  // no successor inside K
  }
  const CellRange met = OuterCells(hull, spec.step, spec.offset);
  const LayerRange layers{std::max(k.lower[axis], met.lower[axis]), std::min(k.upper[axis], met.upper[axis]) + 1};
  return layers.empty() ? LayerRange{} : layers;
}

SlabPartition PartitionFor(const Spec& spec, const CellRange& k, unsigned ranks) {
  const SlabPartition longest(k, ranks);
  const std::int64_t extent = k.upper[longest.axis()] - k.lower[longest.axis()];
  std::optional<SlabPartition> best;
  std::int64_t best_halo = 0;
  for (std::size_t axis = 0; axis < k.lower.size(); ++axis) {
    if (k.upper[axis] - k.lower[axis] != extent) continue;
    const SlabPartition candidate(k, ranks, axis);
    std::int64_t halo = 0;  // layers beyond the slabs; a layer has as many cells on every such axis
    for (unsigned r = 0; r < ranks; ++r) {
      const LayerRange own = candidate.Layers(r);
      halo += Hull(own, SuccessorLayers(spec, k, candidate.Slab(r), axis)).size() - own.size();
    }
    if (!best || halo < best_halo) best = candidate, best_halo = halo;
  }
  return *best;
}

}  // namespace qsc::synth
