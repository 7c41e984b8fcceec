#pragma once
// What the certificates on ranks share (distributed_certify.cpp, distributed_certify_memory.cpp):
// the slabs of K that own the vertices, agreeing on a verdict, each vertex's claim checked against
// its successors' claims, and rank 0's analysis of the vertices that claim no bound. Why the
// claims checked vertex by vertex certify the closed loop: see distributed_certify.cpp.

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "qsc/synth/ranks/rank_exchange.hpp"
#include "qsc/synth/ranks/slab_partition.hpp"
#include "table_checks.hpp"

namespace qsc::synth::certificate {

inline constexpr std::uint32_t kNoBound = std::numeric_limits<std::uint32_t>::max();  // a claim of null

inline std::string ClaimText(std::uint32_t claim) { return claim == kNoBound ? "null" : std::to_string(claim); }

// Every rank calls it with its own outcome: on rank 0 the lowest rank's refutation, else the
// lowest rank's failure to decide (a placeholder on the others), or nothing when every rank passed.
Check Agree(const Check& mine, RankExchange& exchange);

// K's cells in slabs along its longest axis, one per rank; a J cell beyond K's inner cells goes
// to the nearest slab.
class Ownership {
 public:
  Ownership(const CellRanges& ranges, unsigned ranks) : k_{ranges.k_lo, ranges.k_hi}, partition_(k_, ranks) {}

  const CellRange& k() const { return k_; }
  unsigned Owner(const std::int64_t* cell) const;
  // The J cells of a rank as a range (empty when lo > hi somewhere).
  void JCells(unsigned rank, const CellRanges& ranges, std::vector<std::int64_t>& lo, std::vector<std::int64_t>& hi) const;

 private:
  CellRange k_;
  SlabPartition partition_;
};

// A vertex's successors' claims, taken one by one.
struct SuccessorClaims {
  std::uint64_t count = 0;
  std::uint32_t largest = 0;  // of the bounded claims
  std::optional<std::string> null_successor;  // the first claiming null, by name
  std::optional<std::pair<std::string, std::uint32_t>> nonzero_successor;  // the first claiming k > 0
  std::vector<std::uint64_t> null_ids;  // of those claiming null

  // `name()` names the successor (called for the first null and the first nonzero claim only).
  template <class Name>
  void Add(std::uint32_t claim, std::uint64_t id, Name&& name) {
    ++count;
    if (claim == kNoBound) {
      if (!null_successor) null_successor = name();
      null_ids.push_back(id);
      return;
    }
    if (claim > largest) largest = claim;
    if (claim != 0 && !nonzero_successor) nonzero_successor.emplace(name(), claim);
  }
  bool all_zero() const { return !null_successor && !nonzero_successor; }
};

// What a vertex's claim says of the closed loop ("cell", "H"; "node", "the Safe nodes").
struct ClaimSubject {
  std::string kind, region;
};

// Why `claim` contradicts the successors' claims (the rules of distributed_certify.cpp's top),
// as the rest of a sentence after "<vertex> claims steps <claim>", or nothing.
std::optional<std::string> ClaimContradiction(std::uint32_t claim, bool in_region, bool reach, const SuccessorClaims& s,
                                              const ClaimSubject& subject);

// Rank 0's part: the vertices claiming null, as records (id, in the region, every bounded
// successor claims 0, the number of null successors, their ids): no cycle among them leaves the
// region, and none of them belongs to the part the loop never leaves.
Check CheckUnboundedPart(const std::vector<std::uint64_t>& records, const std::function<std::string(std::uint64_t)>& name,
                         const std::function<std::vector<std::int64_t>(std::uint64_t)>& cell, const std::string& region);

}  // namespace qsc::synth::certificate
