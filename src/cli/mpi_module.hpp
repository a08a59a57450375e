#pragma once
// The boundary between the tool and Open MPI (docs/commands.md §5). MPI lives in its own
// loadable module, quadtune_mpi.so beside the quadtune executable, which MpiWorld loads with dlopen
// only when mpirun started the process: a plain `quadtune simulate` never maps Open MPI and the
// libraries it pulls in (hwloc, libevent, PMIx: about 6 ms of every start-up).
#include <string>
#include <vector>

#include "quadtune/tune/process_group.hpp"

namespace quadtune::cli {

// One started MPI job (MPI_Init done): the process group of its ranks, plus what the command line
// needs beyond the tuner's all_gather. The destructor calls MPI_Finalize.
class MpiJob : public ProcessGroup {
 public:
  // Every rank's `mine`, in rank order, on rank 0 (empty elsewhere).
  virtual std::vector<std::string> gather_to_root(const std::string& mine) const = 0;
  // Rank 0's value on every rank.
  virtual int broadcast_from_root(int value) const = 0;
  // Ends every rank of the job.
  virtual void abort(int code) const = 0;
};

// The module's one entry point: MPI_Init and the job it started (throws std::runtime_error).
using StartMpiJob = MpiJob* (*)(int* argc, char*** argv);
inline constexpr const char* kStartMpiJobSymbol = "quadtune_start_mpi_job";
inline constexpr const char* kMpiModuleFile = "quadtune_mpi.so";

}  // namespace quadtune::cli
