#pragma once
/// The synthesis of synthesis.hpp over ranks that each hold one slab of K: every rank
/// builds its part of the abstraction, the fixed points run distributed, each rank picks the
/// inputs of its own cells, and rank 0 gathers the table. Rank 0's table is the single-process
/// one entry for entry.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "qsc/synth/distributed/distributed_fixpoint.hpp"
#include "qsc/synth/pipeline/synthesis.hpp"
#include "qsc/synth/ranks/rank_exchange.hpp"

namespace qsc::synth {

/// What one rank held: its owned and extended (owned + halo) cells (nodes at memory L > 1), what
/// its fixed points exchanged, and its peak resident memory.
struct RankFigures {
  std::uint64_t owned_cells = 0, extended_cells = 0;
  ExchangeCounts exchanged;
  std::uint64_t peak_rss_bytes = 0;
};

/// Every rank calls it together. Rank 0's result is the one of
/// Synthesize with keep_engine_arrays false and certify false (the table, the counts, the
/// summaries; the engine arrays empty, at memory L > 1 the window abstraction too, whatever the
/// flag), plus `ranks` with every rank's figures; the other ranks' results are empty. A rank whose part is beyond its memory budget (options.abstraction) makes
/// every rank throw BudgetExceeded, with that rank's reason on rank 0.
SynthesisResult DistributedSynthesize(const Spec& spec, const SynthesisOptions& options, RankExchange& exchange,
                                      std::vector<RankFigures>* ranks = nullptr);

}  // namespace qsc::synth
