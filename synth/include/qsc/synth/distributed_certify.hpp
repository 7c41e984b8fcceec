#pragma once
/// The memoryless certificate of certify.hpp over ranks that each check one slab of K: rank 0
/// deals the table's entries out, every rank decides its entries' successors (the same exact
/// geometry, shared with no part of the abstraction) and checks each entry's claim against the
/// claims of the cells it reaches, asked of their owners; rank 0 then analyses the closed loop
/// among the entries that claim no bound.

#include "qsc/runtime/table.hpp"
#include "qsc/synth/certify.hpp"
#include "qsc/synth/progress.hpp"
#include "qsc/synth/rank_exchange.hpp"
#include "qsc/synth/spec.hpp"

namespace qsc::synth {

/// Every rank calls it together; rank 0 passes the table (the others nullptr) and gets Certify's
/// verdict: the same ok and j_covered, and the same counts of entries, transitions, candidates,
/// J cells, steps and unbounded entries, while linear_programs and projected_decisions are
/// summed over the ranks (each decides the residues its own entries meet). A table that fails
/// may be refuted at another cell than Certify names; a fault found on any rank refutes it even
/// where Certify stops undecided at an earlier entry, and a closed loop of 2^32 transitions or
/// more, which Certify cannot hold, is decided. The other ranks get an empty Certificate;
/// `progress` follows rank 0's own entries.
Certificate DistributedCertify(const Spec& spec, const runtime::ControllerTable* table, RankExchange& exchange,
                               const StepProgress& progress = {});

}  // namespace qsc::synth
