#include "qsc/synth/distributed/distributed_fixpoint.hpp"

#include <algorithm>
#include <functional>

#include "qsc/synth/games/cell_sharing.hpp"

namespace qsc::synth {
namespace {

// A rank's sharing: its owned cells, where a changed one must be sent (the other ranks whose
// halo holds it, by its global id), and the local id of a cell another rank sent.
class RankSharing {
 public:
  using Send = std::function<void(std::uint32_t, std::vector<std::vector<std::uint64_t>>&)>;
  using LocalOf = std::function<std::uint32_t(std::uint64_t)>;

  RankSharing(CellSet owned, Send send, LocalOf local_of, RankExchange& exchange)
      : owned_(std::move(owned)), send_(std::move(send)), local_of_(std::move(local_of)), exchange_(exchange) {}

  // A slab's cells: the holders of a cell are the ranks whose extended layers hold its layer.
  static RankSharing OfCells(const RankAbstraction& part, RankExchange& exchange) {
    CellSet owned(part.local().cell_count(), 0);
    part.ForEachOwned([&](std::uint32_t c, std::uint64_t) { owned[c] = 1; });
    std::vector<std::vector<unsigned>> holders;  // per owned layer
    for (std::int64_t layer = part.owned().first; layer < part.owned().end; ++layer) {
      std::vector<unsigned>& ranks = holders.emplace_back();
      for (unsigned s = 0; s < part.extended_of().size(); ++s)
        if (s != part.rank() && layer >= part.extended_of()[s].first && layer < part.extended_of()[s].end)
          ranks.push_back(s);
    }
    auto send = [&part, holders = std::move(holders)](std::uint32_t c, std::vector<std::vector<std::uint64_t>>& outgoing) {
      for (unsigned s : holders[static_cast<std::size_t>(part.Layer(c) - part.owned().first)])
        outgoing[s].push_back(part.GlobalId(c));
    };
    return RankSharing(std::move(owned), std::move(send), [&part](std::uint64_t id) { return part.LocalId(id); }, exchange);
  }

  // Memory-L nodes: their holders are those that asked for them while the nodes were found.
  static RankSharing OfNodes(const RankWindowAbstraction& part, RankExchange& exchange) {
    auto send = [&part](std::uint32_t v, std::vector<std::vector<std::uint64_t>>& outgoing) {
      auto it = std::lower_bound(part.holders.begin(), part.holders.end(), std::pair<std::uint32_t, unsigned>{v, 0});
      for (; it != part.holders.end() && it->first == v; ++it) outgoing[it->second].push_back(part.global[v]);
    };
    auto local_of = [&part](std::uint64_t id) { return part.LocalOfGlobal(static_cast<std::uint32_t>(id)); };
    return RankSharing(part.owned, std::move(send), std::move(local_of), exchange);
  }

  const ExchangeCounts& counts() const { return counts_; }

  CellSharing sharing() {
    return {&owned_, [this](const std::vector<std::uint32_t>& cells) { return Share(cells); },
            [this](std::uint64_t value) { return exchange_.Sum(value); }};
  }

 private:
  std::vector<std::uint32_t> Share(const std::vector<std::uint32_t>& cells) {
    std::vector<std::vector<std::uint64_t>> outgoing(exchange_.ranks());
    for (std::uint32_t c : cells) send_(c, outgoing);
    std::vector<std::uint32_t> received;
    for (std::uint64_t id : exchange_.Exchange(outgoing)) received.push_back(local_of_(id));
    ++counts_.exchanges;
    for (const auto& list : outgoing) counts_.cells_sent += list.size();
    counts_.cells_received += received.size();
    return received;
  }

  CellSet owned_;
  Send send_;
  LocalOf local_of_;
  RankExchange& exchange_;
  ExchangeCounts counts_;
};

}  // namespace

CellSet DistributedGreatestControlledInvariant(const RankAbstraction& part, const CellSet& candidates,
                                               const CellSet& keep, RankExchange& exchange) {
  RankSharing sharing = RankSharing::OfCells(part, exchange);
  return GreatestControlledInvariant(part.local(), candidates, keep, sharing.sharing());
}

FixpointResult DistributedSolve(const RankAbstraction& part, const CellSet& h, Objective objective,
                                RankExchange& exchange, const StepProgress& progress, ExchangeCounts* counts) {
  RankSharing sharing = RankSharing::OfCells(part, exchange);
  FixpointResult result = Solve(part.local(), h, objective, progress, sharing.sharing());
  if (counts) *counts = sharing.counts();
  return result;
}

std::vector<std::uint32_t> DistributedAttractorRanks(const RankAbstraction& part, const CellSet& target,
                                                     RankExchange& exchange) {
  RankSharing sharing = RankSharing::OfCells(part, exchange);
  return AttractorRanks(part.local(), target, sharing.sharing());
}

FixpointResult DistributedSolve(const RankWindowAbstraction& part, Objective objective, RankExchange& exchange,
                                const StepProgress& progress, ExchangeCounts* counts) {
  RankSharing sharing = RankSharing::OfNodes(part, exchange);
  FixpointResult result = Solve(part.graph, part.safe, objective, progress, sharing.sharing());
  if (counts) *counts = sharing.counts();
  return result;
}

}  // namespace qsc::synth
