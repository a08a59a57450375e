#pragma once
// Under mpirun a Ctrl-C reaches mpirun, not the ranks: mpirun sends every rank SIGTERM, and
// SIGKILL odls_base_sigkill_timeout seconds later (Open MPI's parameter: 1 s unless mpirun is given
// `--mca odls_base_sigkill_timeout S`); so does the end of a job one rank aborted. Rank 0 stops after
// its evaluation or flights in flight, and may not have written by then: a SIGKILL would leave its
// staging directory behind (io/output_files.hpp) and nothing in the target. Half-way to the
// SIGKILL this watchdog settles the staging directory instead: a tune's is committed as it is, with
// the journal of every evaluation made (`tune --resume DIR` continues it, docs/formats.md §9); a
// validation's is removed. A run that lives on writes into the target itself.
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include "quadtune/io/output_files.hpp"

namespace quadtune::cli {

class SigkillDeadline {
 public:
  enum class Settle { commit, discard };
  // Watches `interrupt` from a thread of its own; `note` is printed when it settles.
  SigkillDeadline(OutputDirectory& staging, Settle settle, const std::atomic<int>& interrupt, std::string note);
  ~SigkillDeadline() { finish(); }
  SigkillDeadline(const SigkillDeadline&) = delete;
  SigkillDeadline& operator=(const SigkillDeadline&) = delete;

  // Ends the watch; false when the watchdog has settled the staging directory already.
  bool finish();

 private:
  void watch(Settle settle, const std::atomic<int>& interrupt);

  OutputDirectory& staging_;
  std::string note_;
  std::mutex mutex_;
  std::condition_variable finished_changed_;
  bool finished_ = false, settled_ = false;
  std::thread watcher_;
};

}  // namespace quadtune::cli
