#include "qsc/synth/distributed_fixpoint.hpp"

#include "cell_sharing.hpp"

namespace qsc::synth {
namespace {

// A rank's sharing: its owned cells, and per owned layer the other ranks whose extended layers
// hold it (where a changed cell must be sent).
class RankSharing {
 public:
  RankSharing(const RankAbstraction& part, RankExchange& exchange) : part_(part), exchange_(exchange) {
    const std::uint32_t cells = part.local().cell_count();
    owned_.assign(cells, 0);
    part.ForEachOwned([&](std::uint32_t c, std::uint64_t) { owned_[c] = 1; });
    const LayerRange owned = part.owned();
    for (std::int64_t layer = owned.first; layer < owned.end; ++layer) {
      std::vector<unsigned>& holders = holders_.emplace_back();
      for (unsigned s = 0; s < part.extended_of().size(); ++s)
        if (s != part.rank() && layer >= part.extended_of()[s].first && layer < part.extended_of()[s].end)
          holders.push_back(s);
    }
  }

  const ExchangeCounts& counts() const { return counts_; }

  CellSharing sharing() {
    return {&owned_, [this](const std::vector<std::uint32_t>& cells) { return Share(cells); },
            [this](std::uint64_t value) { return exchange_.Sum(value); }};
  }

 private:
  std::vector<std::uint32_t> Share(const std::vector<std::uint32_t>& cells) {
    std::vector<std::vector<std::uint64_t>> outgoing(exchange_.ranks());
    for (std::uint32_t c : cells)
      for (unsigned s : holders_[static_cast<std::size_t>(part_.Layer(c) - part_.owned().first)])
        outgoing[s].push_back(part_.GlobalId(c));
    std::vector<std::uint32_t> received;
    for (std::uint64_t id : exchange_.Exchange(outgoing)) received.push_back(part_.LocalId(id));
    ++counts_.exchanges;
    for (const auto& list : outgoing) counts_.cells_sent += list.size();
    counts_.cells_received += received.size();
    return received;
  }

  const RankAbstraction& part_;
  RankExchange& exchange_;
  CellSet owned_;
  std::vector<std::vector<unsigned>> holders_;
  ExchangeCounts counts_;
};

}  // namespace

CellSet DistributedGreatestControlledInvariant(const RankAbstraction& part, const CellSet& candidates,
                                               const CellSet& keep, RankExchange& exchange) {
  RankSharing sharing(part, exchange);
  return GreatestControlledInvariant(part.local(), candidates, keep, sharing.sharing());
}

FixpointResult DistributedSolve(const RankAbstraction& part, const CellSet& h, Objective objective,
                                RankExchange& exchange, const StepProgress& progress, ExchangeCounts* counts) {
  RankSharing sharing(part, exchange);
  FixpointResult result = Solve(part.local(), h, objective, progress, sharing.sharing());
  if (counts) *counts = sharing.counts();
  return result;
}

std::vector<std::uint32_t> DistributedAttractorRanks(const RankAbstraction& part, const CellSet& target,
                                                     RankExchange& exchange) {
  RankSharing sharing(part, exchange);
  return AttractorRanks(part.local(), target, sharing.sharing());
}

}  // namespace qsc::synth
