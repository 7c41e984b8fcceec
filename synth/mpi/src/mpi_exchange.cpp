#include "qsc/synth/mpi/mpi_exchange.hpp"

#include <mpi.h>

#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>

namespace qsc::synth {
namespace {

void Check(int code, const char* what) {
  if (code != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}

class WorldRankExchange final : public RankExchange {
 public:
  WorldRankExchange() {
    int rank = 0, size = 1;
    Check(MPI_Comm_rank(MPI_COMM_WORLD, &rank), "MPI_Comm_rank");
    Check(MPI_Comm_size(MPI_COMM_WORLD, &size), "MPI_Comm_size");
    rank_ = static_cast<unsigned>(rank);
    ranks_ = static_cast<unsigned>(size);
  }
  unsigned rank() const override { return rank_; }
  unsigned ranks() const override { return ranks_; }

  // Counts first (MPI_Alltoall), then the lists (MPI_Alltoallv). Counts and displacements are
  // ints in MPI: a rank sends and receives at most 2^31 - 1 cells in one exchange.
  std::vector<std::uint64_t> Exchange(const std::vector<std::vector<std::uint64_t>>& outgoing) override {
    constexpr std::size_t kMost = std::numeric_limits<int>::max();
    std::vector<int> send_counts(ranks_, 0), receive_counts(ranks_, 0), send_at(ranks_, 0), receive_at(ranks_, 0);
    std::vector<std::uint64_t> send;
    for (unsigned s = 0; s < ranks_; ++s) {
      send_at[s] = static_cast<int>(send.size());
      if (s == rank_ || s >= outgoing.size()) continue;
      if (outgoing[s].size() > kMost - send.size()) throw std::length_error("MPI exchange: more than 2^31 - 1 cells to send");
      send.insert(send.end(), outgoing[s].begin(), outgoing[s].end());
      send_counts[s] = static_cast<int>(outgoing[s].size());
    }
    Check(MPI_Alltoall(send_counts.data(), 1, MPI_INT, receive_counts.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Alltoall");
    std::size_t total = 0;
    for (unsigned s = 0; s < ranks_; ++s) {
      receive_at[s] = static_cast<int>(total);
      total += static_cast<std::size_t>(receive_counts[s]);
      if (total > kMost) throw std::length_error("MPI exchange: more than 2^31 - 1 cells to receive");
    }
    std::vector<std::uint64_t> incoming(static_cast<std::size_t>(total));
    Check(MPI_Alltoallv(send.data(), send_counts.data(), send_at.data(), MPI_UINT64_T, incoming.data(),
                        receive_counts.data(), receive_at.data(), MPI_UINT64_T, MPI_COMM_WORLD),
          "MPI_Alltoallv");
    return incoming;
  }

  std::uint64_t Sum(std::uint64_t value) override {
    std::uint64_t sum = 0;
    Check(MPI_Allreduce(&value, &sum, 1, MPI_UINT64_T, MPI_SUM, MPI_COMM_WORLD), "MPI_Allreduce");
    return sum;
  }

 private:
  unsigned rank_ = 0, ranks_ = 1;
};

}  // namespace

// The engine runs threads of its own (abstraction, fixed points); only the main thread calls MPI.
MpiSession::MpiSession(int& argc, char**& argv) {
  int provided = MPI_THREAD_SINGLE;
  Check(MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw std::runtime_error("MPI: this MPI library cannot run threads beside the calling one (MPI_THREAD_FUNNELED)");
  }
}

MpiSession::~MpiSession() { MPI_Finalize(); }

std::unique_ptr<RankExchange> WorldExchange() { return std::make_unique<WorldRankExchange>(); }

bool LaunchedByMpiLauncher() {
  for (const char* variable : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(variable) != nullptr) return true;
  return false;
}

unsigned RanksOnThisNode() {
  MPI_Comm node;
  Check(MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node), "MPI_Comm_split_type");
  int size = 1;
  Check(MPI_Comm_size(node, &size), "MPI_Comm_size");
  MPI_Comm_free(&node);
  return static_cast<unsigned>(size);
}

void AbortAllRanks(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);  // MPI_Abort does not return; the compiler does not know
}

}  // namespace qsc::synth
