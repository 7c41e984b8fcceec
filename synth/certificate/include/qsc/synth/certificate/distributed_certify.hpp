#pragma once
/// The certificates of certify.hpp and certify_memory.hpp over ranks that each check one slab of
/// K: rank 0 deals the table's entries (nodes) out, every rank decides its entries' successors
/// (the same exact geometry, shared with no part of the abstraction) and checks each entry's
/// claim against the claims of the cells (nodes) it reaches; rank 0 then analyses the closed
/// loop among the entries that claim no bound.

#include "qsc/runtime/tables/memory_table.hpp"
#include "qsc/runtime/tables/table.hpp"
#include "qsc/synth/certificate/certify.hpp"
#include "qsc/synth/model/progress.hpp"
#include "qsc/synth/model/spec.hpp"
#include "qsc/synth/ranks/rank_exchange.hpp"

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

/// CertifyMemory over the ranks, each checking the nodes whose current cell lies in its slab of K
/// (their images, next entries and Safe flags) with the claims of the nodes they lead to; rank 0
/// passes the table (the others nullptr), checks its windows and J's coverage, and gets
/// CertifyMemory's verdict and counts, linear_programs and candidates summed over the ranks (each
/// decides the classes its own nodes meet). Failures as DistributedCertify's.
Certificate DistributedCertifyMemory(const Spec& spec, const runtime::MemoryTable* table, unsigned memory,
                                     RankExchange& exchange, const StepProgress& progress = {});

}  // namespace qsc::synth
