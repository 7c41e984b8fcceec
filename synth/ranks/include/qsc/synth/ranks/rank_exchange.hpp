#pragma once
/// What the distributed fixed points need of the processes they run on: lists of cells sent to
/// chosen ranks, and sums over all ranks. One implementation runs over MPI, one over threads of
/// this process (tests, and runs without mpirun).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace qsc::synth {

class RankExchange {
 public:
  virtual ~RankExchange() = default;
  virtual unsigned rank() const = 0;
  virtual unsigned ranks() const = 0;
  /// Every rank calls it together: `outgoing[s]` goes to rank s (the own entry is ignored);
  /// returns what the others sent here, concatenated in rank order.
  virtual std::vector<std::uint64_t> Exchange(const std::vector<std::vector<std::uint64_t>>& outgoing) = 0;
  /// Every rank calls it together: the sum of `value` over all ranks.
  virtual std::uint64_t Sum(std::uint64_t value) = 0;
};

/// Every rank calls it together: rank 0 gets its own `mine` followed by the others', in rank
/// order; the other ranks get nothing.
std::vector<std::uint64_t> GatherOnRankZero(std::vector<std::uint64_t> mine, RankExchange& exchange);

/// Every rank calls it together, `refusal` empty where its rank can go on: when some rank
/// cannot, every rank throws BudgetExceeded at `json_path`, rank 0 with the first refusal (in
/// rank order), the others with their own or "another rank's part is too large".
void ThrowIfAnyRankRefuses(const std::string& refusal, const std::string& json_path, RankExchange& exchange);

/// `ranks` exchanges between threads of this process: element r is rank r's.
std::vector<std::unique_ptr<RankExchange>> InProcessExchanges(unsigned ranks);

}  // namespace qsc::synth
