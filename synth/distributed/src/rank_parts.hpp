#pragma once
// What the memoryless and the memory-L synthesis on ranks share (distributed_synthesis.cpp,
// distributed_memory_synthesis.cpp).

#include <cstdint>
#include <vector>

#include "qsc/synth/distributed/distributed_synthesis.hpp"
#include "qsc/synth/distributed/rank_abstraction.hpp"

namespace qsc::synth {

// The rank's part, or BudgetExceeded on every rank when some rank's part is refused: the ranks
// agree before any of them waits for the others in the fixed points.
RankAbstraction BuildPart(const Spec& spec, const SlabPartition& partition, const AbstractionOptions& options,
                          RankExchange& exchange);

std::uint64_t PeakResidentBytes();

// Memory L > 1 on the ranks (DistributedSynthesize's contract).
SynthesisResult DistributedSynthesizeWithMemory(const Spec& spec, const SynthesisOptions& options, unsigned memory,
                                                RankExchange& exchange, std::vector<RankFigures>* ranks);

}  // namespace qsc::synth
