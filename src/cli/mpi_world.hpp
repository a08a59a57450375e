#pragma once
// Ranks of an MPI job (Open MPI), for `mpirun -n K quadtune validate` and `... tune`. MPI is started only when
// the process was launched by mpirun (its environment names the job's size); a plain
// `quadtune ...` is one rank and never touches MPI, nor even loads it (cli/mpi_module.hpp).
#include <memory>
#include <string>
#include <vector>

#include "cli/mpi_module.hpp"

#include "quadtune/tune/process_group.hpp"

namespace quadtune::cli {

class MpiWorld final : public ProcessGroup {
 public:
  // When launched by mpirun with more than one rank: loads quadtune_mpi.so from the executable's
  // folder and starts the job (MPI_Init); MPI_Finalize in the destructor. Throws
  // std::runtime_error, naming the module, when it cannot be loaded.
  MpiWorld(int& argc, char**& argv);
  ~MpiWorld();
  MpiWorld(const MpiWorld&) = delete;
  MpiWorld& operator=(const MpiWorld&) = delete;

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  // Every rank's `mine`, in rank order, on rank 0 (empty elsewhere).
  std::vector<std::string> gather_to_root(const std::string& mine) const;
  // Every rank's `mine`, in rank order, on every rank.
  std::vector<std::string> all_gather(const std::string& mine) const override;
  // Rank 0's value on every rank.
  int broadcast_from_root(int value) const;
  // Ends every rank of the job (one rank's failure must not leave the others waiting).
  [[noreturn]] void abort(int code) const;

 private:
  std::unique_ptr<MpiJob> job_;  // null: one rank, no MPI
  int rank_ = 0;
  int size_ = 1;
};

// The world of this process (set by main before any command runs).
const MpiWorld& mpi_world();
void set_mpi_world(const MpiWorld* world);

}  // namespace quadtune::cli
