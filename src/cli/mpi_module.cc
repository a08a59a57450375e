// quadtune_mpi.so: the only code that calls Open MPI (cli/mpi_module.hpp).
#include "cli/mpi_module.hpp"

#include <mpi.h>

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace quadtune::cli {
namespace {

void check(int code, const char* what) {
  if (code != MPI_SUCCESS) throw std::runtime_error(std::string("MPI: ") + what + " failed");
}

// The rank-ordered parts of `all`, cut at `offsets` with `lengths`.
std::vector<std::string> split(const std::string& all, const std::vector<int>& offsets, const std::vector<int>& lengths) {
  std::vector<std::string> parts;
  for (std::size_t r = 0; r < offsets.size(); ++r)
    parts.push_back(all.substr(static_cast<std::size_t>(offsets[r]), static_cast<std::size_t>(lengths[r])));
  return parts;
}

// Offsets of each rank's share in the concatenation, and its total length.
long long offsets_of(const std::vector<int>& lengths, std::vector<int>& offsets) {
  offsets.assign(lengths.size(), 0);
  long long total = 0;
  for (std::size_t r = 0; r < lengths.size(); ++r) {
    offsets[r] = static_cast<int>(std::min<long long>(total, std::numeric_limits<int>::max()));
    total += lengths[r];
  }
  return total;
}

class OpenMpiJob final : public MpiJob {
 public:
  OpenMpiJob(int* argc, char*** argv) {
    check(MPI_Init(argc, argv), "MPI_Init");
    check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
    check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
  }
  ~OpenMpiJob() override { MPI_Finalize(); }

  int rank() const override { return rank_; }
  int size() const override { return size_; }

  std::vector<std::string> gather_to_root(const std::string& mine) const override {
    const int length = share_length(mine, "a rank's share is larger than 2 GiB: use more ranks or --shard");
    std::vector<int> lengths(static_cast<std::size_t>(size_)), offsets;
    check(MPI_Gather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Gather");
    const long long total = offsets_of(lengths, offsets);
    if (rank_ == 0 && total > std::numeric_limits<int>::max())
      throw std::runtime_error("MPI: the gathered results exceed 2 GiB: use --shard and quadtune merge");
    std::string all(rank_ == 0 ? static_cast<std::size_t>(total) : 0, '\0');
    check(MPI_Gatherv(mine.data(), length, MPI_CHAR, all.data(), lengths.data(), offsets.data(), MPI_CHAR, 0,
                      MPI_COMM_WORLD),
          "MPI_Gatherv");
    return rank_ == 0 ? split(all, offsets, lengths) : std::vector<std::string>{};
  }

  std::vector<std::string> all_gather(const std::string& mine) const override {
    const int length = share_length(mine, "a rank's share is larger than 2 GiB");
    std::vector<int> lengths(static_cast<std::size_t>(size_)), offsets;
    check(MPI_Allgather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Allgather");
    const long long total = offsets_of(lengths, offsets);
    if (total > std::numeric_limits<int>::max()) throw std::runtime_error("MPI: the gathered shares exceed 2 GiB");
    std::string all(static_cast<std::size_t>(total), '\0');
    check(MPI_Allgatherv(mine.data(), length, MPI_CHAR, all.data(), lengths.data(), offsets.data(), MPI_CHAR,
                         MPI_COMM_WORLD),
          "MPI_Allgatherv");
    return split(all, offsets, lengths);
  }

  int broadcast_from_root(int value) const override {
    check(MPI_Bcast(&value, 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Bcast");
    return value;
  }

  void abort(int code) const override { MPI_Abort(MPI_COMM_WORLD, code); }

 private:
  static int share_length(const std::string& mine, const char* too_large) {
    if (mine.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
      throw std::runtime_error(std::string("MPI: ") + too_large);
    return static_cast<int>(mine.size());
  }

  int rank_ = 0;
  int size_ = 1;
};

}  // namespace
}  // namespace quadtune::cli

extern "C" __attribute__((visibility("default"))) quadtune::cli::MpiJob* quadtune_start_mpi_job(int* argc, char*** argv) {
  return new quadtune::cli::OpenMpiJob(argc, argv);
}
