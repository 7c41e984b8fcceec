#pragma once
/// RankExchange over MPI_COMM_WORLD (built when MPI is found: the target qsc::mpi).

#include <memory>

#include "qsc/synth/ranks/rank_exchange.hpp"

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

/// Started by an MPI launcher (mpirun, mpiexec, srun): its rank variables are set.
bool LaunchedByMpiLauncher();

/// The processes of MPI_COMM_WORLD on this node, this one included (they share its memory).
unsigned RanksOnThisNode();

/// Ends every process of MPI_COMM_WORLD with exit code `code`: one that fails alone would leave
/// the others waiting for it.
[[noreturn]] void AbortAllRanks(int code);

}  // namespace qsc::synth
