#include "cli/mpi_deadline.hpp"

#include <chrono>
#include <cstdlib>
#include <iostream>

namespace quadtune::cli {
namespace {

// Half of Open MPI's time from SIGTERM to SIGKILL (mpirun hands its --mca parameters to the ranks
// as OMPI_MCA_ variables).
std::chrono::milliseconds budget() {
  double timeout_s = 1.0;
  if (const char* v = std::getenv("OMPI_MCA_odls_base_sigkill_timeout"))
    if (const double given = std::atof(v); given > 0.0) timeout_s = given;
  return std::chrono::milliseconds(static_cast<long>(500.0 * timeout_s));
}

}  // namespace

SigkillDeadline::SigkillDeadline(OutputDirectory& staging, Settle settle, const std::atomic<int>& interrupt,
                                 std::string note)
    : staging_(staging), note_(std::move(note)), watcher_([this, settle, &interrupt] { watch(settle, interrupt); }) {}

void SigkillDeadline::watch(Settle settle, const std::atomic<int>& interrupt) {
  std::unique_lock lock(mutex_);
  const auto poll = std::chrono::milliseconds(20);
  while (!finished_ && interrupt.load() == 0) finished_changed_.wait_for(lock, poll);
  if (finished_changed_.wait_for(lock, budget(), [this] { return finished_; })) return;
  try {
    if (settle == Settle::commit) staging_.commit();
    else staging_.discard();
    std::cerr << note_ << "\n";
  } catch (const std::exception& e) {
    std::cerr << "quadtune: failed: " << e.what() << "\n";
  }
  settled_ = true;
}

bool SigkillDeadline::finish() {
  {
    const std::lock_guard lock(mutex_);
    finished_ = true;
  }
  finished_changed_.notify_all();
  if (watcher_.joinable()) watcher_.join();
  return !settled_;
}

}  // namespace quadtune::cli
