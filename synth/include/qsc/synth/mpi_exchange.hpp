#pragma once
/// RankExchange over MPI_COMM_WORLD (built when MPI is found: the target qsc::mpi).

#include <memory>

#include "qsc/synth/rank_exchange.hpp"

namespace qsc::synth {

/// MPI_Init_thread (MPI_THREAD_FUNNELED) on construction, MPI_Finalize on destruction: one per
/// process, in main.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  ~MpiSession();
};

/// This process's exchange among all processes of MPI_COMM_WORLD (inside an MpiSession).
std::unique_ptr<RankExchange> WorldExchange();

}  // namespace qsc::synth
