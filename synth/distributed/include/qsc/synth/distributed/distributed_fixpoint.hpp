#pragma once
/// The fixed points of fixpoint.hpp computed by ranks that each hold one slab of K
/// (RankAbstraction) and tell their neighbours, round by round, which halo cells changed.
/// Every rank calls each function together with the others; the results equal the
/// single-process ones cell for cell.

#include <cstdint>
#include <vector>

#include "qsc/synth/distributed/rank_abstraction.hpp"
#include "qsc/synth/distributed/rank_window_abstraction.hpp"
#include "qsc/synth/games/fixpoint.hpp"
#include "qsc/synth/ranks/rank_exchange.hpp"

namespace qsc::synth {

/// GreatestControlledInvariant over the ranks: `candidates`, `keep` and the result are over this
/// rank's extended cells, the same on the halo as the cells' owners have them.
CellSet DistributedGreatestControlledInvariant(const RankAbstraction& part, const CellSet& candidates,
                                               const CellSet& keep, RankExchange& exchange);

/// What a rank's fixed points exchanged: the exchanges (each a step of every rank together) and
/// the cells it sent and received in them (8 bytes each: their global ids).
struct ExchangeCounts {
  std::uint64_t exchanges = 0, cells_sent = 0, cells_received = 0;
};

/// Solve over the ranks: every array over this rank's extended cells (exact on the owned ones and,
/// from their owners, on the halo); `outer_iterations` is the global one. `progress` as for Solve,
/// over this rank's cells.
FixpointResult DistributedSolve(const RankAbstraction& part, const CellSet& h, Objective objective,
                                RankExchange& exchange, const StepProgress& progress = {},
                                ExchangeCounts* counts = nullptr);

/// Solve over the nodes of a memory-L part, with H its Safe nodes: the same over the ranks'
/// nodes as over the single-process abstraction's, node for node (exact on the owned ones).
FixpointResult DistributedSolve(const RankWindowAbstraction& part, Objective objective, RankExchange& exchange,
                                const StepProgress& progress = {}, ExchangeCounts* counts = nullptr);

/// AttractorRanks, level by level: `target` and the result are over this rank's extended cells
/// (local ids). Exact on the owned cells; halo cells carry the ranks their owners sent.
std::vector<std::uint32_t> DistributedAttractorRanks(const RankAbstraction& part, const CellSet& target,
                                                     RankExchange& exchange);

}  // namespace qsc::synth
